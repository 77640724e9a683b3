// Irradiance: the SH basis and kernel constants against quadrature and
// closed forms; exact convolution against an independent double-precision
// brute force, the white furnace, a single bright texel's lobe, layout
// independence, SH against exact.
#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "texkit/algo/ibl/irradiance.h"
#include "texkit/core/error.h"

#include "test_util.h"

using namespace texkit;
using namespace texkit::env;

namespace {

Image constant_latlong(int w, int h, float v)
{
    Image img(w, h, 3);
    std::fill(img.pixels.begin(), img.pixels.end(), v);
    return img;
}

Environment latlong_env(const Image& img, Convention c = Convention::gl)
{
    return Environment({ img }, Layout::latlong, c, Projection::equirect, "t");
}

} // namespace

TEST(Irradiance, ShBasisIsOrthonormal)
{
    const int order = 8, nk = sh_count(order);
    const Quadrature q          = gauss_legendre(24);
    const std::vector<double>&z = q.x, &wz = q.w;
    const int nphi = 48; // exact for trigonometric degree < 48
    std::vector<double> gram(std::size_t(nk) * nk, 0.0), y(nk);
    for (std::size_t i = 0; i < z.size(); ++i)
        for (int j = 0; j < nphi; ++j) {
            double phi = 2 * M_PI * j / nphi, s = std::sqrt(1 - z[i] * z[i]);
            sh_basis(order, { float(s * std::cos(phi)), float(s * std::sin(phi)), float(z[i]) },
                     y.data());
            double wt = wz[i] * 2 * M_PI / nphi;
            for (int a = 0; a < nk; ++a)
                for (int b = 0; b < nk; ++b)
                    gram[std::size_t(a) * nk + b] += wt * y[a] * y[b];
        }
    for (int a = 0; a < nk; ++a)
        for (int b = 0; b < nk; ++b)
            EXPECT_NEAR(gram[std::size_t(a) * nk + b], a == b ? 1.0 : 0.0, 2e-6)
                << a << "," << b;
}

TEST(Irradiance, ShBasisHasRamamoorthiHanrahansConstantsAndSigns)
{
    const float x = 0.48f, y = -0.6f, z = std::sqrt(1 - x * x - y * y);
    double v[9];
    sh_basis(2, { x, y, z }, v);
    EXPECT_NEAR(v[0], 0.282095, 1e-6);
    EXPECT_NEAR(v[1], 0.488603 * y, 1e-6); // l=1, m=-1
    EXPECT_NEAR(v[2], 0.488603 * z, 1e-6);
    EXPECT_NEAR(v[3], 0.488603 * x, 1e-6);
    EXPECT_NEAR(v[4], 1.092548 * x * y, 1e-6);
    EXPECT_NEAR(v[5], 1.092548 * y * z, 1e-6);
    EXPECT_NEAR(v[6], 0.315392 * (3 * z * z - 1), 1e-6);
    EXPECT_NEAR(v[7], 1.092548 * x * z, 1e-6);
    EXPECT_NEAR(v[8], 0.546274 * (x * x - y * y), 1e-6);
}

TEST(Irradiance, LambertConstantsMatchTheirIntegral)
{
    // A_l = 2 pi * integral over [0, 1] of P_l(t) t dt.
    const Quadrature q = gauss_legendre(40);
    EXPECT_NEAR(sh_lambert(0), M_PI, 1e-12);
    EXPECT_NEAR(sh_lambert(1), 2 * M_PI / 3, 1e-12);
    EXPECT_NEAR(sh_lambert(2), M_PI / 4, 1e-12);
    EXPECT_NEAR(sh_lambert(4), -M_PI / 24, 1e-12);
    for (int l = 0; l <= 12; ++l) {
        double integral = 0;
        for (std::size_t i = 0; i < q.x.size(); ++i) {
            double u = 0.5 * (q.x[i] + 1); // on [0, 1]
            integral += 0.5 * q.w[i] * legendre(l, u) * u;
        }
        EXPECT_NEAR(sh_lambert(l), 2 * M_PI * integral, 1e-9) << l;
    }
}

