// texrender's scene: each object's intersection against its own
// parameterisation, the parameterisation's derivatives against finite
// differences, the cameras' film maps against their rays, Perlin's noise.
#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "texkit/algo/render/scene.h"
#include "texkit/core/check.h"
#include "texkit/core/error.h"

using namespace texkit::scene;

namespace {

const ObjectKind all_objects[]    = { ObjectKind::plane, ObjectKind::sphere, ObjectKind::torus,
                                      ObjectKind::cube, ObjectKind::teapot };
const ObjectKind closed_objects[] = { ObjectKind::sphere, ObjectKind::torus, ObjectKind::cube,
                                      ObjectKind::teapot };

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
            // Outward: away from the centre (the torus: its tube's centre;
            // the teapot: below, from outside).
            V3 centre = k == ObjectKind::torus ? normalize(V3 { p.P.x, 0, p.P.z }) : V3 {};
            if (k != ObjectKind::plane && k != ObjectKind::teapot)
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
            int face       = i % obj.faces();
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
            if (q.face != p.face)
                continue; // a teapot patch edge, shared by two patches
            EXPECT_NEAR(q.s, p.s, 1e-7);
            EXPECT_NEAR(q.t, p.t, 1e-7);
            expect_near(q.N, p.N, 1e-6, "normal");
        }
        EXPECT_GT(hits, k == ObjectKind::teapot ? 150 : 200) << int(k);
    }
}

TEST(SceneObject, NormalsFaceRaysFromOutside)
{
    // Rays from far away towards the object: wherever one first meets the
    // surface, it meets its outer side (N against the ray), on the ray. For
    // the teapot this checks each patch's orientation, found by the library
    // itself; Newell's teapot is not closed (the spout's mouth, the gap
    // under the lid's rim), so a few rays see an inside there.
    std::mt19937 rng(13);
    std::normal_distribution<double> g;
    for (ObjectKind k : closed_objects) {
        Object obj(k);
        int hits = 0, inside = 0, off = 0;
        for (int i = 0; i < 4000; ++i) {
            V3 o = 10.0 * normalize(V3 { g(rng), g(rng), g(rng) });
            V3 a = 0.6 * V3 { g(rng), g(rng), g(rng) };
            double l;
            SurfacePoint p;
            if (!obj.intersect(o, a - o, l, p))
                continue;
            ++hits;
            inside += dot(p.N, normalize(a - o)) > 0;
            double miss = length(o + l * normalize(a - o) - p.P);
            off += miss > 1e-7;
            EXPECT_LT(miss, 5e-3)
                << int(k); // (the teapot: the tessellation where Newton fails)
        }
        EXPECT_GT(hits, 1000) << int(k);
        const double allowed = k == ObjectKind::teapot ? 0.02 : 0;
        EXPECT_LE(inside, allowed * hits) << int(k) << ": " << inside << " of " << hits;
        EXPECT_LE(off, allowed * hits) << int(k) << ": " << off << " of " << hits;
    }
}

