#include <cmath>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <limits>
#include <memory>

#include <Imath/half.h>
#include <OpenEXR/ImfEnvmapAttribute.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfInputFile.h>
#include <OpenEXR/ImfTiledInputFile.h>
#include <OpenImageIO/imageio.h>
#include <dirent.h>
#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include "texkit/algo/mip/pyramid.h"
#include "texkit/core/error.h"
#include "texkit/io/color.h"
#include "texkit/io/io.h"
#include "texkit/io/outputs.h"

#include "test_util.h"

using namespace texkit;
using texkit_test::TempDir;

namespace {

int count_files(const std::string& dir)
{
    int n = 0;
    if (DIR* d = opendir(dir.c_str())) {
        while (dirent* e = readdir(d))
            if (std::string(e->d_name) != "." && std::string(e->d_name) != "..")
                ++n;
        closedir(d);
    }
    return n;
}

uint32_t crc32(const unsigned char* p, std::size_t n)
{
    uint32_t c = 0xffffffffu;
    for (std::size_t i = 0; i < n; ++i) {
        c ^= p[i];
        for (int k = 0; k < 8; ++k)
            c = (c >> 1) ^ (0xedb88320u & (0u - (c & 1u)));
    }
    return c ^ 0xffffffffu;
}

void put32(std::string& s, uint32_t v)
{
    for (int i = 3; i >= 0; --i)
        s += char((v >> (8 * i)) & 0xff);
}

// A tiny valid-looking PNG whose header claims w x h RGB pixels.
std::string png_bomb(uint32_t w, uint32_t h)
{
    std::string ihdr = "IHDR";
    put32(ihdr, w);
    put32(ihdr, h);
    ihdr += std::string("\x08\x02\x00\x00\x00", 5);
    std::string png = "\x89PNG\r\n\x1a\n";
    put32(png, 13);
    png += ihdr;
    put32(png, crc32(reinterpret_cast<const unsigned char*>(ihdr.data()), ihdr.size()));
    put32(png, 0); // an empty IDAT: the reader stops at it, after the header
    png += "IDAT";
    put32(png, crc32(reinterpret_cast<const unsigned char*>("IDAT"), 4));
    put32(png, 0);
    png += "IEND";
    put32(png, crc32(reinterpret_cast<const unsigned char*>("IEND"), 4));
    return png;
}

} // namespace

TEST(IO, ExrRoundTripIsExactForFloat)
{
    TempDir dir;
    Image img = texkit_test::random_image(17, 9, 4, 5);
    write_image(dir.file("a.exr"), img, {});
    Image back = read_image(dir.file("a.exr"));
    ASSERT_EQ(back.width, 17);
    ASSERT_EQ(back.height, 9);
    ASSERT_EQ(back.channels, 4);
    EXPECT_EQ(back.alpha_channel, 3);
    EXPECT_EQ(back.source_format, DataFormat::float32);
    EXPECT_EQ(back.pixels, img.pixels);
    EXPECT_EQ(count_files(dir.path()), 1) << "no temporary file left";
}

TEST(IO, EightBitPngIsLinearisedAndReencoded)
{
    TempDir dir;
    Image img(256, 1, 1);
    img.colorspace = "linear";
    for (int i = 0; i < 256; ++i)
        img.pixels[i] = srgb_to_linear(i / 255.0f);
    WriteOptions w;
    w.data_format = DataFormat::uint8;
    write_image(dir.file("ramp.png"), img, w);
    Image back = read_image(dir.file("ramp.png"));
    EXPECT_EQ(back.source_format, DataFormat::uint8);
    EXPECT_EQ(back.source_colorspace, "sRGB");
    for (int i = 0; i < 256; ++i)
        EXPECT_NEAR(back.pixels[i], img.pixels[i], 1e-6) << i;
    ReadOptions data;
    data.data  = true;
    Image code = read_image(dir.file("ramp.png"), data);
    for (int i = 0; i < 256; ++i)
        EXPECT_FLOAT_EQ(code.pixels[i], i / 255.0f);
}

TEST(IO, DecompressionBombIsRefusedBeforeAllocating)
{
    TempDir dir;
    std::string png = png_bomb(200000, 200000);
    EXPECT_LT(png.size(), 80u);
    std::ofstream(dir.file("bomb.png"), std::ios::binary) << png;
    try {
        read_image(dir.file("bomb.png"));
        FAIL() << "expected an error";
    } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("200000x200000"), std::string::npos) << e.what();
    }
}