TEST(Irradiance, WhiteFurnaceForBothMethodsAndLayouts)
{
    for (Convention c : { Convention::openexr, Convention::gl }) {
        // The sums approximate the cosine's integral to O(texel^2): 1e-4
        // at these sizes.
        Environment ll = latlong_env(constant_latlong(256, 128, 0.7f), c);
        Image cube(64, 384, 3);
        std::fill(cube.pixels.begin(), cube.pixels.end(), 0.7f);
        Environment cb({ cube }, Layout::vstrip, c, Projection::equirect, "t");
        for (const Environment* env : { &ll, &cb }) {
            ExactIrradiance exact(*env);
            ShCoefficients sh = project_sh(*env, 2);
            for (Vec3 n : { Vec3 { 0, 1, 0 }, Vec3 { 0, -1, 0 }, normalize(Vec3 { 1, 2, 3 }),
                            normalize(Vec3 { -0.3f, 0.1f, -1 }) }) {
                double e[3];
                exact.irradiance(n, e);
                EXPECT_NEAR(e[0] / M_PI, 0.7, 0.7e-4);
                double y[9], v = 0;
                sh_basis(2, n, y);
                for (int k = 0; k < 9; ++k) {
                    int l = int(std::sqrt(double(k)));
                    v += sh_lambert(l) * sh.c[std::size_t(k) * 3] * y[k];
                }
                EXPECT_NEAR(v / M_PI, 0.7, 0.7e-4);
            }
        }
    }
}

TEST(Irradiance, ExactEqualsAnIndependentBruteForce)
{
    // A small random lat-long (area texels): E(n) recomputed here in double
    // from the map's definition, texel by texel.
    const int w = 32, h = 16;
    Image img       = texkit_test::random_image(w, h, 3, 9);
    Environment env = latlong_env(img);
    ExactIrradiance exact(env);
    for (int k = 0; k < 50; ++k) {
        double a = 0.37 * k, b = 0.11 * k - 2.5;
        double n[3]   = { std::cos(a) * std::cos(b), std::sin(b), std::sin(a) * std::cos(b) };
        double ref[3] = { 0, 0, 0 };
        for (int y = 0; y < h; ++y) {
            double top = M_PI / 2 - M_PI * y / h, bottom = M_PI / 2 - M_PI * (y + 1) / h;
            double lat   = M_PI / 2 - M_PI * (y + 0.5) / h;
            double omega = 2 * M_PI / w * (std::sin(top) - std::sin(bottom));
            for (int x = 0; x < w; ++x) {
                double lon  = M_PI - 2 * M_PI * (x + 0.5) / w;
                double d[3] = { std::sin(lon) * std::cos(lat), std::sin(lat),
                                std::cos(lon) * std::cos(lat) };
                double c    = std::max(0.0, n[0] * d[0] + n[1] * d[1] + n[2] * d[2]);
                for (int ch = 0; ch < 3; ++ch)
                    ref[ch] += img.at(x, y)[ch] * omega * c;
            }
        }
        double e[3];
        exact.irradiance({ float(n[0]), float(n[1]), float(n[2]) }, e);
        for (int ch = 0; ch < 3; ++ch)
            EXPECT_NEAR(e[ch], ref[ch], 1e-5 * ref[ch]) << k;
    }
}

