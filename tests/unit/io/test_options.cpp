// io/options.h and core/limits.h: what the read options promise, on files
// written here with OpenEXR itself: the size and memory limits and the
// channel limit refuse a file at its header, one texel or byte past them
// and not at them; the defaults are the documented ones.
#include <string>
#include <vector>

#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfOutputFile.h>
#include <gtest/gtest.h>

#include "texkit/core/error.h"
#include "texkit/core/limits.h"
#include "texkit/io/io.h"
#include "texkit/io/options.h"

#include "test_util.h"

using namespace texkit;
using texkit_test::TempDir;

namespace {

// A w x h float EXR of `channels` channels c00, c01, ..., each texel 0.5.
void write_exr(const std::string& path, int w, int h, int channels)
{
    Imf::Header header(w, h);
    std::vector<std::string> names;
    for (int c = 0; c < channels; ++c) {
        char n[8];
        std::snprintf(n, sizeof n, "c%02d", c);
        names.push_back(n);
        header.channels().insert(n, Imf::Channel(Imf::FLOAT));
    }
    std::vector<float> px(std::size_t(w) * h * channels, 0.5f);
    Imf::FrameBuffer fb;
    const std::size_t xs = sizeof(float) * channels;
    for (int c = 0; c < channels; ++c)
        fb.insert(names[c],
                  Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(px.data() + c), xs, xs * w));
    Imf::OutputFile out(path.c_str(), header);
    out.setFrameBuffer(fb);
    out.writePixels(h);
}

// The Error reading `path` with `opts` gives: "" if it reads.
std::string read_error(const std::string& path, const ReadOptions& opts)
{
    try {
        Image img = read_image(path, opts);
        EXPECT_EQ(img.pixels.front(), 0.5f);
        return "";
    } catch (const Error& e) {
        EXPECT_EQ(e.file(), path);
        EXPECT_EQ(e.kind(), Error::Kind::runtime);
        return e.what();
    }
}

} // namespace

TEST(ReadOptions, DefaultsAreTheDocumentedOnes)
{
    const ReadOptions r;
    EXPECT_EQ(r.limits.max_dimension, 65536);
    EXPECT_EQ(r.limits.max_memory, 8ull << 30);
    EXPECT_FALSE(r.data);
    EXPECT_EQ(r.fixnan, FixNan::error);
    const WriteOptions w;
    EXPECT_EQ(w.gpu_quality, GpuQuality::normal);
    EXPECT_EQ(w.zstd_level, 0);
    EXPECT_EQ(w.tile_width, 0);
    for (const auto& n : fixnan_names)
        EXPECT_EQ(parse_named(fixnan_names, n.name, "--fixnan"), n.value);
    EXPECT_THROW(parse_named(fixnan_names, "zero", "--fixnan"), Error);
}

TEST(Limits, SizeAndMemoryRefuseOnePastTheLimitAndNotAtIt)
{
    TempDir dir;
    const std::string f = dir.file("wide.exr");
    write_exr(f, 100, 10, 3);
    ReadOptions r;
    r.limits.max_dimension = 100;
    EXPECT_EQ(read_error(f, r), "");
    r.limits.max_dimension = 99;
    EXPECT_NE(read_error(f, r).find("larger than the limit of 99"), std::string::npos);
    r                   = {};
    r.limits.max_memory = 100 * 10 * 3 * 4; // the float image, exactly
    EXPECT_EQ(read_error(f, r), "");
    r.limits.max_memory -= 1;
    EXPECT_NE(read_error(f, r).find("memory budget"), std::string::npos);
}

TEST(Limits, MaxChannelsIsTheChannelLimit)
{
    TempDir dir;
    write_exr(dir.file("at.exr"), 4, 3, max_channels);
    write_exr(dir.file("over.exr"), 4, 3, max_channels + 1);
    EXPECT_EQ(read_error(dir.file("at.exr"), {}), "");
    EXPECT_NE(read_error(dir.file("over.exr"), {})
                  .find("more than the limit of " + std::to_string(max_channels)),
              std::string::npos);
}
