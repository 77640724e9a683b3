// render/texrender.h: texrender's renderer, by the invariants a renderer
// must keep: a white environment stays white through every lighting path
// (the furnace test), an unlit object shows its coverage, and the bytes do
// not depend on the thread count.
#include <cstring>
#include <vector>

#include <gtest/gtest.h>

#include "texkit/algo/ibl/lighting.h"
#include "texkit/algo/render/texrender.h"
#include "texkit/core/parallel.h"

using namespace texkit;
using namespace texkit::scene;

namespace {

env::Environment white_environment()
{
    Image img(64, 32, 3);
    img.channel_names = { "R", "G", "B" };
    img.alpha_channel = -1;
    std::fill(img.pixels.begin(), img.pixels.end(), 1.0f);
    std::vector<Image> images;
    images.push_back(std::move(img));
    return env::Environment(std::move(images), env::Layout::latlong, env::Convention::openexr,
                            env::Projection::equirect, "white");
}

CameraSpec front_camera()
{
    CameraSpec cam;
    cam.eye    = { 0, 0.5, 4 };
    cam.target = { 0, 0, 0 };
    cam.fov    = 40;
    return cam;
}

// Every pixel's colour channels within tol of `want`, alpha 1.
void expect_all(const Image& img, double want, double tol, const char* what)
{
    for (int y = 0; y < img.height; ++y)
        for (int x = 0; x < img.width; ++x) {
            const float* p = img.at(x, y);
            for (int c = 0; c < 3; ++c)
                ASSERT_NEAR(p[c], want, tol) << what << " at " << x << "," << y << " c" << c;
            ASSERT_FLOAT_EQ(p[3], 1.0f) << what << " at " << x << "," << y;
        }
}

} // namespace

TEST(RenderScene, AWhiteEnvironmentStaysWhiteThroughEveryLightingPath)
{
    const env::Environment white      = white_environment();
    const env::Environment irradiance = env::irradiance_latlong(white, 32);
    const env::Environment ggx        = env::ggx_latlong(white, 0.5);
    const View view(front_camera(), 24, 24);
    SceneOptions so;
    for (ObjectKind kind : { ObjectKind::sphere, ObjectKind::torus, ObjectKind::teapot }) {
        const Object object(kind);
        Material m; // no albedo: white
        Lighting l;
        l.env = &white;
        // E / pi of a white sky is 1: kd alone gives 1.
        m.kd          = 1;
        m.ks          = 0;
        l.diffuse_map = &irradiance;
        expect_all(render_scene(object, view, m, l, 24, 24, so), 1, 1e-3, "diffuse");
        // Half diffuse, half the mirror's cone average of white.
        m.kd = m.ks = 0.5;
        expect_all(render_scene(object, view, m, l, 24, 24, so), 1, 1e-3, "mirror");
        // The normalised GGX prefilter of white is white.
        l.specular_map = &ggx;
        expect_all(render_scene(object, view, m, l, 24, 24, so), 1, 2e-3, "ggx");
    }
}

TEST(RenderScene, UnlitItShowsItsCoverageOverTransparentBlack)
{
    const Object sphere(ObjectKind::sphere);
    const View view(front_camera(), 32, 32);
    Material m;
    Lighting l; // no light, no environment: the texture unlit
    SceneOptions so;
    so.samples = 4; // 4 x 4 rays a pixel: the silhouette partly covers some
    Image img  = render_scene(sphere, view, m, l, 32, 32, so);
    // Corners miss the sphere; the centre is inside it; colour equals alpha
    // (white premultiplied by coverage).
    for (int c = 0; c < 4; ++c) {
        EXPECT_EQ(img.at(0, 0)[c], 0.0f);
        EXPECT_EQ(img.at(31, 31)[c], 0.0f);
        EXPECT_FLOAT_EQ(img.at(16, 16)[c], 1.0f);
    }
    int partial = 0;
    for (int y = 0; y < 32; ++y)
        for (int x = 0; x < 32; ++x) {
            const float* p = img.at(x, y);
            for (int c = 0; c < 3; ++c)
                ASSERT_FLOAT_EQ(p[c], p[3]) << x << "," << y;
            partial += p[3] > 0 && p[3] < 1;
        }
    EXPECT_GT(partial, 0); // the silhouette's pixels are partly covered
}

TEST(RenderScene, TheSameBytesForAnyThreadCount)
{
    const env::Environment white = white_environment();
    const Object teapot(ObjectKind::teapot);
    const View view(front_camera(), 40, 30);
    Material m;
    m.solid = SolidKind::marble;
    m.ks    = 0.3;
    Lighting l;
    l.env       = &white;
    l.light     = true;
    l.light_dir = normalize(V3 { 1, 2, 1 });
    set_threads(1);
    Image one = render_scene(teapot, view, m, l, 40, 30, {});
    set_threads(2);
    Image two = render_scene(teapot, view, m, l, 40, 30, {});
    set_threads(0);
    ASSERT_EQ(one.pixels.size(), two.pixels.size());
    EXPECT_EQ(std::memcmp(one.pixels.data(), two.pixels.data(),
                          one.pixels.size() * sizeof(float)),
              0);
}