TEST(Irradiance, ExactTreeEqualsTheTexelSumOnLargerMaps)
{
    // Maps deep enough for several levels of the quadtree (and a probe,
    // whose texels outside the disc weigh nothing): E(n) against the plain
    // sum over Environment::texel, to rounding. A node's cone too narrow
    // would count texels below the horizon linearly (negative cosines):
    // errors of 1e-4 of the total and more.
    Image ll    = texkit_test::random_image(256, 128, 3, 21);
    Image cube  = texkit_test::random_image(40, 240, 3, 22);
    Image probe = texkit_test::random_image(96, 96, 3, 23);
    std::vector<Environment> envs;
    envs.push_back(latlong_env(ll));
    envs.emplace_back(std::vector<Image> { cube }, Layout::vstrip, Convention::gl,
                      Projection::equirect, "t");
    envs.emplace_back(std::vector<Image> { probe }, Layout::angular, Convention::openexr,
                      Projection::equirect, "t");
    for (const Environment& env : envs) {
        ExactIrradiance exact(env);
        double total = 0;
        for (int i = 0; i < env.images(); ++i)
            for (int y = 0; y < env.image_height(i); ++y)
                for (int x = 0; x < env.image_width(i); ++x)
                    total += env.texel(i, x, y).omega * env.texel(i, x, y).value[0];
        double worst = 0;
        for (int k = 0; k < 120; ++k) {
            const double a = 0.537 * k, b = std::asin(std::fmod(0.0191 * k, 2.0) - 1);
            const Vec3 n { float(std::cos(a) * std::cos(b)), float(std::sin(b)),
                           float(std::sin(a) * std::cos(b)) };
            double ref = 0;
            for (int i = 0; i < env.images(); ++i)
                for (int y = 0; y < env.image_height(i); ++y)
                    for (int x = 0; x < env.image_width(i); ++x) {
                        const Environment::Texel t = env.texel(i, x, y);
                        const double c = double(n.x) * t.dir.x + double(n.y) * t.dir.y
                                         + double(n.z) * t.dir.z;
                        if (c > 0)
                            ref += t.omega * t.value[0] * c;
                    }
            double e[3];
            exact.irradiance(n, e);
            worst = std::max(worst, std::fabs(e[0] - ref) / total);
        }
        EXPECT_LT(worst, 1e-9) << name_of(layout_names, env.layout());
    }
}

TEST(Irradiance, OneBrightTexelGivesTheClampedCosineLobe)
{
    const int w = 64, h = 32;
    Image img    = constant_latlong(w, h, 0);
    const int tx = 40, ty = 11;
    img.at(tx, ty)[0]    = 1000;
    Environment env      = latlong_env(img);
    Environment::Texel t = env.texel(0, tx, ty);
    ExactIrradiance exact(env);
    for (int k = 0; k < 200; ++k) {
        double a = 0.731 * k, b = std::asin(std::fmod(0.0173 * k, 2.0) - 1);
        Vec3 n { float(std::cos(a) * std::cos(b)), float(std::sin(b)),
                 float(std::sin(a) * std::cos(b)) };
        double e[3];
        exact.irradiance(n, e);
        double lobe = 1000 * t.omega * std::max(0.0f, dot(n, t.dir));
        EXPECT_NEAR(e[0], lobe, 1e-6 * 1000 * t.omega);
        EXPECT_EQ(e[1], 0);
    }
}

TEST(Irradiance, SameSceneAsCubeAndLatLongGivesTheSameIrradiance)
{
    // A smooth scene as a lat-long, and rendered into a cube.
    const int w = 128, h = 64;
    Image img(w, h, 3);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            float* p = img.at(x, y);
            p[0]     = 1 + std::sin(0.1f * x) * std::cos(0.2f * y);
            p[1]     = float(y) / h;
            p[2]     = x < w / 2 ? 2.0f : 0.5f;
        }
    Environment ll           = latlong_env(img);
    std::vector<Image> faces = render_cube(ll, Convention::gl, 48, 4);
    Environment cb(std::move(faces), Layout::faces, Convention::gl, Projection::equirect, "t");
    ExactIrradiance a(ll), b(cb);
    double worst = 0;
    for (int k = 0; k < 100; ++k) {
        Vec3 n =
            normalize(Vec3 { std::sin(1.3f * k), std::cos(0.7f * k), std::sin(0.37f * k + 1) });
        double ea[3], eb[3];
        a.irradiance(n, ea);
        b.irradiance(n, eb);
        for (int c = 0; c < 3; ++c)
            worst = std::max(worst, std::fabs(ea[c] - eb[c]) / ea[c]);
    }
    EXPECT_LT(worst, 0.01);
}

