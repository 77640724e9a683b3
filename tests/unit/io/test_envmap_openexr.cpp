// texkit's OpenEXR convention against OpenEXR's own functions (ImfEnvmap.h):
// the cube faces and the lat-long map, texel by texel. Here rather than
// beside the other envmap tests because it links OpenEXR.
#include <cmath>
#include <random>

#include <OpenEXR/ImfEnvmap.h>
#include <gtest/gtest.h>

#include "texkit/algo/env/envmap.h"

#include "test_directions.h"
#include "test_util.h"

using namespace texkit;
using namespace texkit::env;
using texkit_test::angle_between;
using texkit_test::random_directions;

TEST(Envmap, CubeFacesAreOpenExrs)
{
    const int n = 64;
    Imath::Box2i dw(Imath::V2i(0, 0), Imath::V2i(n - 1, 6 * n - 1));
    const CubeFrame& cf = cube_frame(Convention::openexr);
    TexelGrid g         = texel_grid(true, n);
    for (Vec3 d : random_directions(20000)) {
        Imf::CubeMapFace f;
        Imath::V2f pif;
        Imf::CubeMap::faceAndPixelPosition(Imath::V3f(d.x, d.y, d.z), dw, f, pif);
        Imath::V2f pos  = Imf::CubeMap::pixelPosition(f, dw, pif);
        Imath::Box2i fw = Imf::CubeMap::dataWindowForFace(f, dw);
        int face;
        float s, t;
        direction_to_face(cf, d, face, s, t);
        ASSERT_EQ(face, int(f));
        EXPECT_NEAR(g.position(s), pos.x - fw.min.x, 2e-3);
        EXPECT_NEAR(g.position(t), pos.y - fw.min.y, 2e-3);
    }
    // And the other way: every texel centre's direction is OpenEXR's.
    for (int f = 0; f < 6; ++f)
        for (int y = 0; y < n; y += 7)
            for (int x = 0; x < n; x += 5) {
                Imath::Box2i fw = Imf::CubeMap::dataWindowForFace(Imf::CubeMapFace(f), dw);
                // OpenEXR's face-local position of image texel (x, y): invert
                // pixelPosition by trying its direction.
                Vec3 d = face_direction(cf, f, g.param(x), g.param(y));
                Imf::CubeMapFace ef;
                Imath::V2f pif;
                Imf::CubeMap::faceAndPixelPosition(Imath::V3f(d.x, d.y, d.z), dw, ef, pif);
                Imath::V3f e = Imf::CubeMap::direction(ef, dw, pif);
                EXPECT_LT(angle_between(d, { e.x, e.y, e.z }), 1e-5);
                Imath::V2f pos = Imf::CubeMap::pixelPosition(ef, dw, pif);
                if (int(ef) == f) {
                    EXPECT_NEAR(pos.x - fw.min.x, x, 2e-3);
                    EXPECT_NEAR(pos.y - fw.min.y, y, 2e-3);
                }
            }
}

TEST(Envmap, LatLongIsOpenExrs)
{
    const int w = 256, h = 128;
    Imath::Box2i dw(Imath::V2i(0, 0), Imath::V2i(w - 1, h - 1));
    TexelGrid gu = texel_grid(true, w), gv = texel_grid(true, h);
    for (Vec3 d : random_directions(20000)) {
        Imath::V2f pos = Imf::LatLongMap::pixelPosition(dw, Imath::V3f(d.x, d.y, d.z));
        float u, v;
        direction_to_latlong(Projection::equirect, d, u, v);
        EXPECT_NEAR(gu.position(u), pos.x, 2e-3);
        EXPECT_NEAR(gv.position(v), pos.y, 2e-3);
    }
    for (int y = 0; y < h; y += 3)
        for (int x = 0; x < w; x += 5) {
            Imath::V3f e = Imf::LatLongMap::direction(dw, Imath::V2f(x, y));
            Vec3 d       = latlong_direction(Projection::equirect, gu.param(x), gv.param(y));
            EXPECT_LT(angle_between(d, { e.x, e.y, e.z }), 1e-5) << x << "," << y;
        }
}
