#include <cstdio>

#include <Imath/ImathVec.h>
#include <OpenImageIO/imageio.h>
#include <OpenImageIO/texture.h>
#include <gtest/gtest.h>

#include "texkit/algo/mip/pyramid.h"
#include "texkit/app/mkmip.h"
#include "texkit/io/io.h"

#include "test_util.h"

using namespace texkit;
using texkit_test::TempDir;

namespace {

// Samples a texture through OIIO's TextureSystem at (s, t), width 0.
std::vector<float> lookup(const std::string& file, float s, float t, int nc, float width = 0.0f)
{
    auto* ts = OIIO::TextureSystem::create(false);
    OIIO::TextureOpt opt;
    std::vector<float> out(nc, -1.0f);
    bool ok = ts->texture(OIIO::ustring(file), opt, s, t, width, 0, 0, width, nc, out.data());
    std::string err = ts->geterror();
    OIIO::TextureSystem::destroy(ts);
    EXPECT_TRUE(ok) << err;
    return out;
}

// Looks a direction up in an environment texture through TextureSystem.
std::vector<float> environment(const std::string& file, Imath::V3f dir, int nc)
{
    auto* ts = OIIO::TextureSystem::create(false);
    OIIO::TextureOpt opt;
    std::vector<float> out(nc, -1.0f);
    Imath::V3f zero(0, 0, 0);
    bool ok = ts->environment(OIIO::ustring(file), opt, dir, zero, zero, nc, out.data());
    std::string err = ts->geterror();
    OIIO::TextureSystem::destroy(ts);
    EXPECT_TRUE(ok) << err;
    return out;
}

} // namespace

// A lat-long map (envmap attribute, or --envlatl) becomes what renderers
// look environments up in: "LatLong Environment", periodic in s, clamp in
// t; TextureSystem finds the sky up and the ground down, both formats.
TEST(Texture, LatLongMapsBecomeEnvironmentTextures)
{
    TempDir dir;
    Image src(64, 32, 3);
    for (int y = 0; y < 32; ++y)
        for (int x = 0; x < 64; ++x) {
            float* p = src.at(x, y);
            p[0]     = y < 16 ? 1.0f : 0.0f; // red sky
            p[2]     = y < 16 ? 0.0f : 1.0f; // blue ground
        }
    Image tagged                   = src;
    tagged.metadata.ints["envmap"] = 0; // OpenEXR's lat-long
    write_image(dir.file("tagged.exr"), tagged, {});
    write_image(dir.file("plain.exr"), src, {});
    for (std::string ext : { ".exr", ".tx" })
        for (bool by_flag : { false, true }) {
            MipTextureOptions o;
            o.envlatl       = by_flag;
            std::string out = dir.file("env" + ext);
            make_mip_texture(dir.file(by_flag ? "plain.exr" : "tagged.exr"), out, o);
            auto in = OIIO::ImageInput::open(out);
            ASSERT_TRUE(in);
            EXPECT_EQ(in->spec().get_string_attribute("textureformat"), "LatLong Environment");
            EXPECT_EQ(in->spec().get_string_attribute("wrapmodes"), "periodic,clamp");
            in->close();
            auto up   = environment(out, Imath::V3f(0, 1, 0), 3);
            auto down = environment(out, Imath::V3f(0, -1, 0), 3);
            EXPECT_NEAR(up[0], 1.0f, 1e-3) << ext;
            EXPECT_NEAR(up[2], 0.0f, 1e-3) << ext;
            EXPECT_NEAR(down[0], 0.0f, 1e-3) << ext;
            EXPECT_NEAR(down[2], 1.0f, 1e-3) << ext;
        }
}