TEST(Irradiance, ShOrderTwoIsCloseToExactOnASmoothMap)
{
    const int w = 128, h = 64;
    Image img(w, h, 1);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x)
            img.at(x, y)[0] =
                1 + 0.8f * std::sin(2 * float(M_PI) * x / w) * std::sin(float(M_PI) * y / h);
    Environment env = latlong_env(img);
    ExactIrradiance exact(env);
    ShCoefficients sh = project_sh(env, 2);
    double worst      = 0;
    for (int k = 0; k < 100; ++k) {
        Vec3 n =
            normalize(Vec3 { std::sin(1.3f * k), std::cos(0.7f * k), std::sin(0.37f * k + 1) });
        double e, y[9], v = 0;
        exact.irradiance(n, &e);
        sh_basis(2, n, y);
        for (int i = 0; i < 9; ++i)
            v += sh_lambert(int(std::sqrt(double(i)))) * sh.c[std::size_t(i)] * y[i];
        worst = std::max(worst, std::fabs(v - e) / e);
    }
    EXPECT_LT(worst, 0.02); // R&H: order 2 keeps ~99% of the kernel's energy
}

TEST(Irradiance, CoefficientTextRoundTripsAndRefusesBadFiles)
{
    ShCoefficients sh;
    sh.order    = 2;
    sh.channels = 3;
    for (int i = 0; i < 27; ++i)
        sh.c.push_back(0.1 * i - 1.3);
    std::string text = format_sh(sh);
    EXPECT_EQ(text.substr(0, 6), "0 0 -1");
    ShCoefficients back = parse_sh(text, "f");
    ASSERT_EQ(back.order, 2);
    ASSERT_EQ(back.channels, 3);
    for (int i = 0; i < 27; ++i)
        EXPECT_NEAR(back.c[std::size_t(i)], sh.c[std::size_t(i)], 1e-8);
    EXPECT_THROW(parse_sh("0 0 1 2 3\n1 1 1 2 3\n", "f"), Error);  // m out of order
    EXPECT_THROW(parse_sh("0 0 1 2 3\n1 -1 1 2\n", "f"), Error);   // ragged
    EXPECT_THROW(parse_sh("0 0 1 2 3\n1 -1 1 2 3\n", "f"), Error); // incomplete order
    EXPECT_THROW(parse_sh("hello\n", "f"), Error);
    EXPECT_THROW(parse_sh("", "f"), Error);
}

TEST(Irradiance, AutoShWindowIsTheWidestWithoutNegativeIrradiance)
{
    // The smallest irradiance of order-2 SH windowed at w, over 40000
    // random directions (an independent search from auto_sh_window's).
    auto smallest = [](const ShCoefficients& sh, double w) {
        ShCoefficients s = sh;
        window_sh(s, w);
        std::mt19937 rng(7);
        std::normal_distribution<float> g;
        double lowest = 1e300;
        for (int k = 0; k < 40000; ++k) {
            const Vec3 d = normalize(Vec3 { g(rng), g(rng), g(rng) });
            double y[9], e = 0;
            sh_basis(2, d, y);
            for (int i = 0; i < 9; ++i)
                e += sh_lambert(i == 0 ? 0 : i < 4 ? 1 : 2) * s.c[std::size_t(i)] * y[i];
            lowest = std::min(lowest, e);
        }
        return lowest;
    };
    // A sun alone (L = 100 delta(d - s)): unwindowed order 2 rings below 0.
    ShCoefficients sun;
    sun.channels = 1;
    sun.c.resize(9);
    double y[9];
    sh_basis(2, normalize(Vec3 { 0.3f, 0.8f, -0.5f }), y);
    for (int i = 0; i < 9; ++i)
        sun.c[std::size_t(i)] = 100 * y[i];
    ASSERT_LT(smallest(sun, 1e9), 0);
    const double w = auto_sh_window(sun);
    EXPECT_GE(smallest(sun, w), -1e-9 * 100) << w;
    EXPECT_LT(smallest(sun, w + 0.5), 0) << w;
    // The sun's irradiance is zonal about it: by the addition theorem
    // 100/(4 pi) sum_l (2l+1) A_l w_l P_l(t), t the cosine to the sun, a
    // quadratic in t whose least value on [-1, 1] is in closed form. The
    // widest cutoff keeping it >= 0, by bisection on that: cmgen's search
    // ends within 0.1 of a band below it.
    auto zonal_min = [](double cutoff) {
        auto win = [&](int l) {
            const double x = M_PI * l / cutoff;
            return l < cutoff ? std::pow(std::sin(x) / x, 4) : 0.0;
        };
        const double a = 5 * (M_PI / 4) * win(2) * 1.5, b = 3 * (2 * M_PI / 3) * win(1),
                     c = M_PI - 5 * (M_PI / 4) * win(2) * 0.5;
        auto f         = [&](double t) { return c + t * (b + t * a); };
        double lowest  = std::min(f(-1), f(1));
        if (a > 0 && std::abs(b / (2 * a)) <= 1)
            lowest = std::min(lowest, f(-b / (2 * a)));
        return lowest;
    };
    double lo = 1, hi = 13;
    for (int i = 0; i < 60; ++i)
        (zonal_min(0.5 * (lo + hi)) < 0 ? hi : lo) = 0.5 * (lo + hi);
    EXPECT_LE(w, lo + 1e-9);
    EXPECT_GE(w, lo - 0.1) << "the widest is " << lo;
    // A sky already nowhere negative keeps (nearly) all of its bands: the
    // bisection ends within 0.1 of 13.
    ShCoefficients sky = sun;
    sky.c[0] += 100; // a bright uniform sky under the sun
    EXPECT_GE(auto_sh_window(sky), 12.9);
    // Three channels: the narrowest of the three cutoffs (each channel's
    // bisection starts below the cutoff so far, as cmgen's does: the same
    // boundary to its 0.1 of a band).
    ShCoefficients rgb;
    rgb.channels = 3;
    for (int i = 0; i < 9; ++i)
        rgb.c.insert(rgb.c.end(),
                     { sky.c[std::size_t(i)], sun.c[std::size_t(i)], sky.c[std::size_t(i)] });
    EXPECT_NEAR(auto_sh_window(rgb), w, 0.1);
    ShCoefficients third;
    third.order = 3;
    third.c.resize(16 * 3);
    EXPECT_THROW(auto_sh_window(third), Error);
}

