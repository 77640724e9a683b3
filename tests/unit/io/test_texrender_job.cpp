// app/texrender_run.h: every refusal the job alone causes is a usage Error
// from check(), before anything is read (the files named here do not
// exist), and the default cameras frame their objects.
#include <cmath>
#include <functional>
#include <string>

#include <gtest/gtest.h>

#include "texkit/app/texrender_run.h"
#include "texkit/core/error.h"
#include "texkit/core/math.h"

using namespace texkit;
using namespace texkit::scene;

namespace {

// check() of the job `change` makes: "" when it passes, else the message
// of its usage Error (any other exception fails the test).
std::string refusal(const std::function<void(TexRenderJob&)>& change)
{
    TexRenderJob job;
    change(job);
    try {
        check(job);
    } catch (const Error& e) {
        EXPECT_EQ(e.kind(), Error::Kind::usage) << e.what();
        return e.what();
    }
    return "";
}

} // namespace

TEST(TexRenderCheck, EveryConflictIsAUsageErrorNamingItsOptions)
{
    EXPECT_EQ(refusal([](TexRenderJob&) {}), "");
    EXPECT_EQ(refusal([](TexRenderJob& j) {
                  j.env       = "missing.exr";
                  j.roughness = 0.4;
                  j.rotate    = 90;
              }),
              "");
    const std::pair<const char*, std::function<void(TexRenderJob&)>> cases[] = {
        { "--bump",
          [](TexRenderJob& j) {
              j.bump       = "missing_h.exr";
              j.normal_map = "missing_n.exr";
          } },
        { "--displace",
          [](TexRenderJob& j) {
              j.object   = ObjectKind::plane;
              j.displace = "missing_h.exr";
          } },
        { "--env", [](TexRenderJob& j) { j.diffuse_map = "missing_d.exr"; } },
        { "--specular-map",
          [](TexRenderJob& j) {
              j.env          = "missing.exr";
              j.roughness    = 0.3;
              j.specular_map = "missing_s.exr";
          } },
        { "--rotate", [](TexRenderJob& j) { j.rotate       = 10; } },
        { "--roughness", [](TexRenderJob& j) { j.roughness = 0.5; } },
        { "--reference", [](TexRenderJob& j) { j.reference = "gaussian"; } },
        { "edge-on",
          [](TexRenderJob& j) {
              j.object       = ObjectKind::plane;
              j.camera_given = true;
              j.camera.eye   = { 0, 0, 3 };
          } },
        { "orthographic",
          [](TexRenderJob& j) {
              j.object              = ObjectKind::plane;
              j.camera_given        = true;
              j.camera.orthographic = true;
          } },
        { "--max-memory",
          [](TexRenderJob& j) {
              j.read.limits.max_memory = 1 << 20;
              j.reference              = "exact";
          } },
    };
    for (const auto& [word, change] : cases) {
        const std::string why = refusal(change);
        EXPECT_NE(why.find(word), std::string::npos) << word << ": '" << why << "'";
    }
}

TEST(TexRenderCamera, ObjectsFillTheFrameAndThePlaneIsTexfiltersScene)
{
    for (ObjectKind kind :
         { ObjectKind::sphere, ObjectKind::torus, ObjectKind::cube, ObjectKind::teapot }) {
        const CameraSpec c = default_camera(kind, false);
        const double r     = Object(kind).bounding_radius();
        // The bounding sphere seen at 1.1 times its radius from the axis.
        const double dist = length(c.eye - c.target);
        EXPECT_NEAR(r / dist, std::sin(c.fov * pi / 360) / 1.1, 1e-12);
        EXPECT_GT(c.eye.y, 0); // from a little above
        const CameraSpec o = default_camera(kind, true);
        EXPECT_TRUE(o.orthographic);
        EXPECT_DOUBLE_EQ(o.half_size, r);
    }
    const CameraSpec p = default_camera(ObjectKind::plane, false);
    EXPECT_DOUBLE_EQ(p.eye.y, 0.1);
    EXPECT_DOUBLE_EQ(p.fov, 60);
    const V3 d = normalize(p.target - p.eye);
    EXPECT_NEAR(std::asin(-d.y) * 180 / pi, 20, 1e-12); // tilted 20 degrees down
}