TEST(IO, MemoryBudgetIsChecked)
{
    TempDir dir;
    write_image(dir.file("a.exr"), texkit_test::random_image(64, 64, 3), {});
    ReadOptions r;
    r.limits.max_memory = 64 * 64 * 3 * 4 - 1;
    EXPECT_THROW(read_image(dir.file("a.exr"), r), Error);
    r.limits.max_memory = 64 * 64 * 3 * 4;
    EXPECT_NO_THROW(read_image(dir.file("a.exr"), r));
}

TEST(IO, InBandsTheBudgetBoundsEachBandNotTheImage)
{
    TempDir dir;
    const Image img = texkit_test::random_image(64, 64, 3, 5);
    write_image(dir.file("a.exr"), img, {});
    write_image(dir.file("a.png"), img, {});
    ReadOptions r;
    r.data              = true;
    r.in_bands          = true;
    r.limits.max_memory = 16 * 64 * 3 * 4;  // 16 rows
    RowReader reader(dir.file("a.exr"), r); // the header alone: no refusal
    EXPECT_EQ(rows_within_budget(reader.header(), 64, r.limits), 4); // a quarter
    EXPECT_EQ(rows_within_budget(reader.header(), 2, r.limits), 2);
    const Image band = reader.read_band(16); // at the budget
    EXPECT_TRUE(std::equal(band.pixels.begin(), band.pixels.end(), img.row(0)));
    EXPECT_THROW(reader.read_band(17), Error); // one row past it
    EXPECT_THROW(reader.read_rows(0, 64), Error);
    // A whole read (a PNG is read whole) is the image's own check.
    EXPECT_THROW(read_image(dir.file("a.png"), r), Error);
    r.limits.max_memory = 64 * 64 * 3 * 4;
    EXPECT_NO_THROW(read_image(dir.file("a.png"), r));
    EXPECT_THROW(check_memory_budget("x", 64, 65, 3, r.limits), Error);
    EXPECT_NO_THROW(check_memory_budget("x", 64, 64, 3, r.limits));
}

TEST(IO, MissingEmptyAndNonImageFilesGiveErrors)
{
    TempDir dir;
    EXPECT_THROW(read_image(dir.file("missing.exr")), Error);
    std::ofstream(dir.file("empty.exr"));
    EXPECT_THROW(read_image(dir.file("empty.exr")), Error);
    std::ofstream(dir.file("text.png")) << "this is not a picture\n";
    EXPECT_THROW(read_image(dir.file("text.png")), Error);
    EXPECT_THROW(read_image(dir.path()), Error);
}

TEST(IO, FailedWriteLeavesNothingAndKeepsTheOldFile)
{
    TempDir dir;
    Image img = texkit_test::random_image(8, 8, 3);
    EXPECT_THROW(write_image(dir.file("nofolder/a.exr"), img, {}), Error);
    std::ofstream(dir.file("old.png")) << "old";
    // PNG cannot hold MIP levels: the error comes after the temp file exists.
    EXPECT_THROW(write_mipmap(dir.file("old.png"), { img, img }, {}), Error);
    EXPECT_EQ(count_files(dir.path()), 1);
    std::ifstream f(dir.file("old.png"));
    std::string s;
    f >> s;
    EXPECT_EQ(s, "old");
}

TEST(IO, OutputFormatFromExtensionOrOption)
{
    EXPECT_EQ(output_format_name("a.exr", ""), "openexr");
    EXPECT_EQ(output_format_name("a.tx", ""), "tiff");
    EXPECT_EQ(output_format_name("-", ""), "openexr");
    EXPECT_EQ(output_format_name("-", "png"), "png");
    EXPECT_THROW(output_format_name("noext", ""), Error);
    EXPECT_THROW(output_format_name("a.xyz", ""), Error);
    Image img(1, 1, 3);
    img.source_format = DataFormat::uint8;
    EXPECT_EQ(resolve_data_format("a.exr", img, {}), DataFormat::half);
    EXPECT_EQ(resolve_data_format("a.tif", img, {}), DataFormat::uint8);
}

TEST(IO, SameFileSeesThroughDifferentSpellings)
{
    TempDir dir;
    std::ofstream(dir.file("a.exr")) << "x";
    EXPECT_TRUE(same_file(dir.file("a.exr"), dir.path() + "/./a.exr"));
    EXPECT_FALSE(same_file(dir.file("a.exr"), dir.file("b.exr")));
}

