// Hostile and damaged inputs through texkit's read path (texkit/io.h): a
// read that cannot deliver every texel is an error, and no header may make
// texkit spend memory or time the file does not justify.
#include <cstdint>
#include <cstring>
#include <fstream>
#include <string>
#include <vector>

#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>

#include "texkit/core/error.h"
#include "texkit/io/io.h"

#include "test_util.h"

using namespace texkit;
using texkit_test::TempDir;

namespace {

using Bytes = std::vector<unsigned char>;

void put16(Bytes& b, uint32_t v)
{
    b.push_back(uint8_t(v)), b.push_back(uint8_t(v >> 8));
}
void put32(Bytes& b, uint32_t v)
{
    put16(b, v & 0xffff);
    put16(b, v >> 16);
}

// An uncompressed 8-bit RGB TIFF with its directory first and its one strip
// last (as many writers lay them out), so that cutting the file cuts texels.
// `claim` overrides the size the header states; `strip_at` the strip offset.
Bytes tiff(int w, int h, uint32_t claim_w = 0, uint32_t claim_h = 0, uint32_t strip_at = 0)
{
    const uint32_t n = 10, ifd_size = 2 + 12 * n + 4, bps_at = 8 + ifd_size,
                   data_at = bps_at + 6;
    const uint32_t bytes   = uint32_t(w * h * 3);
    Bytes b                = { 'I', 'I', 42, 0 };
    put32(b, 8);
    put16(b, n);
    auto entry = [&](uint16_t tag, uint16_t type, uint32_t count, uint32_t value) {
        put16(b, tag);
        put16(b, type);
        put32(b, count);
        put32(b, value); // SHORT values sit in the low half (little-endian)
    };
    entry(256, 3, 1, claim_w ? claim_w : uint32_t(w));
    entry(257, 3, 1, claim_h ? claim_h : uint32_t(h));
    entry(258, 3, 3, bps_at);
    entry(259, 3, 1, 1); // no compression
    entry(262, 3, 1, 2); // RGB
    entry(273, 4, 1, strip_at ? strip_at : data_at);
    entry(277, 3, 1, 3);
    entry(278, 3, 1, claim_h ? claim_h : uint32_t(h));
    entry(279, 4, 1, bytes);
    entry(284, 3, 1, 1);
    put32(b, 0); // no next directory
    put16(b, 8), put16(b, 8), put16(b, 8);
    for (uint32_t i = 0; i < bytes; ++i)
        b.push_back(uint8_t(i * 7 + 3));
    return b;
}

std::string file_with(const TempDir& dir, const std::string& name, const Bytes& b)
{
    std::string f = dir.file(name);
    std::ofstream(f, std::ios::binary)
        .write(reinterpret_cast<const char*>(b.data()), std::streamsize(b.size()));
    return f;
}

// The message of the Error read_image throws ("" if it reads).
std::string read_error(const std::string& path, const ReadOptions& o = {})
{
    try {
        read_image(path, o);
        return "";
    } catch (const Error& e) {
        return e.what();
    }
}

} // namespace

TEST(Hostile, TiffsThatDoNotHoldEveryTexelAreRefused)
{
    TempDir dir;
    ReadOptions data;
    data.data = true;
    // The whole file reads, texel for texel.
    Bytes whole = tiff(64, 64);
    Image img   = read_image(file_with(dir, "whole.tif", whole), data);
    ASSERT_EQ(img.width, 64);
    EXPECT_NEAR(img.pixels[1] * 255.0f, 10.0f, 1e-3); // byte 1 = 1*7+3
    // Cut at half and at nine tenths; the strip moved past the end.
    for (double keep : { 0.5, 0.9 }) {
        Bytes cut(whole.begin(), whole.begin() + std::ptrdiff_t(whole.size() * keep));
        std::string e = read_error(file_with(dir, "cut.tif", cut), data);
        EXPECT_NE(e.find("every texel"), std::string::npos) << keep << ": " << e;
    }
    std::string e = read_error(file_with(dir, "off.tif", tiff(64, 64, 0, 0, 1u << 20)), data);
    EXPECT_NE(e.find("every texel"), std::string::npos) << e;
    // 150 bytes claiming 16000x16000: refused before any allocation.
    Bytes claim = tiff(8, 8, 16000, 16000);
    claim.resize(150);
    e = read_error(file_with(dir, "claim.tif", claim), data);
    EXPECT_NE(e.find("damaged"), std::string::npos) << e;
}

