// The I/O layer's own EXR code, directly: the chunk layout and ZIP coder
// (exr_chunk.h) against an independent decoder (zlib), and the header scan
// (exr_header.h) on files texkit writes and on damaged headers.
#include <cstring>
#include <fstream>
#include <iterator>

#include <gtest/gtest.h>
#include <zlib.h>

#include "texkit/core/error.h"
#include "texkit/io/io.h"

#include "exr/exr_chunk.h"
#include "exr/exr_header.h"
#include "test_util.h"

using namespace texkit;
using namespace texkit::detail;
using texkit_test::TempDir;

namespace {

std::vector<unsigned char> file_bytes(const std::string& path)
{
    std::ifstream in(path, std::ios::binary);
    return { std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>() };
}

// OpenEXR's ZIP decoding, written out from the format's description: zlib
// inflate, undo the +128 neighbour differences, interleave the two halves.
std::vector<unsigned char> zip_decode(const std::vector<unsigned char>& enc, std::size_t n)
{
    if (enc.size() == n)
        return enc; // stored as packed
    std::vector<unsigned char> t(n), out(n);
    uLongf len = uLongf(n);
    EXPECT_EQ(uncompress(t.data(), &len, enc.data(), uLong(enc.size())), Z_OK);
    EXPECT_EQ(len, uLongf(n));
    for (std::size_t i = 1; i < n; ++i)
        t[i] = (unsigned char)(t[i - 1] + t[i] - 128);
    const std::size_t half = (n + 1) / 2;
    for (std::size_t i = 0; i < n; ++i)
        out[i] = i % 2 == 0 ? t[i / 2] : t[half + i / 2];
    return out;
}

} // namespace

TEST(ExrChunk, RowsAreLaidOutChannelByChannelInTheFilesOrder)
{
    // 2x2 pixels, 2 channels of 2-byte values: value = 16*row + 4*x + channel.
    std::vector<unsigned char> src;
    for (int y = 0; y < 2; ++y)
        for (int x = 0; x < 2; ++x)
            for (int c = 0; c < 2; ++c) {
                src.push_back((unsigned char)(16 * y + 4 * x + c));
                src.push_back(0xA0);
            }
    std::vector<unsigned char> dst(src.size());
    // The file stores channel 1 first.
    pack_chunk(src.data(), 8, 2, 2, 2, { 1, 0 }, dst.data());
    const unsigned char want[] = { 1,  0xA0, 5,  0xA0,
                                   0,  0xA0, 4,  0xA0, // row 0: ch1 x0 x1, ch0
                                   17, 0xA0, 21, 0xA0,
                                   16, 0xA0, 20, 0xA0 };
    ASSERT_EQ(dst.size(), sizeof want);
    EXPECT_EQ(0, std::memcmp(dst.data(), want, sizeof want));
}

TEST(ExrChunk, ZipChunksDecodeBackWithZlibAndNoiseIsStored)
{
    ZipEncoder zip(6);
    std::vector<unsigned char> smooth(4096), noise(4096), enc;
    for (std::size_t i = 0; i < smooth.size(); ++i)
        smooth[i] = (unsigned char)(i / 64);
    uint32_t s = 12345;
    for (auto& b : noise) {
        s = s * 1664525u + 1013904223u;
        b = (unsigned char)(s >> 24);
    }
    zip.encode(smooth.data(), smooth.size(), enc);
    EXPECT_LT(enc.size(), smooth.size() / 4);
    EXPECT_EQ(zip_decode(enc, smooth.size()), smooth);
    zip.encode(noise.data(), noise.size(), enc);
    EXPECT_EQ(enc, noise) << "a chunk that does not shrink is stored as packed";
}

TEST(ExrHeader, TheScanSeesWhatTexkitWrote)
{
    TempDir dir;
    Image img                           = texkit_test::random_image(37, 11, 3);
    img.metadata.strings["texkit:test"] = "hello header";
    write_image(dir.file("a.exr"), img, {});
    auto head = file_bytes(dir.file("a.exr"));
    int64_t w = 0, h = 0;
    bool channels = false;
    auto end      = scan_exr_header(head, [&](const ExrAttribute& a) {
        if (a.name == "dataWindow" && a.type == "box2i") {
            const unsigned char* v = head.data() + a.value_at;
            w                      = int64_t(exr_int32(v + 8)) - exr_int32(v) + 1;
            h                      = int64_t(exr_int32(v + 12)) - exr_int32(v + 4) + 1;
        }
        channels |= a.name == "channels" && a.type == "chlist";
        return true;
    });
    EXPECT_EQ(end, ExrScanEnd::header_end);
    EXPECT_EQ(w, 37);
    EXPECT_EQ(h, 11);
    EXPECT_TRUE(channels);
    std::size_t at = 0, size = 0;
    ASSERT_TRUE(find_string_attribute(head, "texkit:test", at, size));
    EXPECT_EQ(std::string(head.begin() + long(at), head.begin() + long(at + size)),
              "hello header");
    EXPECT_FALSE(find_string_attribute(head, "texkit:absent", at, size));
    EXPECT_NO_THROW(exr_precheck(head, head.size(), Limits {}, "a.exr"));
}

TEST(ExrHeader, ThePrecheckRefusesWhatOpenExrWouldAllocate)
{
    // magic, version 2, then attributes.
    auto header = [](bool multipart) {
        std::vector<unsigned char> h = { 0x76, 0x2f, 0x31, 0x01, 2, 0, 0, 0 };
        if (multipart)
            h[5] = 0x10;
        return h;
    };
    auto attr = [](std::vector<unsigned char>& h, const std::string& name,
                   const std::string& type, int32_t size, const std::vector<int32_t>& ints) {
        h.insert(h.end(), name.begin(), name.end());
        h.push_back(0);
        h.insert(h.end(), type.begin(), type.end());
        h.push_back(0);
        for (int k = 0; k < 4; ++k)
            h.push_back((unsigned char)(uint32_t(size) >> (8 * k)));
        for (int32_t v : ints)
            for (int k = 0; k < 4; ++k)
                h.push_back((unsigned char)(uint32_t(v) >> (8 * k)));
    };
    Limits lim;
    auto huge = header(false);
    attr(huge, "dataWindow", "box2i", 16, { 0, 0, 1 << 20, 9 });
    EXPECT_THROW(exr_precheck(huge, 1000, lim, "huge.exr"), Error);
    auto greedy = header(false);
    attr(greedy, "comments", "string", 1 << 30, {});
    EXPECT_THROW(exr_precheck(greedy, 1000, lim, "greedy.exr"), Error);
    auto fine = header(false);
    attr(fine, "dataWindow", "box2i", 16, { 0, 0, 99, 49 });
    fine.push_back(0);
    EXPECT_NO_THROW(exr_precheck(fine, 1000, lim, "fine.exr"));
    // 1100 empty-ish parts: each a name attribute, then the part's end.
    auto parts = header(true);
    for (int p = 0; p < 1100; ++p) {
        attr(parts, "name", "string", 1, {});
        parts.push_back('x');
        parts.push_back(0);
    }
    parts.push_back(0);
    EXPECT_THROW(exr_precheck(parts, parts.size(), lim, "parts.exr"), Error);
}
