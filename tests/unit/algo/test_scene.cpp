// texrender's scene: each object's intersection against its own
// parameterisation, the parameterisation's derivatives against finite
// differences, the cameras' film maps against their rays, Perlin's noise.
#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "texkit/algo/scene.h"

using namespace texkit::scene;

namespace {

const ObjectKind all_objects[] = { ObjectKind::plane, ObjectKind::sphere, ObjectKind::torus,
                                   ObjectKind::cube };

void expect_near(V3 a, V3 b, double tol, const char* what)
{
    EXPECT_NEAR(a.x, b.x, tol) << what;
    EXPECT_NEAR(a.y, b.y, tol) << what;
    EXPECT_NEAR(a.z, b.z, tol) << what;
}

} // namespace

TEST(SceneObject, DerivativesAreThoseOfThePositionAndNormalPointsOut)
{
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> u(0.05, 0.95);
    for (ObjectKind k : all_objects) {
        Object obj(k, 0.75);
        for (int i = 0; i < 200; ++i) {
            int face = k == ObjectKind::cube ? i % 6 : 0;
            double s = u(rng), t = u(rng), h = 1e-6;
            SurfacePoint p = obj.at(face, s, t);
            V3 ds = (1 / (2 * h)) * (obj.at(face, s + h, t).P - obj.at(face, s - h, t).P);
            V3 dt = (1 / (2 * h)) * (obj.at(face, s, t + h).P - obj.at(face, s, t - h).P);
            expect_near(p.Ps, ds, 1e-6 * (1 + length(ds)), "Ps");
            expect_near(p.Pt, dt, 1e-6 * (1 + length(dt)), "Pt");
            EXPECT_NEAR(length(p.N), 1, 1e-12);
            // Ps x Pt along the outward normal (Blinn's formula's orientation).
            EXPECT_GT(dot(cross(p.Ps, p.Pt), p.N), 0) << int(k);
            // Outward: away from the centre (the torus: its tube's centre).
            V3 centre = k == ObjectKind::torus ? normalize(V3 { p.P.x, 0, p.P.z }) : V3 {};
            if (k != ObjectKind::plane)
                EXPECT_GT(dot(p.N, p.P - centre), 0) << int(k);
        }
    }
}

TEST(SceneObject, ARayAimedAtASurfacePointHitsItThere)
{
    std::mt19937 rng(11);
    std::uniform_real_distribution<double> u(0.02, 0.98);
    for (ObjectKind k : all_objects) {
        Object obj(k, 1.25);
        int hits = 0;
        for (int i = 0; i < 300; ++i) {
            int face       = k == ObjectKind::cube ? i % 6 : 0;
            SurfacePoint p = obj.at(face, u(rng), u(rng));
            // From outside along the normal, a little off it.
            V3 o = p.P + 3.0 * normalize(p.N + V3 { 0.2, -0.1, 0.15 });
            double l;
            SurfacePoint q;
            if (!obj.intersect(o, p.P - o, l, q))
                continue;
            if (length(q.P - p.P) > 1e-6)
                continue; // something else of the object is in front (torus)
            ++hits;
            EXPECT_NEAR(l, length(p.P - o), 1e-6);
            EXPECT_EQ(q.face, p.face);
            EXPECT_NEAR(q.s, p.s, 1e-7);
            EXPECT_NEAR(q.t, p.t, 1e-7);
            expect_near(q.N, p.N, 1e-6, "normal");
        }
        EXPECT_GT(hits, 200) << int(k);
    }
}

TEST(SceneObject, SphereAndCubeClosedForms)
{
    Object sphere(ObjectKind::sphere), cube(ObjectKind::cube);
    double l;
    SurfacePoint p;
    ASSERT_TRUE(sphere.intersect({ 0, 0, 5 }, { 0, 0, -1 }, l, p));
    EXPECT_NEAR(l, 4, 1e-12);
    EXPECT_NEAR(p.s, 0.5, 1e-12); // facing +Z
    EXPECT_NEAR(p.t, 0.5, 1e-12);
    ASSERT_TRUE(sphere.intersect({ 5, 0, 0 }, { -1, 0, 0 }, l, p));
    EXPECT_NEAR(p.s, 0.75, 1e-12); // +X a quarter turn on
    EXPECT_FALSE(sphere.intersect({ 0, 1.01, 5 }, { 0, 0, -1 }, l, p));
    ASSERT_TRUE(cube.intersect({ 0.5, -0.5, 9 }, { 0, 0, -1 }, l, p));
    EXPECT_EQ(p.face, 4);
    EXPECT_NEAR(l, 8, 1e-12);
    EXPECT_NEAR(p.s, 0.75, 1e-12);
    EXPECT_NEAR(p.t, 0.25, 1e-12);
    ASSERT_TRUE(cube.intersect({ 0, 0, 0 }, { 0, 1, 0 }, l, p)); // from inside
    EXPECT_EQ(p.face, 2);
    Object torus(ObjectKind::torus);
    ASSERT_TRUE(torus.intersect({ 0, 0, 5 }, { 0, 0, -1 }, l, p));
    EXPECT_NEAR(l, 5 - 1.4, 1e-9);
    EXPECT_FALSE(torus.intersect({ 0, 5, 0 }, { 0, -1, 0 }, l, p)); // down the hole
}