TEST(Hostile, TiffDirectoryLoopsAndFloodsAreRefused)
{
    TempDir dir;
    // The directory's next offset points at itself.
    Bytes loop                = tiff(8, 8);
    const std::size_t next_at = 8 + 2 + 12 * 10;
    loop[next_at] = 8, loop[next_at + 1] = loop[next_at + 2] = loop[next_at + 3] = 0;
    EXPECT_NE(read_error(file_with(dir, "loop.tif", loop)).find("loop"), std::string::npos);
    // 2000 empty directories chained one after another.
    Bytes flood    = tiff(8, 8);
    uint32_t at    = uint32_t(flood.size());
    flood[next_at] = uint8_t(at), flood[next_at + 1] = uint8_t(at >> 8);
    flood[next_at + 2] = uint8_t(at >> 16), flood[next_at + 3] = 0;
    for (int i = 0; i < 2000; ++i) {
        put16(flood, 0);
        put32(flood, i == 1999 ? 0 : uint32_t(flood.size()) + 4);
    }
    EXPECT_NE(read_error(file_with(dir, "flood.tif", flood)).find("directories"),
              std::string::npos);
}

TEST(Hostile, JpegScansAreBounded)
{
    TempDir dir;
    std::string f = dir.file("p.jpg");
    {
        OIIO::ImageSpec spec(64, 48, 3, OIIO::TypeDesc::UINT8);
        spec.attribute("jpeg:progressive", 1);
        Image src = texkit_test::random_image(64, 48, 3, 9);
        auto out  = OIIO::ImageOutput::create(f);
        ASSERT_TRUE(out && out->open(f, spec));
        ASSERT_TRUE(out->write_image(OIIO::TypeFloat, src.pixels.data()));
        out->close();
    }
    EXPECT_EQ(read_error(f), ""); // a progressive JPEG's ten scans are fine
    // The first scan repeated 2000 times before the end.
    std::ifstream in(f, std::ios::binary);
    Bytes b((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    std::size_t sos = 0, next = 0;
    for (std::size_t p = 2; p + 1 < b.size(); ++p)
        if (b[p] == 0xFF && b[p + 1] == 0xDA) {
            if (!sos) {
                sos = p;
            } else {
                next = p;
                break;
            }
        }
    ASSERT_GT(next, sos);
    Bytes scan(b.begin() + std::ptrdiff_t(sos), b.begin() + std::ptrdiff_t(next));
    Bytes hostile(b.begin(), b.begin() + std::ptrdiff_t(next));
    for (int i = 0; i < 2000; ++i)
        hostile.insert(hostile.end(), scan.begin(), scan.end());
    hostile.insert(hostile.end(), b.begin() + std::ptrdiff_t(next), b.end());
    std::string e = read_error(file_with(dir, "many.jpg", hostile));
    EXPECT_NE(e.find("scans"), std::string::npos) << e;
}

TEST(Hostile, ChunksAndAttributesClaimingMoreThanTheFileAreRefused)
{
    TempDir dir;
    // A 44-byte PNG whose text chunk claims 2 GB (libpng would allocate it).
    Bytes png     = { 0x89, 'P',  'N',  'G',  '\r', '\n', 0x1a, '\n', 0,    0,    0,
                      13,   'I',  'H',  'D',  'R',  0,    0,    0,    1,    0,    0,
                      0,    1,    8,    0,    0,    0,    0,    0x3a, 0x7e, 0x9b, 0x55,
                      0x7f, 0xff, 0xff, 0xf0, 't',  'E',  'X',  't',  'a',  0,    'b' };
    std::string e = read_error(file_with(dir, "text.png", png));
    EXPECT_NE(e.find("claims"), std::string::npos) << e;
    // An EXR whose first attribute is a string claiming 2^31 - 1 bytes.
    std::string good = dir.file("good.exr");
    write_image(good, texkit_test::random_image(4, 4, 3));
    std::ifstream in(good, std::ios::binary);
    Bytes exr((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    Bytes attr = { 'z', 0, 's', 't', 'r', 'i', 'n', 'g', 0, 0xff, 0xff, 0xff, 0x7f, 'x' };
    exr.insert(exr.begin() + 8, attr.begin(), attr.end());
    e = read_error(file_with(dir, "attr.exr", exr));
    EXPECT_NE(e.find("claims 2147483647 bytes"), std::string::npos) << e;
}

TEST(Hostile, FilesOnlyOpenImageIOsNullReaderTakesAreRefused)
{
    TempDir dir;
    Bytes noise(500);
    for (std::size_t i = 0; i < noise.size(); ++i)
        noise[i] = uint8_t(i * 131 + 17);
    std::string e = read_error(file_with(dir, "noise.null", noise));
    EXPECT_NE(e, "");
}

TEST(Hostile, ExrPartsAreCountedBeforeOpenEXRReadsThem)
{
    // Version 2 with the multi-part flag, then 1100 one-attribute headers.
    Bytes exr = { 0x76, 0x2f, 0x31, 0x01, 2, 0x10, 0, 0 };
    for (int p = 0; p < 1100; ++p) {
        for (char c : std::string("a\0int\0", 6))
            exr.push_back(uint8_t(c));
        put32(exr, 4);
        put32(exr, uint32_t(p));
        exr.push_back(0); // end of this part's header
    }
    exr.push_back(0); // end of the list
    try {
        read_image_from_memory(exr, "parts.exr");
        FAIL() << "1100 parts were read";
    } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("parts"), std::string::npos) << e.what();
    }
}