TEST(Irradiance, PhongLobeConstantsAndExponentOneIsTheDiffuseMap)
{
    for (int l = 0; l <= 8; ++l)
        EXPECT_NEAR(sh_phong(l, 1), sh_lambert(l) / M_PI, 1e-12) << l;
    EXPECT_NEAR(sh_phong(0, 37), 1, 1e-12); // normalised: a white furnace
    const int w = 64, h = 32;
    Image img       = texkit_test::random_image(w, h, 3, 4);
    Environment env = latlong_env(img);
    ExactIrradiance exact(env);
    for (int k = 0; k < 40; ++k) {
        Vec3 n =
            normalize(Vec3 { std::sin(1.3f * k), std::cos(0.7f * k), std::sin(0.37f * k + 1) });
        double d[3], p[3];
        exact.irradiance(n, d);
        exact.phong(n, 1, p);
        for (int c = 0; c < 3; ++c)
            EXPECT_NEAR(p[c], d[c], 1e-9 * d[c]);
    }
}

TEST(Irradiance, PhongOfOneBrightTexelIsTheLobe)
{
    const int w = 64, h = 32;
    Image img            = constant_latlong(w, h, 0);
    img.at(20, 9)[1]     = 50;
    Environment env      = latlong_env(img);
    Environment::Texel t = env.texel(0, 20, 9);
    ExactIrradiance exact(env);
    for (double e : { 8.0, 100.0 })
        for (int k = 0; k < 100; ++k) {
            Vec3 r = normalize(
                t.dir + Vec3 { 0.05f * std::sin(0.9f * k), 0.05f * std::cos(1.7f * k), 0.02f });
            double s[3];
            exact.phong(r, e, s);
            EXPECT_NEAR(s[1], 50 * t.omega * std::pow(std::max(0.0f, dot(r, t.dir)), e),
                        1e-5 * 50 * t.omega); // float directions
        }
}

TEST(Irradiance, PhongWhiteFurnace)
{
    Environment env = latlong_env(constant_latlong(512, 256, 2));
    ExactIrradiance exact(env);
    for (double e : { 4.0, 50.0 })
        for (Vec3 r : { Vec3 { 0, 1, 0 }, normalize(Vec3 { 1, 0.2f, -0.5f }) }) {
            double s[3];
            exact.phong(r, e, s);
            EXPECT_NEAR(s[0] * (e + 1) / (2 * M_PI), 2, 2e-3) << e;
        }
}