TEST(IO, RowReaderBandsConcatenateToTheWholeImage)
{
    TempDir dir;
    Image img = texkit_test::random_image(31, 45, 3, 8);
    WriteOptions tiled;
    tiled.tile_width = tiled.tile_height = 16;
    write_image(dir.file("a.exr"), img, {});
    write_image(dir.file("t.exr"), img, tiled);
    WriteOptions png;
    png.data_format = DataFormat::uint16;
    write_image(dir.file("a.png"), img, png);
    for (std::string f : { "a.exr", "t.exr", "a.png" }) {
        Image whole = read_image(dir.file(f));
        RowReader r(dir.file(f), {});
        EXPECT_EQ(r.header().width, 31);
        EXPECT_EQ(r.header().height, 45);
        EXPECT_TRUE(r.header().pixels.empty());
        PixelVector joined;
        for (int y = 0; y < 45; y += 10) {
            Image b = r.read_band(10);
            EXPECT_EQ(b.height, std::min(10, 45 - y));
            joined.insert(joined.end(), b.pixels.begin(), b.pixels.end());
        }
        EXPECT_EQ(joined, whole.pixels) << f;
    }
}

// Finite in, finite out: a float write saturates values past the stored
// type's range (a half's 65504) and refuses NaN before writing anything.
TEST(IO, WritesSaturateToTheTypeAndRefuseNaN)
{
    TempDir dir;
    Image img(2, 1, 1);
    img.pixels = { 1e6f, -std::numeric_limits<float>::infinity() };
    WriteOptions half;
    half.data_format = DataFormat::half;
    write_image(dir.file("h.exr"), img, half);
    Image back = read_image(dir.file("h.exr"));
    EXPECT_EQ(back.pixels[0], 65504.0f);
    EXPECT_EQ(back.pixels[1], -65504.0f);
    write_image(dir.file("f.exr"), img, {});
    back = read_image(dir.file("f.exr"));
    EXPECT_EQ(back.pixels[0], 1e6f);
    EXPECT_EQ(back.pixels[1], -std::numeric_limits<float>::max());
    img.pixels[0] = std::nanf("");
    EXPECT_THROW(write_image(dir.file("n.exr"), img, {}), Error);
    EXPECT_FALSE(std::ifstream(dir.file("n.exr")).good()) << "nothing written";
}

TEST(IO, NaNInALaterBandIsReportedWhereItIs)
{
    TempDir dir;
    Image img                           = texkit_test::random_image(8, 40, 1, 2);
    img.pixels[std::size_t(33) * 8 + 5] = std::nanf("");
    { // by OpenImageIO: texkit writes no NaN
        OIIO::ImageSpec spec(8, 40, 1, OIIO::TypeFloat);
        auto out = OIIO::ImageOutput::create(dir.file("n.exr"));
        ASSERT_TRUE(out && out->open(dir.file("n.exr"), spec));
        ASSERT_TRUE(out->write_image(OIIO::TypeFloat, img.pixels.data()));
        out->close();
    }
    RowReader r(dir.file("n.exr"), {});
    r.read_band(16);
    r.read_band(16);
    try {
        r.read_band(16);
        FAIL() << "expected an error";
    } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("(5, 33)"), std::string::npos) << e.what();
    }
}