TEST(SceneView, FilmMapSendsEachPointWhereItsRayPasses)
{
    for (bool ortho : { false, true }) {
        CameraSpec cam;
        cam.orthographic = ortho;
        cam.eye          = { 1, 2, 5 };
        cam.target       = { 0, 0.2, 0 };
        cam.fov          = 40;
        cam.half_size    = 1.5;
        View view(cam, 300, 200);
        V3 q { 0.1, 0.2, 0.3 }, pu { 0.01, 0, 0.002 }, pv { 0, -0.01, 0.003 };
        texkit::tf::Mat3 m = view.texture_to_film(q, pu, pv);
        for (double x : { 10.5, 150.0, 290.25 })
            for (double y : { 3.0, 100.5, 199.0 }) {
                V3 o, d;
                view.ray(x, y, o, d);
                EXPECT_NEAR(length(d), 1, 1e-12);
                // Where the ray meets the texture plane, in texels.
                V3 n       = cross(pu, pv);
                double l   = dot(q - o, n) / dot(d, n);
                V3 r       = o + l * d - q;
                double g00 = dot(pu, pu), g01 = dot(pu, pv), g11 = dot(pv, pv);
                double det         = g00 * g11 - g01 * g01;
                double a           = (g11 * dot(r, pu) - g01 * dot(r, pv)) / det;
                double b           = (g00 * dot(r, pv) - g01 * dot(r, pu)) / det;
                texkit::tf::Vec2 f = m.apply({ a, b });
                EXPECT_NEAR(f.x, x, 1e-7);
                EXPECT_NEAR(f.y, y, 1e-7);
            }
    }
}

TEST(Perlin, ZeroAtLatticePointsAndBounded)
{
    for (int x = -3; x <= 3; ++x)
        for (int y = -3; y <= 3; ++y)
            for (int z = -3; z <= 3; ++z)
                EXPECT_EQ(perlin({ double(x), double(y), double(z) }), 0.0);
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> u(-50, 50);
    double lo = 0, hi = 0;
    for (int i = 0; i < 100000; ++i) {
        double v = perlin({ u(rng), u(rng), u(rng) });
        lo       = std::min(lo, v);
        hi       = std::max(hi, v);
    }
    EXPECT_GE(lo, -1.1);
    EXPECT_LE(hi, 1.1);
    EXPECT_LT(lo, -0.5); // and not flat
    EXPECT_GT(hi, 0.5);
}

TEST(Perlin, GradientIsContinuousAcrossCellFaces)
{
    // The quintic fade makes the noise C2: the one-sided slopes at a cell
    // boundary agree (a cubic fade would too; linear interpolation would
    // not), and so do the second differences.
    std::mt19937 rng(5);
    std::uniform_real_distribution<double> u(0, 1);
    const double h = 1e-4;
    for (int i = 0; i < 200; ++i) {
        V3 p { 2.0, 5 + u(rng), -3 + u(rng) }; // on the face x = 2
        double f0 = perlin(p), fl = perlin(p - V3 { h, 0, 0 }), fr = perlin(p + V3 { h, 0, 0 });
        double fll = perlin(p - V3 { 2 * h, 0, 0 }), frr = perlin(p + V3 { 2 * h, 0, 0 });
        double left = (f0 - fl) / h, right = (fr - f0) / h;
        EXPECT_NEAR(left, right, 1e-3);
        double second_left  = (f0 - 2 * fl + fll) / (h * h),
               second_right = (frr - 2 * fr + f0) / (h * h);
        EXPECT_NEAR(second_left, second_right, 0.05);
    }
}

TEST(Perlin, TurbulenceDropsOctavesFinerThanTheFootprint)
{
    // With a footprint of 1/8, octaves of wavelength under 1/4 go: the sum
    // is that of octaves 0 and 1; half an octave finer, octave 2 comes in at
    // half weight.
    std::mt19937 rng(9);
    std::uniform_real_distribution<double> u(-10, 10);
    for (int i = 0; i < 100; ++i) {
        V3 p { u(rng), u(rng), u(rng) };
        double full = turbulence(p, 0);
        double two  = std::fabs(perlin(p)) + std::fabs(perlin(2.0 * p)) / 2;
        EXPECT_NEAR(turbulence(p, 0.125), two, 1e-12);
        EXPECT_NEAR(turbulence(p, 0.125 / std::sqrt(2.0)),
                    two + 0.5 * std::fabs(perlin(4.0 * p)) / 4, 1e-12);
        EXPECT_GE(full + 1e-12, turbulence(p, 0.125));
        EXPECT_NEAR(turbulence(p, 1e9), 0, 1e-12);
    }
}