TEST(Irradiance, GgxIsANormalisedAverageThatSharpensToTheMap)
{
    // Against an independent computation of Karis's weights on a small map.
    const int w = 32, h = 16;
    Image img       = texkit_test::random_image(w, h, 1, 6);
    Environment env = latlong_env(img);
    ExactIrradiance exact(env);
    const double alpha = 0.3 * 0.3, a2 = alpha * alpha;
    for (int k = 0; k < 20; ++k) {
        Vec3 r =
            normalize(Vec3 { std::sin(1.3f * k), std::cos(0.7f * k), std::sin(0.37f * k + 1) });
        double num = 0, den = 0;
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x) {
                Environment::Texel t = env.texel(0, x, y);
                double c             = dot(r, t.dir);
                if (c <= 0)
                    continue;
                double nh2 = (1 + c) / 2, q = nh2 * (a2 - 1) + 1;
                double wt = c * a2 / (M_PI * q * q) * t.omega;
                num += wt * t.value[0];
                den += wt;
            }
        double g;
        exact.ggx(r, alpha, &g);
        EXPECT_NEAR(g, num / den, 1e-6 * (num / den)) << k;
    }
    // A smooth map seen through a very narrow lobe is the map itself.
    Image smooth(256, 128, 1);
    for (int y = 0; y < 128; ++y)
        for (int x = 0; x < 256; ++x)
            smooth.at(x, y)[0] = 2 + std::sin(0.05f * x) * std::cos(0.03f * y);
    Environment senv = latlong_env(smooth);
    ExactIrradiance sharp(senv);
    for (int k = 0; k < 20; ++k) {
        Vec3 r = normalize(
            Vec3 { std::sin(1.3f * k), 0.5f * std::cos(0.7f * k), std::sin(0.37f * k + 1) });
        double g;
        float direct;
        sharp.ggx(r, 0.05 * 0.05, &g);
        senv.sample(r, &direct);
        EXPECT_NEAR(g, direct, 0.02 * direct) << k;
    }
}

namespace {

// An HDR sky: smooth colour, grain, and a small sun 2000 times brighter.
Image hdr_sky(int w, int h)
{
    Image img = texkit_test::random_image(w, h, 3, 11);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            float* p      = img.at(x, y);
            const float u = float(x) / float(w), v = float(y) / float(h);
            const bool sun =
                std::abs(u - 0.3f) < 1.5f / float(w) && std::abs(v - 0.3f) < 1.5f / float(h);
            for (int c = 0; c < 3; ++c)
                p[c] = sun ? 2000.0f
                           : (0.2f + 0.8f * v + 0.3f * u * float(c)) * (0.8f + 0.4f * p[c]);
        }
    return img;
}

Vec3 test_direction(int k)
{
    return normalize(Vec3 { std::sin(1.3f * k), std::cos(0.7f * k), std::sin(0.37f * k + 1) });
}

} // namespace