// Tiled EXRs with no or ZIP compression are encoded by texkit (packing,
// predictor, libdeflate) and written through OpenEXR's core library. OpenEXR's
// C++ reader must read back what OpenEXR's own encoder (rle) stores for the
// same texels, and float texels exactly: every level, partial tiles at odd
// sizes, channels in any order, half/float/uint32, incompressible chunks
// (stored raw) and compressible ones, a channel name over 31 bytes.
TEST(IO, TiledExrChunksReadBackThroughOpenEXR)
{
    TempDir dir;
    struct Case {
        std::string compression;
        DataFormat df;
        int tile_w, tile_h;
    };
    const Case cases[] = {
        { "zip", DataFormat::float32, 16, 8 }, { "zip", DataFormat::half, 64, 64 },
        { "zips", DataFormat::float32, 5, 7 }, { "zip:1", DataFormat::uint32, 16, 16 },
        { "zip:9", DataFormat::half, 32, 4 },  { "none", DataFormat::float32, 16, 8 }
    };
    const int W = 67, H = 45, C = 6;
    const auto sizes = mip_sizes(W, H);
    // Interleaved R G B A Z and a long name: the file sorts them by name.
    Image proto(1, 1, C);
    proto.channel_names = { "R", "G", "B", "A", "Z", "a.layer.name.longer.than.31.bytes.Y" };
    proto.alpha_channel = 3;
    proto.colorspace    = "linear";
    std::vector<Image> levels;
    for (std::size_t l = 0; l < sizes.size(); ++l) {
        Image img =
            texkit_test::random_image(sizes[l].first, sizes[l].second, C, uint32_t(l + 3));
        for (int y = 0; y < img.height; ++y) // noise above, flat below
            for (int i = 0; i < img.width * C; ++i)
                img.row(y)[i] = y < img.height / 2 ? img.row(y)[i] : 0.5f;
        levels.push_back(img);
    }
    auto write = [&](const std::string& file, const WriteOptions& o) {
        TextureWriter w(file, sizes, like(proto, 0, 0), o);
        for (std::size_t l = 0; l < sizes.size(); ++l) {
            const Image& img = levels[l];
            const int band   = w.band_height() * 2; // whole tile rows, as mkmip streams
            for (int y0 = 0; y0 < img.height; y0 += band) {
                Image b = like(img, img.width, std::min(band, img.height - y0));
                std::copy(img.row(y0), img.row(y0) + b.pixels.size(), b.pixels.begin());
                w.write_band(int(l), y0, b);
            }
        }
        w.finish(std::vector<double>(C, 0.0));
    };
    auto read_level = [&](Imf::TiledInputFile& in, int l) {
        const int w = in.levelWidth(l), h = in.levelHeight(l);
        std::vector<float> back(std::size_t(w) * h * C, -1.0f);
        Imf::FrameBuffer fb;
        for (int c = 0; c < C; ++c)
            fb.insert(proto.channel_names[std::size_t(c)],
                      Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(back.data() + c),
                                 C * sizeof(float), C * sizeof(float) * std::size_t(w)));
        in.setFrameBuffer(fb);
        in.readTiles(0, in.numXTiles(l) - 1, 0, in.numYTiles(l) - 1, l, l);
        return back;
    };
    for (const Case& k : cases) {
        SCOPED_TRACE(k.compression + " tile " + std::to_string(k.tile_w) + "x"
                     + std::to_string(k.tile_h));
        WriteOptions o;
        o.data_format = k.df;
        o.tile_width  = k.tile_w;
        o.tile_height = k.tile_h;
        o.compression = "rle"; // OpenEXR's C++ encoder
        write(dir.file("rle.exr"), o);
        o.compression          = k.compression;
        const std::string file = dir.file("t-" + std::to_string(&k - cases) + ".exr");
        write(file, o);
        Imf::TiledInputFile in(file.c_str()), ref(dir.file("rle.exr").c_str());
        ASSERT_EQ(in.numLevels(), int(sizes.size()));
        EXPECT_EQ(in.tileXSize(), unsigned(k.tile_w));
        EXPECT_EQ(in.tileYSize(), unsigned(k.tile_h));
        for (int l = 0; l < in.numLevels(); ++l) {
            ASSERT_EQ(in.levelWidth(l), sizes[std::size_t(l)].first);
            ASSERT_EQ(in.levelHeight(l), sizes[std::size_t(l)].second);
            std::vector<float> back = read_level(in, l);
            EXPECT_EQ(back, read_level(ref, l)) << "level " << l;
            if (k.df == DataFormat::float32)
                EXPECT_TRUE(
                    std::equal(back.begin(), back.end(), levels[std::size_t(l)].pixels.begin()))
                    << "level " << l;
        }
    }
    // zip compresses the flat half and stores noisy chunks as they are:
    // well under the size of no compression.
    struct stat zip_st {
    }, none_st {};
    ASSERT_EQ(stat(dir.file("t-0.exr").c_str(), &zip_st), 0);
    ASSERT_EQ(stat(dir.file("t-5.exr").c_str(), &none_st), 0);
    EXPECT_LT(zip_st.st_size, none_st.st_size * 3 / 4);
}

// The same for scanline files (ZIP: chunks of 16 rows, the last one short;
// ZIPS and none: one row), whole images as every tool writes them.
TEST(IO, ScanlineExrChunksReadBackThroughOpenEXR)
{
    TempDir dir;
    Image img         = texkit_test::random_image(37, 45, 4, 9);
    img.channel_names = { "R", "G", "B", "A" };
    img.alpha_channel = 3;
    for (int y = 20; y < img.height; ++y) // flat below row 20: compressible
        for (int i = 0; i < img.width * 4; ++i)
            img.row(y)[i] = 0.25f;
    for (DataFormat df : { DataFormat::float32, DataFormat::half }) {
        WriteOptions o;
        o.data_format = df;
        o.compression = "rle"; // OpenEXR's C++ encoder
        write_image(dir.file("rle.exr"), img, o);
        Image ref = read_image(dir.file("rle.exr"));
        for (std::string c : { "zip", "zips", "none", "zip:2" }) {
            o.compression = c;
            write_image(dir.file(c + ".exr"), img, o);
            Imf::InputFile in(dir.file(c + ".exr").c_str());
            EXPECT_FALSE(in.header().hasTileDescription()) << c;
            EXPECT_EQ(in.header().compression(), c == "none"   ? Imf::NO_COMPRESSION
                                                 : c == "zips" ? Imf::ZIPS_COMPRESSION
                                                               : Imf::ZIP_COMPRESSION);
            Image back = read_image(dir.file(c + ".exr"));
            EXPECT_TRUE(std::equal(back.pixels.begin(), back.pixels.end(), ref.pixels.begin()))
                << c;
            if (df == DataFormat::float32)
                EXPECT_TRUE(
                    std::equal(back.pixels.begin(), back.pixels.end(), img.pixels.begin()))
                    << c;
        }
    }
}

