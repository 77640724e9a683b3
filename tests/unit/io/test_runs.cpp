// The tool runs (lib/app), each from files to files, checked by invariants
// that hold whatever the algorithms' details: a table sums its input, flat
// heights give flat normals, a constant environment stays constant through
// a layout change, a white environment lights a white surface white, and a
// constant texture stays constant through any filter.
#include <cmath>

#include <gtest/gtest.h>

#include "texkit/app/bump2normal.h"
#include "texkit/app/diffuse.h"
#include "texkit/app/envmap.h"
#include "texkit/app/mksat.h"
#include "texkit/app/texfilter.h"
#include "texkit/io/io.h"

#include "test_util.h"

using namespace texkit;
using texkit_test::TempDir;

namespace {

// The largest |v - want| over every channel but alpha.
double worst(const Image& img, float want)
{
    double w = 0;
    for (std::size_t p = 0; p < img.pixel_count(); ++p)
        for (int c = 0; c < img.channels; ++c)
            if (c != img.alpha_channel)
                w = std::max(w, std::fabs(double(img.pixels[p * img.channels + c]) - want));
    return w;
}

} // namespace

TEST(Runs, MksatTableSumsItsInput)
{
    TempDir dir;
    Image img = texkit_test::random_image(40, 24, 2, 5);
    write_image(dir.file("in.exr"), img, {});
    SatJob job;
    job.verify_boxes = 500;
    SatCheck check   = make_sat(dir.file("in.exr"), dir.file("sat.exr"), job);
    EXPECT_EQ(check.boxes, 500);
    EXPECT_LT(check.worst_relative, 1e-6);
    // Read back: the last texel plus area * offset is the whole image's sum.
    ReadOptions ro;
    ro.data = true;
    RowReader reader(dir.file("sat.exr"), ro);
    Image table = reader.read_band(reader.header().height);
    auto offset = reader.texkit_floats().at("texkit:sat_offset");
    ASSERT_EQ(offset.size(), 2u);
    Image in = read_image(dir.file("in.exr"), ro); // as stored (float)
    for (int c = 0; c < 2; ++c) {
        double sum = 0;
        for (std::size_t p = 0; p < in.pixel_count(); ++p)
            sum += in.pixels[p * 2 + c];
        double got = table.at(39, 23)[c] + 40.0 * 24.0 * offset[std::size_t(c)];
        EXPECT_NEAR(got, sum, 1e-6 * sum) << "channel " << c;
    }
}

TEST(Runs, Bump2normalMakesFlatHeightsFlatNormals)
{
    TempDir dir;
    write_image(dir.file("h.exr"), texkit_test::constant_image(16, 16, 1, 0.3f), {});
    NormalMapJob job;
    job.normal.scale = 4;
    make_normal_map(dir.file("h.exr"), dir.file("n.exr"), job);
    ReadOptions ro;
    ro.data = true;
    Image n = read_image(dir.file("n.exr"), ro);
    ASSERT_EQ(n.channels, 3);
    for (std::size_t p = 0; p < n.pixel_count(); ++p) {
        EXPECT_FLOAT_EQ(n.pixels[p * 3 + 0], 0.0f);
        EXPECT_FLOAT_EQ(n.pixels[p * 3 + 1], 0.0f);
        EXPECT_FLOAT_EQ(n.pixels[p * 3 + 2], 1.0f);
    }
}

TEST(Runs, AConstantEnvironmentStaysConstantThroughALayoutChange)
{
    TempDir dir;
    write_image(dir.file("ll.exr"), texkit_test::constant_image(64, 32, 3, 0.25f), {});
    env::EnvJob job;
    job.out_layout   = env::Layout::vstrip;
    env::EnvReport r = env::convert_environment(dir.file("ll.exr"), dir.file("cube.exr"), job);
    EXPECT_EQ(r.input_layout, env::Layout::latlong);
    EXPECT_EQ(r.out_width, 16);
    EXPECT_EQ(r.out_height, 96);
    Image cube = read_image(dir.file("cube.exr"));
    EXPECT_LT(worst(cube, 0.25f), 1e-3); // half-float storage
    // And back: the convention and layout travel with the file.
    job                  = env::EnvJob();
    job.convention_given = false;
    r = env::convert_environment(dir.file("cube.exr"), dir.file("back.exr"), job);
    EXPECT_EQ(r.input_layout, env::Layout::vstrip);
    EXPECT_LT(worst(read_image(dir.file("back.exr")), 0.25f), 1e-3);
}

TEST(Runs, AWhiteEnvironmentLightsAWhiteSurfaceWhite)
{
    TempDir dir;
    write_image(dir.file("white.exr"), texkit_test::constant_image(64, 32, 3, 1.0f), {});
    for (env::IrradianceMethod m :
         { env::IrradianceMethod::sh, env::IrradianceMethod::exact }) {
        env::IrradianceJob job;
        job.method = m;
        job.width  = 32;
        env::diffuse_convolve(dir.file("white.exr"), dir.file("e.exr"), job);
        EXPECT_LT(worst(read_image(dir.file("e.exr")), 1.0f), 2e-3)
            << (m == env::IrradianceMethod::sh ? "sh" : "exact");
    }
}

TEST(Runs, AConstantTextureStaysConstantThroughEveryFilter)
{
    TempDir dir;
    write_image(dir.file("t.exr"), texkit_test::constant_image(32, 32, 3, 0.5f), {});
    for (const auto& f : tf::filter_kind_names) {
        tf::TexFilterJob job;
        job.have_quad     = true; // the texture onto the whole output
        job.quad          = { tf::Vec2 { 0, 0 }, tf::Vec2 { 32, 0 }, tf::Vec2 { 0, 32 },
                              tf::Vec2 { 32, 32 } };
        job.wrap          = { Wrap::clamp, Wrap::clamp };
        job.render.filter = f.value;
        tf::texfilter(dir.file("t.exr"), dir.file("out.exr"), job);
        Image out = read_image(dir.file("out.exr"));
        ASSERT_EQ(out.channels, 4) << f.name;
        EXPECT_LT(worst(out, 0.5f), 1e-3) << f.name;
    }
}