TEST(SceneObject, ConstantDisplacementGrowsTheSphere)
{
    // Every point moved 0.2 along its normal: a sphere of radius 1.2, its
    // normals radial, seen as such through the tessellation.
    Displacement d;
    d.height     = [](int, double, double) { return 0.5; };
    d.scale      = 0.4;
    d.resolution = 128;
    Object obj(ObjectKind::sphere, 1, d);
    EXPECT_NEAR(obj.bounding_radius(), 1.2, 1e-9);
    std::mt19937 rng(17);
    std::uniform_real_distribution<double> u(-1.1, 1.1);
    for (int i = 0; i < 500; ++i) {
        V3 o { u(rng), u(rng), 5 };
        double l;
        SurfacePoint p;
        bool hit  = obj.intersect(o, { 0, 0, -1 }, l, p);
        double r2 = o.x * o.x + o.y * o.y;
        if (std::fabs(std::sqrt(r2) - 1.2) < 0.01)
            continue; // the silhouette, where the tessellation's chords show
        EXPECT_EQ(hit, r2 < 1.44) << o.x << "," << o.y;
        if (!hit)
            continue;
        EXPECT_NEAR(length(p.P), 1.2, 1e-9);
        // The mesh's chord: a 1/128 turn sags R theta^2 / 8, about 4e-4,
        // along the normal; along the ray, over its cosine with the normal.
        double cosine = std::sqrt(1.44 - r2) / 1.2;
        EXPECT_NEAR(l, 5 - std::sqrt(1.44 - r2), 6e-4 / cosine);
        expect_near(p.N, normalize(p.P), 1e-6, "radial normal");
    }
    // A displaced plane never reaches the object (texrender's check refuses
    // it with a usage message); the object still holds to it.
    d.height = [](int, double, double) { return 1.0; };
    EXPECT_THROW(Object(ObjectKind::plane, 1, d), texkit::InternalError);
}

TEST(SceneObject, DisplacedFacesThatDoNotMeetLetNoRayThrough)
{
    // Each cube face lifted by its own height: the faces' edges part, and
    // the skirts hung from them must stop every ray aimed into the cube
    // (without them, rays along the edges pass into the inside).
    Displacement d;
    d.height     = [](int face, double, double) { return 0.05 * face; };
    d.scale      = 1;
    d.resolution = 8;
    Object obj(ObjectKind::cube, 1, d);
    std::mt19937 rng(19);
    std::normal_distribution<double> g;
    std::uniform_real_distribution<double> u(-0.98, 0.98);
    int inside = 0;
    for (int i = 0; i < 4000; ++i) {
        V3 o = 10.0 * normalize(V3 { g(rng), g(rng), g(rng) });
        V3 a { u(rng), u(rng), u(rng) }; // a point inside the undisplaced cube
        double l;
        SurfacePoint p;
        ASSERT_TRUE(obj.intersect(o, a - o, l, p));
        inside += l > length(a - o); // met beyond the point: it went in
    }
    EXPECT_EQ(inside, 0);
}

TEST(SceneObject, BlinnsBumpConvergesToDisplacementAsTheHeightShrinks)
{
    // A smooth height e f(s, t) on the sphere: Blinn's normal and the
    // displaced surface's true normal differ by O(e^2) (his formula drops
    // B dN/ds, which on a sphere only lengthens N, and terms in Bs Bt).
    auto f  = [](double s, double t) { return std::sin(2 * M_PI * s) * std::sin(M_PI * t); };
    auto fs = [](double s, double t) {
        return 2 * M_PI * std::cos(2 * M_PI * s) * std::sin(M_PI * t);
    };
    auto ft = [](double s, double t) {
        return M_PI * std::sin(2 * M_PI * s) * std::cos(M_PI * t);
    };
    double previous = 0;
    for (double e : { 0.02, 0.01, 0.005 }) {
        Displacement d;
        d.height     = [&](int, double s, double t) { return f(s, t); };
        d.scale      = e;
        d.resolution = 8; // (the tessellation plays no part here)
        Object displaced(ObjectKind::sphere, 1, d), plain(ObjectKind::sphere);
        double worst = 0;
        for (double s = 0.05; s < 1; s += 0.1)
            for (double t = 0.15; t < 0.9; t += 0.1) {
                V3 bump  = blinn_normal(plain.at(0, s, t), e * fs(s, t), e * ft(s, t));
                V3 truth = displaced.at(0, s, t).N;
                worst    = std::max(worst, length(bump - truth));
            }
        if (previous > 0) {
            EXPECT_GT(previous / worst, 3.5) << "e " << e; // halving e quarters it
            EXPECT_LT(previous / worst, 4.5) << "e " << e;
        }
        EXPECT_LT(worst, 20 * e * e);
        previous = worst;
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