// Both EXR writers (texkit's chunks for zip, OpenEXR's C++ one for rle),
// scanline and tiled, store the same attributes and no clock.
TEST(IO, ExrCarriesMetadataAndNoClock)
{
    TempDir dir;
    Image img                            = texkit_test::random_image(40, 20, 3);
    img.metadata.strings["texkit:note"]  = "hello";
    img.metadata.ints["texkit:count"]    = 7;
    img.metadata.floats["texkit:offset"] = { 0.25f, 0.5f, 0.75f };
    img.metadata.floats["texkit:scale"]  = { 2.0f };
    img.metadata.ints["envmap"]          = 0;
    for (std::string compression : { "zip", "rle" })
        for (int tile : { 0, 16 }) {
            SCOPED_TRACE(compression + " tile " + std::to_string(tile));
            WriteOptions w;
            w.software    = "texkit test";
            w.compression = compression;
            w.tile_width = w.tile_height = tile;
            write_image(dir.file("m.exr"), img, w);
            auto in = OIIO::ImageInput::open(dir.file("m.exr"));
            ASSERT_TRUE(in);
            const OIIO::ImageSpec& s = in->spec();
            EXPECT_EQ(s.tile_width, tile);
            EXPECT_EQ(s.get_string_attribute("compression"), compression);
            EXPECT_EQ(s.get_string_attribute("texkit:note"), "hello");
            EXPECT_EQ(s.get_int_attribute("texkit:count"), 7);
            EXPECT_EQ(s.get_float_attribute("texkit:scale"), 2.0f);
            EXPECT_EQ(s.get_string_attribute("Software"), "texkit test");
            EXPECT_EQ(s.get_string_attribute("DateTime"), "");
            const OIIO::ParamValue* p = s.find_attribute("texkit:offset");
            ASSERT_TRUE(p);
            ASSERT_EQ(p->type().numelements() * p->nvalues(), 3);
            EXPECT_EQ(static_cast<const float*>(p->data())[2], 0.75f);
            in->close();
            Imf::InputFile exr(dir.file("m.exr").c_str());
            EXPECT_TRUE(exr.header().findTypedAttribute<Imf::EnvmapAttribute>("envmap"));
            Image back = read_image(dir.file("m.exr"));
            EXPECT_EQ(back.pixels, img.pixels);
        }
}

TEST(IO, ContentDecidesTheFormatNotTheName)
{
    TempDir dir;
    Image img = texkit_test::random_image(8, 8, 3, 6);
    write_image(dir.file("a.exr"), img, {});
    std::rename(dir.file("a.exr").c_str(), dir.file("really-exr.png").c_str());
    std::rename(dir.file("really-exr.png").c_str(), dir.file("no_extension").c_str());
    Image back = read_image(dir.file("no_extension"));
    EXPECT_EQ(back.pixels, img.pixels);
}