TEST(Texture, TextureSystemReadsWhatMkmipWrites)
{
    TempDir dir;
    for (std::string ext : { ".exr", ".tx" }) {
        Image src = texkit_test::constant_image(100, 60, 3, 0.25f);
        write_image(dir.file("src.exr"), src, {});
        MipTextureOptions o;
        make_mip_texture(dir.file("src.exr"), dir.file("t" + ext), o);
        auto in = OIIO::ImageInput::open(dir.file("t" + ext));
        ASSERT_TRUE(in);
        EXPECT_EQ(in->spec().get_string_attribute("textureformat"), "Plain Texture");
        EXPECT_EQ(in->spec().tile_width, 64);
        int levels = 0;
        while (in->seek_subimage(0, levels))
            ++levels;
        EXPECT_EQ(levels, 7) << ext; // 100x60 50x30 25x15 12x7 6x3 3x1 1x1
        in->close();
        // Point and wide (blurred, high MIP level) lookups all give 0.25.
        for (float w : { 0.0f, 0.1f, 1.0f }) {
            auto v = lookup(dir.file("t" + ext), 0.3f, 0.6f, 3, w);
            for (float c : v)
                EXPECT_NEAR(c, 0.25f, 1e-6) << ext << " width " << w;
        }
    }
}

TEST(Texture, LevelFileNamesSubstituteHashOnly)
{
    EXPECT_EQ(level_file_name("out.#.png", 3), "out.3.png");
    EXPECT_EQ(level_file_name("%s%n#.exr", 10), "%s%n10.exr");
}

namespace {

std::vector<std::vector<float>> read_levels(const std::string& file)
{
    std::vector<std::vector<float>> levels;
    auto in = OIIO::ImageInput::open(file);
    for (int l = 0; in && in->seek_subimage(0, l); ++l) {
        const OIIO::ImageSpec& s = in->spec();
        std::vector<float> px(std::size_t(s.width) * s.height * s.nchannels);
        in->read_image(0, l, 0, s.nchannels, OIIO::TypeFloat, px.data());
        levels.push_back(std::move(px));
    }
    return levels;
}

} // namespace

TEST(Texture, StreamingPipelineEqualsTheInMemoryOne)
{
    // --levels takes the in-memory path; without it, level 0 is streamed in
    // bands. Both must write the same texels (odd sizes, a wide filter,
    // periodic wrap that reaches across the whole image).
    TempDir dir;
    Image src = texkit_test::random_image(203, 150, 3, 9);
    write_image(dir.file("src.exr"), src, {});
    for (std::string ext : { ".exr", ".tx" })
        for (bool normal : { false, true }) {
            MipTextureOptions a;
            a.pyramid.filter    = Filter::lanczos3;
            a.pyramid.wrap      = { Wrap::periodic, Wrap::mirror };
            a.normal_map        = normal;
            a.variance_alpha    = normal;
            MipTextureOptions b = a;
            b.levels_pattern    = dir.file("l#.exr");
            make_mip_texture(dir.file("src.exr"), dir.file("a" + ext), a);
            make_mip_texture(dir.file("src.exr"), dir.file("b" + ext), b);
            auto la = read_levels(dir.file("a" + ext));
            auto lb = read_levels(dir.file("b" + ext));
            ASSERT_EQ(la.size(), 8u);
            ASSERT_EQ(la.size(), lb.size());
            for (std::size_t l = 0; l < la.size(); ++l)
                EXPECT_EQ(la[l], lb[l]) << ext << " level " << l << " normal " << normal;
        }
}

TEST(Texture, AverageColourIsTheMeanOfLevelZero)
{
    TempDir dir;
    Image src = texkit_test::random_image(64, 32, 3, 4);
    write_image(dir.file("src.exr"), src, {});
    make_mip_texture(dir.file("src.exr"), dir.file("t.exr"), {});
    auto in         = OIIO::ImageInput::open(dir.file("t.exr"));
    std::string avg = in->spec().get_string_attribute("oiio:AverageColor");
    auto mean       = channel_means(src);
    float v[3];
    ASSERT_EQ(std::sscanf(avg.c_str(), "%f,%f,%f", &v[0], &v[1], &v[2]), 3) << avg;
    for (int c = 0; c < 3; ++c)
        EXPECT_NEAR(v[c], mean[c], 1e-7);
}
