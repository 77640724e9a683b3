// The tool runs (lib/app), each from files to files, checked by invariants
// that hold whatever the algorithms' details: a table sums its input, flat
// heights give flat normals, a constant environment stays constant through
// a layout change, a white environment lights a white surface white, and a
// constant texture stays constant through any filter.
#include <cmath>

#include <gtest/gtest.h>

#include "texkit/algo/mip/pyramid.h"
#include "texkit/app/bump2normal.h"
#include "texkit/app/diffuse.h"
#include "texkit/app/env_files.h"
#include "texkit/app/mksat.h"
#include "texkit/app/texfilter_run.h"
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

TEST(Runs, TexturesTakeTheFilesOwnMipLevelsWhenAPyramidFilterNeedsThem)
{
    // Level 0 random, the levels below constant 0.25: a box pyramid of
    // level 0 would not be constant, so the lower levels say whose they are.
    TempDir dir;
    const auto sizes = mip_sizes(32, 16);
    Image proto(1, 1, 3);
    proto.channel_names = { "R", "G", "B" };
    proto.alpha_channel = -1;
    proto.colorspace    = "linear";
    WriteOptions o;
    o.data_format = DataFormat::float32;
    o.tile_width = o.tile_height = 16;
    const std::string file       = dir.file("t.exr");
    {
        TextureWriter w(file, sizes, like(proto, 0, 0), o);
        w.write_band(0, 0, texkit_test::random_image(32, 16, 3, 4));
        for (std::size_t l = 1; l < sizes.size(); ++l)
            w.write_band(int(l), 0,
                         texkit_test::constant_image(sizes[l].first, sizes[l].second, 3,
                                                     0.25f));
        w.finish({ 0, 0, 0 });
    }
    const Wrap2D wrap { Wrap::periodic, Wrap::periodic };
    auto levels = tf::read_texture_levels(file, {}, { tf::FilterKind::trilinear });
    ASSERT_EQ(levels.size(), sizes.size());
    tf::Texture tex =
        tf::make_texture(file, std::move(levels), {}, wrap, { tf::FilterKind::trilinear });
    EXPECT_EQ(worst(tex.levels()[1], 0.25f), 0);
    // A filter without a pyramid reads level 0 alone.
    EXPECT_EQ(tf::read_texture_levels(file, {}, { tf::FilterKind::bilinear }).size(), 1u);
}

TEST(Runs, BundleDefaultsAreCmgenDeploysUnlessGiven)
{
    const env::IrradianceJob given_none =
        env::bundle_defaults({}, env::BundleFor::gltf, env::BundleGiven {});
    EXPECT_EQ(given_none.face_size, 256);
    EXPECT_EQ(given_none.min_size, 16);
    EXPECT_EQ(given_none.roughness_mapping, env::RoughnessMapping::linear);
    EXPECT_FALSE(given_none.sh_window_auto);
    const env::IrradianceJob filament =
        env::bundle_defaults({}, env::BundleFor::filament, env::BundleGiven {});
    EXPECT_EQ(filament.roughness_mapping, env::RoughnessMapping::filament);
    EXPECT_TRUE(filament.sh_window_auto);
    env::IrradianceJob mine;
    mine.face_size = 64;
    mine.min_size  = 4;
    env::BundleGiven given;
    given.size = given.min_size = given.roughness_mapping = given.sh_window = true;
    const env::IrradianceJob kept = env::bundle_defaults(mine, env::BundleFor::filament, given);
    EXPECT_EQ(kept.face_size, 64);
    EXPECT_EQ(kept.min_size, 4);
    EXPECT_EQ(kept.roughness_mapping, env::RoughnessMapping::linear);
    EXPECT_FALSE(kept.sh_window_auto);
}