// texkit reads PNG through libpng itself; what it reads must be what
// OpenImageIO reads (values, names, alpha, storage type), for every kind of
// PNG: grey, grey+alpha, RGB, RGBA, 8 and 16 bits, palette, interlaced.
TEST(Png, ReadsWhatOpenImageIOReads)
{
    texkit_test::TempDir dir;
    // Debian's ImageMagick by its own path (scripts/install-deps.sh installs
    // it), checked to be ImageMagick: another `convert` may come first on PATH.
    const char* imagemagick = "/usr/bin/convert";
    ASSERT_EQ(std::system(
                  (std::string(imagemagick) + " -version 2>/dev/null | grep -q ImageMagick")
                      .c_str()),
              0)
        << imagemagick << " is not ImageMagick; run scripts/install-deps.sh";
    struct Case {
        const char* name;
        int channels;
        OIIO::TypeDesc type;
        const char* convert; // ImageMagick options for a second variant, or null
    };
    const Case cases[] = {
        { "y8", 1, OIIO::TypeDesc::UINT8, nullptr },
        { "ya8", 2, OIIO::TypeDesc::UINT8, nullptr },
        { "rgb8", 3, OIIO::TypeDesc::UINT8, "-type Palette PNG8:" },
        { "rgba8", 4, OIIO::TypeDesc::UINT8, "-interlace PNG PNG32:" },
        { "y16", 1, OIIO::TypeDesc::UINT16, nullptr },
        { "rgb16", 3, OIIO::TypeDesc::UINT16, "-interlace PNG PNG48:" },
    };
    for (const Case& c : cases) {
        std::vector<std::string> files = { dir.file(std::string(c.name) + ".png") };
        {
            OIIO::ImageSpec spec(37, 23, c.channels, c.type);
            if (c.channels == 2 || c.channels == 4)
                spec.alpha_channel = c.channels - 1;
            texkit::Image src = texkit_test::random_image(37, 23, c.channels, 5);
            auto out          = OIIO::ImageOutput::create(files[0]);
            ASSERT_TRUE(out && out->open(files[0], spec));
            ASSERT_TRUE(out->write_image(OIIO::TypeFloat, src.pixels.data()));
            out->close();
        }
        if (c.convert) {
            // A palette image needs few colours: posterise first.
            std::string f      = dir.file(std::string(c.name) + "-im.png");
            std::string opts   = c.convert;
            std::string prefix = opts.substr(opts.rfind(' ') + 1);
            std::string cmd    = std::string(imagemagick) + " '" + files[0] + "' -posterize 4 "
                              + opts.substr(0, opts.rfind(' ')) + " '" + prefix + f + "'";
            ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
            files.push_back(f);
        }
        for (const std::string& f : files) {
            OIIO::ImageSpec config;
            config.attribute("oiio:UnassociatedAlpha", 1);
            auto in = OIIO::ImageInput::open(f, &config);
            ASSERT_TRUE(in) << f;
            const OIIO::ImageSpec spec = in->spec();
            std::vector<float> want(std::size_t(spec.width) * spec.height * spec.nchannels);
            ASSERT_TRUE(in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeFloat, want.data()));
            texkit::ReadOptions o;
            o.data            = true;
            texkit::Image got = texkit::read_image(f, o);
            ASSERT_EQ(got.width, spec.width) << f;
            ASSERT_EQ(got.channels, spec.nchannels) << f;
            EXPECT_EQ(got.alpha_channel, spec.alpha_channel) << f;
            EXPECT_EQ(got.channel_names, spec.channelnames) << f;
            EXPECT_EQ(got.source_format, spec.format == OIIO::TypeDesc::UINT16
                                             ? texkit::DataFormat::uint16
                                             : texkit::DataFormat::uint8)
                << f;
            for (std::size_t i = 0; i < want.size(); ++i)
                ASSERT_EQ(got.pixels[i], want[i]) << f << " value " << i;
        }
    }
}

TEST(Png, TruncatedAndHugeFilesAreRefused)
{
    texkit_test::TempDir dir;
    std::string f = dir.file("t.png");
    {
        OIIO::ImageSpec spec(64, 64, 3, OIIO::TypeDesc::UINT8);
        texkit::Image src = texkit_test::random_image(64, 64, 3, 2);
        auto out          = OIIO::ImageOutput::create(f);
        ASSERT_TRUE(out && out->open(f, spec));
        out->write_image(OIIO::TypeFloat, src.pixels.data());
        out->close();
    }
    std::ifstream in(f, std::ios::binary);
    std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    std::string cut = dir.file("cut.png");
    std::ofstream(cut, std::ios::binary) << bytes.substr(0, bytes.size() / 2);
    EXPECT_THROW(texkit::read_image(cut), texkit::Error);
    texkit::ReadOptions o;
    o.limits.max_memory = 4096; // 64 x 64 x 3 floats is 48 KiB
    EXPECT_THROW(texkit::read_image(f, o), texkit::Error);
}

namespace {

std::string slurp(const std::string& path)
{
    std::ifstream in(path, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), {});
}

} // namespace

TEST(OutputGroup, AFailedPublishLeavesEveryPathAsItWas)
{
    // Three outputs over three existing files; the last target becomes a
    // folder before the group publishes, so its rename fails after the
    // first two are in place: those two must come back as they were.
    texkit_test::TempDir dir;
    const std::string a = dir.file("a.txt"), b = dir.file("b.txt"), c = dir.file("c.txt");
    texkit::write_text(a, "old a");
    texkit::write_text(b, "old b");
    {
        texkit::OutputGroup group;
        texkit::write_text(a, "new a");
        texkit::write_text(b, "new b");
        texkit::write_text(c, "new c");
        ASSERT_EQ(0, mkdir(c.c_str(), 0755));
        ASSERT_EQ(0, close(open((c + "/inside").c_str(), O_CREAT | O_WRONLY, 0644)));
        EXPECT_THROW(group.publish(), texkit::Error);
    }
    EXPECT_EQ("old a", slurp(a));
    EXPECT_EQ("old b", slurp(b));
    struct stat st;
    ASSERT_EQ(0, stat(c.c_str(), &st));
    EXPECT_TRUE(S_ISDIR(st.st_mode));
    // Nothing else is left in the folder: no staged or kept temporaries.
    int entries = 0;
    for (DIR* d = opendir(dir.path().c_str()); d;) {
        dirent* e = readdir(d);
        if (!e) {
            closedir(d);
            break;
        }
        if (std::string(e->d_name) != "." && std::string(e->d_name) != "..")
            ++entries;
    }
    EXPECT_EQ(3, entries);
}

