// filter/warp.h: the projective maps, the footprints the warps give each
// output pixel (polygon, Jacobian, horizon) and how footprints are moved
// and shrunk, against closed forms and finite differences.
#include <array>
#include <cmath>

#include <gtest/gtest.h>

#include "texkit/algo/filter/warp.h"
#include "texkit/core/error.h"

using namespace texkit;
using namespace texkit::tf;

TEST(Homography, SendsTheTextureCornersToTheQuad)
{
    std::array<Vec2, 4> q = { { { 10, 20 }, { 200, 35 }, { -5, 150 }, { 260, 240 } } };
    Mat3 h                = homography_from_quad(64, 32, q);
    const Vec2 corners[4] = { { 0, 0 }, { 64, 0 }, { 0, 32 }, { 64, 32 } };
    for (int k = 0; k < 4; ++k) {
        Vec2 p = h.apply(corners[k]);
        EXPECT_NEAR(p.x, q[k].x, 1e-9);
        EXPECT_NEAR(p.y, q[k].y, 1e-9);
    }
    // A projective map is fixed by four points: it sends the texture centre
    // where the diagonals of the quad cross.
    Vec2 c     = h.apply({ 32, 16 });
    auto cross = [](Vec2 a, Vec2 b, Vec2 p) {
        return (b.x - a.x) * (p.y - a.y) - (b.y - a.y) * (p.x - a.x);
    };
    EXPECT_NEAR(cross(q[0], q[3], c), 0, 1e-6);
    EXPECT_NEAR(cross(q[1], q[2], c), 0, 1e-6);
    Mat3 back = multiply(inverse(h), h);
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j)
            EXPECT_NEAR(back.m[i][j], i == j ? 1.0 : 0.0, 1e-12);
}

TEST(Homography, RefusesDegenerateQuads)
{
    std::array<Vec2, 4> line = { { { 0, 0 }, { 1, 1 }, { 2, 2 }, { 3, 3 } } };
    EXPECT_THROW(homography_from_quad(8, 8, line), Error);
    std::array<Vec2, 4> crossed = { { { 0, 0 }, { 10, 0 }, { 10, 10 }, { 0, 10 } } };
    EXPECT_THROW(homography_from_quad(8, 8, crossed), Error); // (0,h) and (w,h) swapped
}

TEST(PerspectiveWarp, PreImagesAreTheMappedPixelCornersAndTheJacobianIsRight)
{
    std::array<Vec2, 4> q = { { { 40, 30 }, { 90, 30 }, { 0, 100 }, { 128, 100 } } };
    Mat3 h                = homography_from_quad(256, 256, q);
    PerspectiveWarp warp(h);
    Mat3 g      = inverse(h);
    Footprint f = warp.footprint(60, 70);
    ASSERT_EQ(f.corners, 4);
    EXPECT_EQ(f.coverage, 1.0);
    const Vec2 px[4] = { { 60, 70 }, { 61, 70 }, { 61, 71 }, { 60, 71 } };
    for (int k = 0; k < 4; ++k) {
        Vec2 want = g.apply(px[k]);
        EXPECT_NEAR(f.polygon[k].x, want.x, 1e-9);
        EXPECT_NEAR(f.polygon[k].y, want.y, 1e-9);
    }
    const double e = 1e-5;
    Vec2 c = g.apply({ 60.5, 70.5 }), cx = g.apply({ 60.5 + e, 70.5 }),
         cy = g.apply({ 60.5, 70.5 + e });
    EXPECT_NEAR(f.centre.x, c.x, 1e-9);
    EXPECT_NEAR(f.dudx, (cx.x - c.x) / e, 1e-4);
    EXPECT_NEAR(f.dvdx, (cx.y - c.y) / e, 1e-4);
    EXPECT_NEAR(f.dudy, (cy.x - c.x) / e, 1e-4);
    EXPECT_NEAR(f.dvdy, (cy.y - c.y) / e, 1e-4);
}