TEST(LobeTree, GgxRemainderBoundHoldsAndIsTheChordsBound)
{
    // The tree's error bound rests on 0 <= w(c) - T(c) <= K (c - c0)^4 for c
    // in (0, cmax], T the cubic Taylor polynomial about c0 and K
    // remainder_factor(c0, cmax). Checked on a grid of lobes, centres and
    // cosines, with the derivatives against central differences. A K of
    // w''''(c0) / 24 alone (no chord term) fails here.
    for (double alpha : { 0.01, 0.0625, 0.25, 0.5, 0.9 }) {
        const GgxWeight w(alpha);
        double worst_use = 0; // the largest R / (K x^4): how tight
        for (int i = 1; i <= 40; ++i) {
            const double c0 = i / 40.0;
            double d[4];
            w.derivatives(c0, d);
            // A step well inside the weight's own scale, q / |B|.
            const double h = 1e-4 * std::min(c0, (w.A + w.B * c0) / -w.B);
            auto diff      = [&](int n) {
                double dl[4], dr[4];
                w.derivatives(c0 - h, dl), w.derivatives(c0 + h, dr);
                return (dr[n] - dl[n]) / (2 * h);
            };
            if (c0 < 1) {
                for (int n = 0; n < 3; ++n)
                    EXPECT_NEAR(diff(n), d[n + 1], 1e-6 * std::abs(d[n + 1]))
                        << alpha << " " << c0 << " " << n;
                EXPECT_NEAR(diff(3), w.fourth(c0), 1e-6 * w.fourth(c0)) << alpha << " " << c0;
            }
            for (int j = i; j <= 40; ++j) {
                const double cmax = j / 40.0, K = w.remainder_factor(c0, cmax);
                // The tree's fused form gives the same numbers.
                double fd[4], gap, fK, at_max;
                w.taylor_and_remainder(c0, c0 / 2, cmax, fd, &gap, &fK, &at_max);
                ASSERT_NEAR(fK, K, 1e-12 * K);
                ASSERT_NEAR(at_max, w(cmax), 1e-12 * w(cmax));
                for (int n = 0; n < 4; ++n)
                    ASSERT_NEAR(fd[n], d[n], 1e-12 * std::abs(d[n]));
                const double x1 = c0 / 2 - c0, x2 = cmax - c0;
                auto rest_at = [&](double c, double x) {
                    return w(c) - (d[0] + x * (d[1] + x * (d[2] / 2 + x * d[3] / 6)));
                };
                ASSERT_NEAR(gap, std::max({ 0.0, rest_at(c0 / 2, x1), rest_at(cmax, x2) }),
                            1e-9 * w(cmax));
                for (int k = 1; k <= 80; ++k) {
                    const double c = cmax * k / 80, x = c - c0;
                    const double rest =
                        w(c) - (d[0] + x * (d[1] + x * (d[2] / 2 + x * d[3] / 6)));
                    const double bound = K * x * x * x * x;
                    ASSERT_GE(rest, -1e-9 * w(c)) << alpha << " " << c0 << " " << c;
                    ASSERT_LE(rest, bound + 1e-9 * w(c))
                        << alpha << " " << c0 << " " << cmax << " " << c;
                    if (bound > 1e-6 * w(c))
                        worst_use = std::max(worst_use, rest / bound);
                }
            }
        }
        EXPECT_GT(worst_use, 0.5) << alpha; // a bound, and not a loose one
    }
}

TEST(LobeTree, WhiteFurnaceAtEveryTolerance)
{
    // A constant environment comes back exactly: the radiance and the
    // weight are approximated by the same polynomials over the same nodes.
    for (bool cube : { false, true }) {
        std::vector<Image> images;
        for (int f = 0; f < (cube ? 6 : 1); ++f)
            images.push_back(constant_latlong(cube ? 24 : 96, cube ? 24 : 48, 2.5f));
        Environment env(images, cube ? Layout::faces : Layout::latlong, Convention::gl,
                        Projection::equirect, "t");
        LobeTree tree(env);
        for (double rough : { 0.1, 0.5, 1.0 })
            for (double tol : { 0.0, 1e-3, 1e-2, 0.1 })
                for (int k = 0; k < 10; ++k) {
                    double g[3];
                    tree.ggx(test_direction(k), rough * rough, tol, g);
                    for (double v : g)
                        ASSERT_NEAR(v, 2.5, 2.5e-6) << cube << " " << rough << " " << tol;
                }
    }
}

TEST(LobeTree, WithinItsToleranceOfTheTexelByTexelSum)
{
    // Against ExactIrradiance's brute force on an HDR sky with a sun: every
    // direction within the stated bound (2 tolerance), and tolerance 0 the
    // brute force itself (to float storage).
    Environment env = latlong_env(hdr_sky(256, 128));
    ExactIrradiance exact(env);
    LobeTree tree(env);
    for (double rough : { 0.1, 0.3, 0.6, 1.0 })
        for (double tol : { 0.0, 1e-3, 1e-2, 3e-2 }) {
            double worst = 0;
            for (int k = 0; k < 40; ++k) {
                const Vec3 r = test_direction(k);
                double want[3], got[3];
                exact.ggx(r, rough * rough, want);
                tree.ggx(r, rough * rough, tol, got);
                for (int c = 0; c < 3; ++c)
                    worst = std::max(worst, std::abs(got[c] / want[c] - 1));
            }
            EXPECT_LE(worst, 2 * tol + 1e-5) << "roughness " << rough << " tolerance " << tol;
        }
}