TEST(OutputGroup, StreamsAreWrittenBeforeAnyFileReplacesAnother)
{
    // A stream that fails (/dev/full) fails the group before any file is
    // touched: the existing file keeps its bytes.
    texkit_test::TempDir dir;
    const std::string a = dir.file("a.txt");
    texkit::write_text(a, "old a");
    {
        texkit::OutputGroup group;
        texkit::write_text(a, "new a");
        texkit::write_text("/dev/full", "stream");
        EXPECT_THROW(group.publish(), texkit::Error);
    }
    EXPECT_EQ("old a", slurp(a));
}

TEST(RowReader, ReadsEveryLevelOfAMipTextureInOneOpenFromAFileOrFromMemory)
{
    TempDir dir;
    const int W = 37, H = 20, C = 3;
    const auto sizes = mip_sizes(W, H);
    Image proto(1, 1, C);
    proto.channel_names = { "R", "G", "B" };
    proto.alpha_channel = -1;
    proto.colorspace    = "linear";
    std::vector<Image> levels;
    WriteOptions o;
    o.data_format = DataFormat::float32;
    o.tile_width = o.tile_height = 16;
    const std::string file       = dir.file("mip.exr");
    {
        TextureWriter w(file, sizes, like(proto, 0, 0), o);
        for (std::size_t l = 0; l < sizes.size(); ++l) {
            levels.push_back(
                texkit_test::random_image(sizes[l].first, sizes[l].second, C, uint32_t(l + 9)));
            w.write_band(int(l), 0, levels.back());
        }
        w.finish(std::vector<double>(C, 0.0));
    }
    std::ifstream in(file, std::ios::binary);
    std::vector<unsigned char> bytes((std::istreambuf_iterator<char>(in)),
                                     std::istreambuf_iterator<char>());
    ReadOptions r;
    r.data = true;
    for (bool memory : { false, true }) {
        SCOPED_TRACE(memory ? "memory" : "file");
        auto reader  = memory ? std::make_unique<RowReader>(bytes, "-", r)
                              : std::make_unique<RowReader>(file, r);
        Image level0 = reader->read_band(H);
        EXPECT_EQ(level0.pixels, levels[0].pixels);
        std::vector<Image> lower = reader->read_lower_levels(level0);
        ASSERT_EQ(lower.size() + 1, levels.size());
        for (std::size_t l = 0; l < lower.size(); ++l) {
            EXPECT_EQ(lower[l].width, sizes[l + 1].first);
            EXPECT_EQ(lower[l].height, sizes[l + 1].second);
            EXPECT_EQ(lower[l].channel_names, proto.channel_names);
            EXPECT_EQ(lower[l].pixels, levels[l + 1].pixels) << "level " << l + 1;
        }
    }
    // One level, or not an EXR: nothing below level 0.
    write_image(dir.file("flat.exr"), levels[0], {});
    write_image(dir.file("flat.png"), levels[0], {});
    for (const char* name : { "flat.exr", "flat.png" }) {
        RowReader reader(dir.file(name), r);
        Image level0 = reader.read_band(H);
        EXPECT_TRUE(reader.read_lower_levels(level0).empty()) << name;
    }
}