TEST(PerspectiveWarp, PixelsBeyondTheHorizonSeeNothingAndCrossingOnesArePartial)
{
    // Side edges meet at y = 64 (the horizon); the square texture recedes to it.
    std::array<Vec2, 4> q = { { { 104, 100 }, { 152, 100 }, { 0, 256 }, { 256, 256 } } };
    PerspectiveWarp warp(homography_from_quad(512, 512, q));
    EXPECT_EQ(warp.footprint(128, 10).coverage, 0.0);
    EXPECT_EQ(warp.footprint(128, 63).coverage, 0.0);
    Footprint at = warp.footprint(128, 64); // the edge y = 64 is the horizon
    EXPECT_TRUE(at.unbounded);
    EXPECT_NEAR(at.coverage, 1.0, 1e-9);
    Footprint below = warp.footprint(128, 66);
    EXPECT_FALSE(below.unbounded);
    EXPECT_EQ(below.coverage, 1.0);
}

TEST(PlaneScene, TheHorizonIsWhereTheTiltSaysAndTheTextureIsBelowIt)
{
    Camera cam; // tilt 20, fov 60: horizon at 0.5 - 0.5 tan(20)/tan(30) of the height
    Mat3 m = plane_scene(cam, 512, 512, 200, 200);
    PerspectiveWarp warp(m);
    double horizon = 100 - 100 * std::tan(20 * pi / 180) / std::tan(30 * pi / 180);
    EXPECT_EQ(warp.footprint(100, int(horizon) - 2).coverage, 0.0);
    EXPECT_EQ(warp.footprint(100, int(horizon) + 2).coverage, 1.0);
    // The texture's bottom centre lies straight below the camera, beyond the
    // bottom of a 60 degree view tilted 20: it maps below the image.
    Vec2 p = m.apply({ 256, 512 });
    EXPECT_NEAR(p.x, 100, 1e-9);
    EXPECT_GT(p.y, 200);
    Camera up { 0.1, -40, 60 };
    EXPECT_THROW(plane_scene(up, 8, 8, 8, 8), Error);
}

TEST(PolygonArea, IsTheShoelaceAreaInEitherOrientation)
{
    const Vec2 square[4] = { { 1, 1 }, { 3, 1 }, { 3, 4 }, { 1, 4 } };
    const Vec2 back[4]   = { { 1, 4 }, { 3, 4 }, { 3, 1 }, { 1, 1 } };
    EXPECT_DOUBLE_EQ(polygon_area(square, 4), 6);
    EXPECT_DOUBLE_EQ(polygon_area(back, 4), 6);
    const Vec2 triangle[3] = { { 0, 0 }, { 4, 0 }, { 0, 3 } };
    EXPECT_DOUBLE_EQ(polygon_area(triangle, 3), 6);
}

TEST(PerspectiveWarp, AScaleMapsEachPixelToItsTexelSquare)
{
    // Texture 2x the output: each pixel's pre-image is a 2x2 texel square
    // with the Jacobian 2 I, its area the Jacobian's determinant.
    Mat3 half;
    half.m[0][0] = half.m[1][1] = 0.5;
    PerspectiveWarp warp(half);
    for (int y : { 0, 5, 31 })
        for (int x : { 0, 7, 63 }) {
            Footprint f = warp.footprint(x, y);
            EXPECT_EQ(f.coverage, 1.0);
            EXPECT_FALSE(f.unbounded);
            EXPECT_NEAR(f.centre.x, 2 * x + 1, 1e-12);
            EXPECT_NEAR(f.centre.y, 2 * y + 1, 1e-12);
            EXPECT_NEAR(f.dudx, 2, 1e-12);
            EXPECT_NEAR(f.dvdy, 2, 1e-12);
            EXPECT_NEAR(f.dvdx, 0, 1e-12);
            EXPECT_NEAR(f.dudy, 0, 1e-12);
            EXPECT_NEAR(polygon_area(f.polygon, f.corners), 4, 1e-12);
            const Bounds b = bounds(f);
            EXPECT_NEAR(b.u0, 2 * x, 1e-12);
            EXPECT_NEAR(b.u1, 2 * x + 2, 1e-12);
            EXPECT_NEAR(b.v0, 2 * y, 1e-12);
            EXPECT_NEAR(b.v1, 2 * y + 2, 1e-12);
        }
}

namespace {

Footprint square_at(double u, double v, double side)
{
    Footprint f;
    f.centre       = { u, v };
    f.dudx         = side;
    f.dvdy         = side;
    f.coverage     = 1;
    f.corners      = 4;
    const double h = side / 2;
    f.polygon[0]   = { u - h, v - h };
    f.polygon[1]   = { u + h, v - h };
    f.polygon[2]   = { u + h, v + h };
    f.polygon[3]   = { u - h, v + h };
    return f;
}

} // namespace