TEST(LobeTree, IrradianceWithinItsToleranceOfTheExactSum)
{
    // The cosine through the tree (--method tree) against ExactIrradiance
    // on an HDR sky with a sun: each channel within tolerance of the
    // channels' summed irradiance (the bound is on the radiance's
    // magnitude), tolerance 0 the exact sum itself (to float storage).
    // Fails if the nodes the horizon crosses are kept whole (a sun low on
    // a direction's horizon) or if a node's sums are not exact.
    Environment env = latlong_env(hdr_sky(256, 128));
    ExactIrradiance exact(env);
    LobeTree tree(env);
    for (double tol : { 0.0, 1e-3, 1e-2 }) {
        double worst = 0;
        for (int k = 0; k < 60; ++k) {
            const Vec3 n = test_direction(k);
            double want[3], got[3];
            exact.irradiance(n, want);
            tree.irradiance(n, tol, got);
            const double total = want[0] + want[1] + want[2];
            for (int c = 0; c < 3; ++c)
                worst = std::max(worst, std::abs(got[c] - want[c]) / total);
        }
        EXPECT_LE(worst, tol + 1e-6) << "tolerance " << tol;
        if (tol == 0)
            EXPECT_LE(worst, 1e-6);
    }
}

TEST(LobeTree, CostIsSetByTheLobeNotByTheInput)
{
    // The nodes and texels looked at per direction, on the same sky at
    // 256x128 and 1024x512 (16 times the texels): about the same number,
    // and a small share of the larger map's 524288 texels.
    Environment small = latlong_env(hdr_sky(256, 128));
    Environment large = latlong_env(hdr_sky(1024, 512));
    LobeTree ts(small), tl(large);
    for (double rough : { 0.25, 0.5, 1.0 }) {
        double vs = 0, vl = 0, g[3];
        for (int k = 0; k < 20; ++k) {
            ts.ggx(test_direction(k), rough * rough, 1e-2, g);
            vs += double(LobeTree::last_visits());
            tl.ggx(test_direction(k), rough * rough, 1e-2, g);
            vl += double(LobeTree::last_visits());
        }
        EXPECT_LT(vl, 2.5 * vs) << rough;
        EXPECT_LT(vl / 20, 0.01 * 524288) << rough;
    }
}

TEST(LobeTree, NarrowLobesStayWithinTheMapsRange)
{
    // A lobe about a texel wide (roughness 0.03-0.08 on a 1024x512 map, as
    // three.js's and cmgen's sharpest levels) is a normalised average, so
    // every direction's value lies within the map's range. Fails if a
    // node's cubic in floats, far off for such a lobe, is kept with a
    // bound that rounded to 0 (texels then came out 0, or negative sums).
    Image sky   = hdr_sky(1024, 512);
    float lo[3] = { 1e30f, 1e30f, 1e30f }, hi[3] = {};
    for (int y = 0; y < sky.height; ++y)
        for (int x = 0; x < sky.width; ++x)
            for (int c = 0; c < 3; ++c)
                lo[c] = std::min(lo[c], sky.at(x, y)[c]),
                hi[c] = std::max(hi[c], sky.at(x, y)[c]);
    Environment env = latlong_env(sky);
    LobeTree tree(env);
    for (double rough : { 0.03, 0.0539, 0.0762 }) {
        int outside = 0;
        for (int k = 0; k < 20000; ++k) {
            double g[3];
            tree.ggx(test_direction(k), rough * rough, 1e-2, g);
            for (int c = 0; c < 3; ++c)
                outside += !(g[c] >= lo[c] * 0.98 && g[c] <= hi[c]);
        }
        EXPECT_EQ(outside, 0) << "roughness " << rough;
    }
}
