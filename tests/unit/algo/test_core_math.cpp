// core's arithmetic: math.h (pi, the vector template), simd.h (four lanes
// and their lane-by-lane fallback), finite.h and progress.h's spans.
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "texkit/core/finite.h"
#include "texkit/core/math.h"
#include "texkit/core/progress.h"
#include "texkit/core/simd.h"

using namespace texkit;

TEST(Math, PiIsPi)
{
    EXPECT_EQ(pi, std::acos(-1.0));
    EXPECT_EQ(float(pi), std::acos(-1.0f));
}

TEST(Math, VectorIdentitiesInFloatAndDouble)
{
    std::mt19937 rng(1);
    std::uniform_real_distribution<double> u(-3, 3);
    for (int k = 0; k < 1000; ++k) {
        const Vec3d a { u(rng), u(rng), u(rng) }, b { u(rng), u(rng), u(rng) };
        const Vec3d c = cross(a, b);
        // a x b is perpendicular to both, and Lagrange's identity holds.
        EXPECT_NEAR(dot(c, a), 0, 1e-12);
        EXPECT_NEAR(dot(c, b), 0, 1e-12);
        EXPECT_NEAR(dot(c, c), dot(a, a) * dot(b, b) - dot(a, b) * dot(a, b), 1e-10);
        // A reflection keeps the length and turns the normal component.
        const Vec3d n = normalize(b), r = reflect(a, n);
        EXPECT_NEAR(length(n), 1, 1e-15);
        EXPECT_NEAR(length(r), length(a), 1e-12);
        EXPECT_NEAR(dot(r, n), -dot(a, n), 1e-12);
        EXPECT_NEAR(length(a - r), 2 * std::abs(dot(a, n)), 1e-12);
        // The float vector: the same operations, float rounding.
        const Vec3f af { float(a.x), float(a.y), float(a.z) };
        const Vec3f nf = normalize(af);
        EXPECT_NEAR(length(nf), 1, 1e-6);
        EXPECT_NEAR(nf.x, a.x / length(a), 1e-6);
        const Vec3f neg = -af, twice = 2 * af;
        EXPECT_EQ(neg.y, -af.y);
        EXPECT_EQ(twice.z, af.z + af.z);
    }
    // A direction is needed even where there is none: +Z.
    const Vec3f z = normalize(Vec3f {});
    EXPECT_EQ(z.x, 0);
    EXPECT_EQ(z.y, 0);
    EXPECT_EQ(z.z, 1);
}

TEST(Simd, LanesAreIeeeSinglePrecisionOneByOne)
{
    // Whatever the backend (SSE or the plain lanes), each lane is what
    // the scalar operation gives, bit for bit: the bytes texkit writes do
    // not depend on it.
    std::mt19937 rng(2);
    std::uniform_real_distribution<float> u(-100, 100);
    const float nan = std::numeric_limits<float>::quiet_NaN();
    for (int k = 0; k < 1000; ++k) {
        float in[4]      = { u(rng), std::abs(u(rng)), k % 7 == 0 ? nan : u(rng),
                        k % 5 ? -0.0f : u(rng) };
             const simd::f4 v = simd::load4(in);
        const simd::f4 s = simd::sqrt4(v * v), m = simd::max0(v);
        for (int i = 0; i < 4; ++i) {
            const float sq = std::sqrt(in[i] * in[i]);
            if (std::isnan(in[i]))
                EXPECT_TRUE(std::isnan(s[i]));
            else
                EXPECT_EQ(s[i], sq);
            // max(x, 0): NaN and -0 give +0 (the SSE maxps rule kept by the
            // fallback).
            EXPECT_EQ(m[i], in[i] > 0 ? in[i] : 0.0f);
            EXPECT_FALSE(std::signbit(m[i]));
        }
        if (!std::isnan(in[2]))
            EXPECT_EQ(simd::total(v),
                      (double(in[0]) + double(in[1])) + (double(in[2]) + double(in[3])));
    }
}

TEST(Finite, SaturatedClampsToTheLargestFloatAndKeepsNan)
{
    const double big = std::numeric_limits<float>::max();
    EXPECT_EQ(saturated(1e300), float(big));
    EXPECT_EQ(saturated(-1e300), -float(big));
    EXPECT_EQ(saturated(std::numeric_limits<double>::infinity()), float(big));
    EXPECT_EQ(saturated(0.25), 0.25f);
    EXPECT_TRUE(std::isnan(saturated(std::nan(""))));
}

TEST(Progress, PartsMapOntoTheWholeRunAndNest)
{
    std::vector<double> seen;
    Progress whole           = [&](double f) { seen.push_back(f); };
    Progress second_half     = part(whole, 0.5, 1.0);
    Progress its_first_fifth = part(second_half, 0, 0.2);
    second_half(0.5);
    its_first_fifth(1.0);
    its_first_fifth(2.0); // past the end: clamped
    second_half(-1.0);    // before the start: clamped
    ASSERT_EQ(seen.size(), 4u);
    EXPECT_DOUBLE_EQ(seen[0], 0.75);
    EXPECT_DOUBLE_EQ(seen[1], 0.6);
    EXPECT_DOUBLE_EQ(seen[2], 0.6);
    EXPECT_DOUBLE_EQ(seen[3], 0.5);
    // No callback: the parts are none either.
    EXPECT_FALSE(part(Progress(), 0, 1));
}