TEST(BoundFootprint, MovesByWholePeriodsOrWholeTexelsAndKeepsTheShape)
{
    // Periodic: by whole periods into the texture; mirror: by two.
    Footprint far = square_at(3 * 16 + 5.25, -2 * 8 + 3.5, 2);
    Footprint p   = bound_footprint(far, 16, 8, { Wrap::periodic, Wrap::periodic }, false);
    EXPECT_DOUBLE_EQ(p.centre.x, 5.25);
    EXPECT_DOUBLE_EQ(p.centre.y, 3.5);
    Footprint m = bound_footprint(far, 16, 8, { Wrap::mirror, Wrap::mirror }, false);
    EXPECT_DOUBLE_EQ(m.centre.x, 16 + 5.25); // 53.25 - 2 * 16
    EXPECT_DOUBLE_EQ(m.centre.y, 3.5);       // -12.5 + 2 * 8
    // Clamp, wholly off the right side: whole texels, up to the edge.
    Footprint c =
        bound_footprint(square_at(40.25, 4, 2), 16, 8, { Wrap::clamp, Wrap::clamp }, false);
    EXPECT_DOUBLE_EQ(c.centre.x - 40.25, std::floor(c.centre.x - 40.25));
    EXPECT_GE(bounds(c).u0, 16);
    EXPECT_LT(bounds(c).u0, 17);
    EXPECT_DOUBLE_EQ(c.centre.y, 4); // inside along t: not moved
    for (const Footprint* f : { &p, &m, &c })
        EXPECT_NEAR(polygon_area(f->polygon, f->corners), 4, 1e-12);
}

TEST(BoundFootprint, ShrinksWhatIsLargerThanTheTextureAboutItsCentre)
{
    Footprint big  = square_at(8, 4, 64);
    Footprint s    = bound_footprint(big, 16, 8, { Wrap::periodic, Wrap::periodic }, true);
    const Bounds b = bounds(s);
    EXPECT_NEAR(b.u1 - b.u0, 8, 1e-12); // the smaller side (8) bounds the scale
    EXPECT_NEAR(b.v1 - b.v0, 8, 1e-12);
    EXPECT_NEAR(s.dudx, 8, 1e-12);
    EXPECT_DOUBLE_EQ(s.centre.x, 8);
    Footprint kept =
        bound_footprint(square_at(8, 4, 2), 16, 8, { Wrap::clamp, Wrap::clamp }, true);
    EXPECT_NEAR(polygon_area(kept.polygon, kept.corners), 4, 1e-12);
}

TEST(UVMapWarp, AScaledUvPassHasTheScaledJacobianAndZeroAlphaSeesNothing)
{
    // uv = (x / 40, 1 - y / 20) over a 10x8 pass on an 80x32 texture: 2
    // texels a pixel along s, 1.6 along t (down the image).
    Image uv(10, 8, 3);
    uv.channel_names = { "u", "v", "A" };
    uv.alpha_channel = 2;
    for (int y = 0; y < 8; ++y)
        for (int x = 0; x < 10; ++x) {
            uv.at(x, y)[0] = float((x + 0.5) / 40);
            uv.at(x, y)[1] = float(1 - (y + 0.5) / 20);
            uv.at(x, y)[2] = x == 9 && y == 7 ? 0.0f : 1.0f;
        }
    UVMapWarp warp(uv, 80, 32);
    Footprint f = warp.footprint(4, 3);
    EXPECT_NEAR(f.centre.x, 80 * 4.5 / 40, 1e-4);
    EXPECT_NEAR(f.centre.y, 32 * 3.5 / 20, 1e-4);
    EXPECT_NEAR(f.dudx, 2, 1e-4);
    EXPECT_NEAR(f.dvdy, 1.6, 1e-4);
    EXPECT_NEAR(f.dvdx, 0, 1e-5);
    EXPECT_NEAR(f.dudy, 0, 1e-5);
    EXPECT_NEAR(polygon_area(f.polygon, f.corners), 3.2, 1e-3);
    EXPECT_EQ(warp.footprint(9, 7).coverage, 0.0);
}