TEST(TableWriter, BandsMakeWriteTablesFile)
{
    // 2100 rows: three of the EXR writer's groups of 64 ZIP chunks, so each
    // group decides alone whether ZIP pays (random floats: it does not;
    // the smooth uint32 ramp: it does).
    TempDir a, b;
    const int W = 300, H = 2100, C = 2;
    Image proto(1, 1, C);
    proto.width = W, proto.height = H;
    proto.pixels.clear();
    proto.channel_names = { "R", "G" };
    proto.alpha_channel = -1;
    proto.colorspace    = "data";
    std::vector<float> f(std::size_t(W) * H * C);
    std::vector<uint32_t> u(f.size());
    std::vector<double> d(f.size());
    const Image noise = texkit_test::random_image(W, H, C, 31);
    for (std::size_t i = 0; i < f.size(); ++i) {
        f[i] = noise.pixels[i];
        u[i] = uint32_t(i * 7);
        d[i] = double(noise.pixels[i]) / 3;
    }
    struct Case {
        const char* name;
        DataFormat type;
        const void* data;
        std::size_t value;
    };
    const Case cases[] = { { "f.exr", DataFormat::float32, f.data(), 4 },
                           { "u.exr", DataFormat::uint32, u.data(), 4 },
                           { "d.tif", DataFormat::float64, d.data(), 8 } };
    for (const Case& k : cases) {
        write_table(a.file(k.name), proto, k.type, k.data, {});
        TableWriter w(b.file(k.name), proto, k.type, {});
        const int rows = w.band_rows();
        EXPECT_GE(rows, 1);
        const std::size_t row_bytes = std::size_t(W) * C * k.value;
        for (int y0 = 0; y0 < H; y0 += rows)
            w.write_band(y0, std::min(rows, H - y0),
                         static_cast<const unsigned char*>(k.data)
                             + std::size_t(y0) * row_bytes);
        w.finish();
        std::ifstream fa(a.file(k.name), std::ios::binary),
            fb(b.file(k.name), std::ios::binary);
        const std::string sa((std::istreambuf_iterator<char>(fa)),
                             std::istreambuf_iterator<char>());
        const std::string sb((std::istreambuf_iterator<char>(fb)),
                             std::istreambuf_iterator<char>());
        EXPECT_GT(sa.size(), 1000u);
        EXPECT_TRUE(sa == sb) << k.name;
    }
}

TEST(ImageWriter, BandsOfAnyHeightMakeWriteImagesFile)
{
    // 2100 rows of noise beside a smooth ramp: more than two of the EXR
    // writer's groups of ZIP chunks, each deciding alone whether ZIP pays;
    // bands of 1, 37 and 700 rows cross the groups' edges.
    TempDir a, b;
    const int W = 90, H = 2100, C = 3;
    Image img = texkit_test::random_image(W, H, C, 7);
    for (int y = H / 2; y < H; ++y)
        for (int x = 0; x < W; ++x)
            for (int c = 0; c < C; ++c)
                img.at(x, y)[c] = float(x + y) / float(W + H);
    img.colorspace = "data";
    auto bytes     = [](const std::string& p) {
        std::ifstream f(p, std::ios::binary);
        return std::string((std::istreambuf_iterator<char>(f)),
                               std::istreambuf_iterator<char>());
    };
    for (const char* name : { "i.exr", "h.exr", "i.png" }) {
        WriteOptions o;
        o.data_format = std::string(name) == "h.exr" ? DataFormat::half : DataFormat::unknown;
        write_image(a.file(name), img, o);
        for (int rows : { 1, 37, 700 }) {
            SCOPED_TRACE(std::string(name) + " in bands of " + std::to_string(rows));
            std::remove(b.file(name).c_str());
            ImageWriter w(b.file(name), img, o);
            for (int y0 = 0; y0 < H; y0 += rows) {
                const int n = std::min(rows, H - y0);
                Image band  = like_for_writing(img, W, n);
                std::copy(img.row(y0), img.row(y0) + band.value_count(), band.pixels.begin());
                w.write_rows(band);
            }
            struct stat st;
            EXPECT_NE(stat(b.file(name).c_str(), &st), 0) << "the file appears at finish()";
            w.finish();
            const std::string sa = bytes(a.file(name));
            EXPECT_GT(sa.size(), 1000u);
            EXPECT_TRUE(sa == bytes(b.file(name)));
        }
    }
}

TEST(RowReader, ReadRowsOutOfOrderLeavesTheBandsInPlace)
{
    TempDir dir;
    const int W = 40, H = 300;
    const Image img = texkit_test::random_image(W, H, 2, 11);
    write_image(dir.file("r.exr"), img, {});
    write_image(dir.file("r.png"), img, {});
    ReadOptions r;
    r.data = true;
    for (const char* name : { "r.exr", "r.png" }) {
        SCOPED_TRACE(name);
        RowReader whole(dir.file(name), r);
        const Image all = whole.read_band(H);
        RowReader reader(dir.file(name), r);
        const Image last = reader.read_rows(H - 3, 3); // first, as a periodic wrap asks
        EXPECT_EQ(last.height, 3);
        EXPECT_TRUE(std::equal(last.pixels.begin(), last.pixels.end(), all.row(H - 3)));
        for (int y0 = 0; y0 < H; y0 += 64) {
            const Image band = reader.read_band(64);
            EXPECT_TRUE(std::equal(band.pixels.begin(), band.pixels.end(), all.row(y0)))
                << "band at " << y0;
        }
        const Image mid = reader.read_rows(100, 5);
        EXPECT_TRUE(std::equal(mid.pixels.begin(), mid.pixels.end(), all.row(100)));
    }
}
