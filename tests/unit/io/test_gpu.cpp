// GPU textures: the block encoders (libsquish, astcenc) decoded back, the
// KTX2 and DDS headers field by field, and DDS files read back by
// OpenImageIO's DDS reader against texkit's own decoder.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <fstream>
#include <iterator>

#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>
#include <squish.h>

#include "texkit/core/parallel.h"
#include "texkit/io/gpu.h"
#include "texkit/io/io.h"

#include "gpu/gpu_container.h"
#include "test_util.h"

using namespace texkit;
using texkit_test::TempDir;

namespace {

// Decodes a BC level to RGBA floats, w*h*4.
std::vector<float> decode_level(const GpuFormat& f, const std::vector<uint8_t>& blocks, int w,
                                int h)
{
    std::vector<float> out(std::size_t(w) * h * 4);
    const int bw = blocks_across(f, w), bh = blocks_down(f, h);
    float px[64];
    for (int by = 0; by < bh; ++by)
        for (int bx = 0; bx < bw; ++bx) {
            decode_bc_block(f, &blocks[std::size_t(by * bw + bx) * std::size_t(f.block_bytes)],
                            px);
            for (int y = 0; y < 4; ++y)
                for (int x = 0; x < 4; ++x) {
                    int X = 4 * bx + x, Y = 4 * by + y;
                    if (X < w && Y < h)
                        std::memcpy(&out[(std::size_t(Y) * w + X) * 4], &px[4 * (4 * y + x)],
                                    16);
                }
        }
    return out;
}

// PSNR of the decoded components against the stored texels.
template <class A, class B> double psnr(const A& a, const B& b, int components)
{
    double se     = 0;
    std::size_t n = 0;
    for (std::size_t i = 0; i < a.size(); i += 4)
        for (int k = 0; k < components; ++k, ++n)
            se += (a[i + std::size_t(k)] - b[i + std::size_t(k)])
                  * (a[i + std::size_t(k)] - b[i + std::size_t(k)]);
    return 10 * std::log10(double(n) / std::max(se, 1e-30));
}

// A smooth colour field with some grain, like a photo's texture.
Image photo_like(int w, int h)
{
    Image img = texkit_test::random_image(w, h, 4, 3);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            float* p = img.at(x, y);
            float u = float(x) / float(w), v = float(y) / float(h);
            p[0] = 0.5f + 0.4f * std::sin(6 * u) * std::cos(4 * v) + 0.04f * (p[0] - 0.5f);
            p[1] = 0.5f + 0.3f * std::cos(5 * u + 2 * v) + 0.04f * (p[1] - 0.5f);
            p[2] = 0.4f + 0.3f * u * v + 0.04f * (p[2] - 0.5f);
            p[3] = 0.2f + 0.6f * v;
        }
    return img;
}

std::vector<uint8_t> file_bytes(const std::string& path)
{
    std::ifstream f(path, std::ios::binary);
    return { std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>() };
}

uint32_t u32(const std::vector<uint8_t>& b, std::size_t at)
{
    return uint32_t(b[at]) | uint32_t(b[at + 1]) << 8 | uint32_t(b[at + 2]) << 16
           | uint32_t(b[at + 3]) << 24;
}
uint64_t u64(const std::vector<uint8_t>& b, std::size_t at)
{
    return u32(b, at) | uint64_t(u32(b, at + 4)) << 32;
}

} // namespace

TEST(GpuEncode, ConstantAndTwoColourBlocksComeBackExactly)
{
    // Colours exact in 5:6:5 and 8 bits: (255, 0, 255), (0, 255, 0), and
    // one-channel values 77/255, 200/255.
    for (const char* name : { "bc1", "bc3", "bc4", "bc5", "bc7" }) {
        const GpuFormat& f = gpu_format(name);
        for (GpuQuality q : { GpuQuality::fast, GpuQuality::normal, GpuQuality::best }) {
            Image img(8, 4, 4);
            for (int y = 0; y < 4; ++y)
                for (int x = 0; x < 8; ++x) {
                    float* p   = img.at(x, y);
                    bool other = x >= 4 && (x + y) % 2; // block 1: two colours
                    p[0]       = other ? 0.0f : 1.0f;
                    p[1]       = other ? 1.0f : (f.components <= 2 ? 77 / 255.0f : 0.0f);
                    p[2]       = other ? 0.0f : 1.0f;
                    p[3]       = other ? 200 / 255.0f : 77 / 255.0f;
                }
            const auto blocks = encode_gpu_level(img, f, q);
            ASSERT_EQ(blocks.size(), 2u * f.block_bytes);
            const auto back = decode_level(f, blocks, 8, 4);
            const auto want = gpu_texels(img, f);
            for (std::size_t i = 0; i < back.size(); ++i) {
                int k = int(i % 4);
                if (k >= f.components && !(k == 3 && f.components == 4))
                    continue;
                // BC7's ends share a p-bit across their channels, so a colour
                // with odd and even code values comes back within one.
                if (f.codec == GpuCodec::bc7)
                    ASSERT_NEAR(back[i], want[i], 1.0 / 255 + 1e-6)
                        << name << " texel " << i / 4 << " component " << k;
                else
                    ASSERT_EQ(back[i], want[i])
                        << name << " texel " << i / 4 << " component " << k;
            }
        }
    }
}

TEST(GpuEncode, PhotoLikeTexturesStayAbovePsnrFloors)
{
    const Image img = photo_like(128, 96);
    // Floors 3-5 dB under what the encoders give here at normal effort
    // (BC1 39.1, BC3 40.4, BC4 51.8, BC5 52.1, BC7 41.4 dB, the alpha
    // varying, so BC7 mode 6 alone): they catch a broken
    // gather, index order or alpha (an opaque BC1 with alpha under 0.5
    // once gave 9 dB).
    const std::pair<const char*, double> floors[] = {
        { "bc1", 36 }, { "bc3", 37 }, { "bc4", 47 }, { "bc5", 47 }, { "bc7", 38 }
    };
    for (auto [name, floor] : floors) {
        const GpuFormat& f = gpu_format(name);
        auto blocks        = encode_gpu_level(img, f, GpuQuality::normal);
        double p = psnr(decode_level(f, blocks, img.width, img.height), gpu_texels(img, f),
                        f.components);
        EXPECT_GT(p, floor) << name;
        // A better effort is never worse on the same texels.
        auto best = encode_gpu_level(img, f, GpuQuality::best);
        auto fast = encode_gpu_level(img, f, GpuQuality::fast);
        double pb = psnr(decode_level(f, best, img.width, img.height), gpu_texels(img, f),
                         f.components);
        double pf = psnr(decode_level(f, fast, img.width, img.height), gpu_texels(img, f),
                         f.components);
        EXPECT_GE(pb + 0.05, p) << name;
        EXPECT_GE(p + 0.05, pf) << name;
    }
    // texkit's BC1 at normal effort against libsquish's cluster fit (the
    // encoder texkit first used) on the same texels.
    const GpuFormat& bc1 = gpu_format("bc1");
    const auto texels    = gpu_texels(img, bc1);
    std::vector<uint8_t> squished(gpu_level_bytes(bc1, img.width, img.height));
    const int bw = blocks_across(bc1, img.width);
    for (int by = 0; by < blocks_down(bc1, img.height); ++by)
        for (int bx = 0; bx < bw; ++bx) {
            uint8_t rgba[64];
            for (int t = 0; t < 16; ++t)
                for (int k = 0; k < 4; ++k) {
                    float v =
                        texels[((std::size_t(4 * by + t / 4) * img.width) + 4 * bx + t % 4) * 4
                               + k];
                    rgba[4 * t + k] =
                        k == 3 ? 255 : uint8_t(std::lround(std::clamp(v, 0.0f, 1.0f) * 255));
                }
            squish::CompressMasked(rgba, 0xFFFF, &squished[std::size_t(by * bw + bx) * 8],
                                   squish::kDxt1 | squish::kColourClusterFit);
        }
    const double p_squish = psnr(decode_level(bc1, squished, img.width, img.height), texels, 3);
    const auto mine       = encode_gpu_level(img, bc1, GpuQuality::normal);
    const double p_mine   = psnr(decode_level(bc1, mine, img.width, img.height), texels, 3);
    // Here both give 39.13 dB; on OpenEXR's Kerner photo texkit's is 0.8 dB
    // better (README).
    EXPECT_GE(p_mine, p_squish - 0.1);
}

// BC1 as two common decoders decode it, from their rules: rgbcx (D3D10:
// ends by bit replication, thirds and half truncated) and OpenImageIO's
// bcdec (ends rounded, v * 255 / 31 or 63, thirds and half rounded).
// Squared error over a block's 16 texels (RGB code values 0 to 255).
double bc1_block_error(const uint8_t* b, const float* rgb, bool rounded)
{
    const int c[2] = { b[0] | b[1] << 8, b[2] | b[3] << 8 };
    int pal[4][3];
    for (int ch = 0; ch < 3; ++ch) {
        const int shift = ch == 0 ? 11 : ch == 1 ? 5 : 0, max = ch == 1 ? 63 : 31;
        int e[2];
        for (int i = 0; i < 2; ++i) {
            const int q = c[i] >> shift & max;
            e[i]        = rounded ? (q * 255 + max / 2) / max
                                  : (ch == 1 ? (q << 2 | q >> 4) : (q << 3 | q >> 2));
        }
        const int r = rounded ? 1 : 0;
        pal[0][ch] = e[0], pal[1][ch] = e[1];
        if (c[0] > c[1]) {
            pal[2][ch] = (2 * e[0] + e[1] + r) / 3;
            pal[3][ch] = (e[0] + 2 * e[1] + r) / 3;
        } else {
            pal[2][ch] = (e[0] + e[1] + r) / 2;
            pal[3][ch] = 0;
        }
    }
    const uint32_t idx =
        uint32_t(b[4]) | uint32_t(b[5]) << 8 | uint32_t(b[6]) << 16 | uint32_t(b[7]) << 24;
    double se = 0;
    for (int t = 0; t < 16; ++t)
        for (int ch = 0; ch < 3; ++ch) {
            const double d = pal[(idx >> (2 * t)) & 3][ch] - rgb[3 * t + ch];
            se += d * d;
        }
    return se;
}

TEST(GpuEncode, Bc1BestIsNoWorseUnderEitherDecoder)
{
    // --quality best judges every block by both decoders' errors and starts
    // from the normal encoding, so no block is worse than normal's on their
    // sum, and neither decoder sees a worse texture; it gains on both.
    const Image img      = photo_like(256, 192);
    const GpuFormat& bc1 = gpu_format("bc1");
    const auto texels    = gpu_texels(img, bc1);
    const auto best      = encode_gpu_level(img, bc1, GpuQuality::best);
    const auto normal    = encode_gpu_level(img, bc1, GpuQuality::normal);
    const int bw = blocks_across(bc1, img.width), bh = blocks_down(bc1, img.height);
    double se_best[2] = {}, se_normal[2] = {};
    int worse = 0, three = 0;
    for (int by = 0; by < bh; ++by)
        for (int bx = 0; bx < bw; ++bx) {
            float rgb[48];
            for (int t = 0; t < 16; ++t)
                for (int k = 0; k < 3; ++k)
                    rgb[3 * t + k] = std::nearbyint(
                        std::clamp(
                            texels[((std::size_t(4 * by + t / 4) * img.width) + 4 * bx + t % 4)
                                       * 4
                                   + k],
                            0.0f, 1.0f)
                        * 255.0f);
            const uint8_t* b = &best[std::size_t(by * bw + bx) * 8];
            const uint8_t* n = &normal[std::size_t(by * bw + bx) * 8];
            double sb = 0, sn = 0;
            for (int d = 0; d < 2; ++d) {
                const double eb = bc1_block_error(b, rgb, d == 1),
                             en = bc1_block_error(n, rgb, d == 1);
                se_best[d] += eb, se_normal[d] += en, sb += eb, sn += en;
            }
            worse += sb > sn + 1e-6;
            three += (b[0] | b[1] << 8) <= (b[2] | b[3] << 8);
            // Never the three-colour mode's black (transparent with alpha).
            if ((b[0] | b[1] << 8) <= (b[2] | b[3] << 8))
                for (int t = 0; t < 16; ++t)
                    EXPECT_NE((b[4 + t / 4] >> (2 * (t % 4))) & 3, 3) << bx << "," << by;
        }
    EXPECT_EQ(worse, 0);
    EXPECT_GT(three, 0) << "the three-colour mode is used where it fits";
    for (int d = 0; d < 2; ++d) {
        const double gain = 10 * std::log10(se_normal[d] / se_best[d]);
        EXPECT_GT(gain, 0.05) << (d ? "bcdec" : "rgbcx") << ": " << gain << " dB";
    }
    // Whole-image PSNR under texkit's own decoder too (what the tests use).
    EXPECT_GE(psnr(decode_level(bc1, best, img.width, img.height), texels, 3),
              psnr(decode_level(bc1, normal, img.width, img.height), texels, 3));
}

// Blocks that call for each of BC7's modes: a photo's smooth colour
// (modes 6, 1, 3), three flat or shaded regions (0, 2), colour with an
// alpha of its own (4, 5) and leaf edges, opaque against clear (7).
Image bc7_mode_mix(int w, int h)
{
    Image img      = photo_like(w, h);
    uint64_t state = 0x9E3779B97F4A7C15ull;
    auto next      = [&] {
        state ^= state << 13, state ^= state >> 7, state ^= state << 17;
        return float(state >> 40) / float(1 << 24);
    };
    for (int by = 0; by < h / 4; ++by)
        for (int bx = 0; bx < w / 4; ++bx) {
            const int kind = (bx + 3 * by) % 5;
            float colour[3][4];
            for (auto& c : colour)
                for (float& v : c)
                    v = next();
            for (int t = 0; t < 16; ++t) {
                const int x = t % 4, y = t / 4;
                float* p = img.at(4 * bx + x, 4 * by + y);
                if (kind == 0) // photo, opaque
                    p[3] = 1;
                if (kind == 1 || kind == 2) { // three regions, flat or shaded
                    const int r = x < 2 ? 0 : y < 2 ? 1 : 2;
                    for (int c = 0; c < 3; ++c)
                        p[c] = colour[r][c] + (kind == 2 ? 0.05f * float(x + y) : 0.0f);
                    p[3] = 1;
                }
                if (kind == 3) // alpha varying on its own
                    p[3] = 0.5f + 0.4f * std::sin(float(3 * x + y) + colour[0][3] * 6);
                if (kind == 4) { // a leaf's edge: opaque green against clear black
                    const bool leaf = x + y + int(colour[0][3] * 3) < 4;
                    p[0]            = leaf ? 0.1f + 0.1f * colour[1][0] : 0.0f;
                    p[1]            = leaf ? 0.5f + 0.2f * float(x) / 3 : 0.0f;
                    p[2]            = leaf ? 0.1f : 0.0f;
                    p[3]            = leaf ? 1.0f : 0.0f;
                }
            }
        }
    return img;
}

TEST(GpuEncode, Bc7BestServesEveryModeAndBeatsNormal)
{
    // --quality best tries all eight modes and keeps a block only where
    // texkit's decoder (checked against OpenImageIO's on random blocks of
    // every mode below) gives it back closer: a mode whose packing were
    // wrong would never win. Every mode must win somewhere here, and the
    // whole texture come back closer than at normal effort; normal, with
    // modes 5 and 7 beside mode 6 for blocks with alpha (7 wins here),
    // closer than fast's mode 6 alone (measured: RGBA 34.26, 33.59 and 33.04 dB).
    const Image img    = bc7_mode_mix(128, 80);
    const GpuFormat& f = gpu_format("bc7");
    auto modes_of      = [](const std::vector<uint8_t>& blocks) {
        std::array<int, 9> used {};
        for (std::size_t b = 0; b < blocks.size(); b += 16) {
            int mode = 0;
            while (mode < 8 && !(blocks[b] >> mode & 1))
                ++mode;
            ++used[std::size_t(mode)];
        }
        return used;
    };
    const auto fast   = encode_gpu_level(img, f, GpuQuality::fast);
    const auto normal = encode_gpu_level(img, f, GpuQuality::normal);
    const auto best   = encode_gpu_level(img, f, GpuQuality::best);
    const auto used   = modes_of(best);
    for (int mode = 0; mode < 8; ++mode)
        EXPECT_GT(used[std::size_t(mode)], 0) << "mode " << mode;
    EXPECT_EQ(used[8], 0);
    EXPECT_GT(modes_of(normal)[7], 0);
    const auto texels = gpu_texels(img, f);
    auto rgba_psnr    = [&](const std::vector<uint8_t>& blocks) {
        return psnr(decode_level(f, blocks, img.width, img.height), texels, 4);
    };
    const double pf = rgba_psnr(fast), pn = rgba_psnr(normal), pb = rgba_psnr(best);
    EXPECT_GT(pb, pn + 0.4);
    EXPECT_GT(pn, pf + 0.3);
}

TEST(GpuEncode, OpaqueBc7KeepsAlphaAtOneExactly)
{
    // Mode 6 shares a p-bit between an end's colour and alpha: an opaque
    // block must keep both p-bits 1 (alpha 254 | 1), whatever its colours
    // gain from 0 (texkit once wrote alpha 254/255 into opaque photos).
    Image img = photo_like(64, 48);
    for (int i = 0; i < 64 * 48; ++i)
        img.pixels[std::size_t(4 * i + 3)] = 1.0f;
    for (const char* name : { "bc7", "bc7-srgb" })
        for (GpuQuality q : { GpuQuality::fast, GpuQuality::normal, GpuQuality::best }) {
            const GpuFormat& f = gpu_format(name);
            const auto px      = decode_level(f, encode_gpu_level(img, f, q), 64, 48);
            for (int i = 0; i < 64 * 48; ++i)
                ASSERT_EQ(px[std::size_t(4 * i + 3)], 1.0f) << name << " texel " << i;
        }
}

TEST(GpuEncode, SameBytesForAnyThreadCount)
{
    const Image img = photo_like(70, 45); // partial blocks on both edges
    for (const char* name :
         { "bc1-srgb", "bc3", "bc5", "astc-6x6", "astc-5x4-hdr", "rgb9e5" }) {
        set_threads(1);
        auto one = encode_gpu_level(img, gpu_format(name), GpuQuality::fast);
        set_threads(2);
        auto two = encode_gpu_level(img, gpu_format(name), GpuQuality::fast);
        set_threads(0);
        EXPECT_EQ(one, two) << name;
    }
}

TEST(GpuEncode, DefaultsFollowWhatTheImageHolds)
{
    WriteOptions o;
    Image colour = photo_like(8, 8);
    for (float* p = colour.pixels.data(); p < colour.pixels.data() + colour.pixels.size();
         p += 4)
        p[3] = 1.0f;
    colour.source_format = DataFormat::uint8;
    std::string why;
    EXPECT_EQ(choose_gpu_format(colour, o, &why).name, "bc7-srgb");
    EXPECT_NE(why.find("bc1-srgb is half the size"), std::string::npos);
    colour.pixels[3] = 0.5f; // some alpha
    EXPECT_EQ(choose_gpu_format(colour, o, &why).name, "bc7-srgb");
    EXPECT_NE(why.find("with alpha"), std::string::npos);
    colour.source_format = DataFormat::half; // HDR with alpha: half floats
    EXPECT_EQ(choose_gpu_format(colour, o).name, "rgba16f");
    colour.pixels[3] = 1.0f; // HDR, opaque: BC6H, signed if a value is negative
    EXPECT_EQ(choose_gpu_format(colour, o).name, "bc6h");
    colour.pixels[0] = -0.25f;
    EXPECT_EQ(choose_gpu_format(colour, o).name, "bc6h-signed");
    Image height(8, 8, 1);
    height.colorspace = "data";
    EXPECT_EQ(choose_gpu_format(height, o).name, "bc4");
    height.pixels[5] = 3.0f; // outside [0, 1]
    EXPECT_EQ(choose_gpu_format(height, o).name, "r16f");
    Image normals(8, 8, 3);
    normals.colorspace = "data";
    o.normal_map       = true;
    EXPECT_EQ(choose_gpu_format(normals, o, &why).name, "bc5");
    EXPECT_NE(why.find("normal map"), std::string::npos);
    // Asked formats that cannot hold what the image is: usage errors.
    o.gpu_format = "rgba16f";
    EXPECT_THROW(choose_gpu_format(normals, o), Error);
    o.gpu_format = "bc1-srgb";
    EXPECT_THROW(choose_gpu_format(normals, o), Error);
    o.normal_map = false;
    EXPECT_THROW(choose_gpu_format(height, o), Error); // sRGB data
}

TEST(GpuEncode, Bc6hFollowsTheSpecificationsSteps)
{
    // Mode 11 with every end 512: unquantised ((512 << 16) + 0x8000) >> 10
    // = 32800, finished (32800 * 31) >> 6 = 15887 = half 0x3E0F.
    uint8_t block[16] = {};
    int at            = 0;
    auto put          = [&](uint32_t v, int bits) {
        for (int b = 0; b < bits; ++b, ++at)
            if (v >> b & 1)
                block[at >> 3] |= uint8_t(1 << (at & 7));
    };
    put(0x03, 5);
    for (int k = 0; k < 6; ++k)
        put(512, 10);
    float px[64];
    decode_bc_block(gpu_format("bc6h"), block, px);
    for (int t = 0; t < 16; ++t)
        ASSERT_EQ(px[4 * t], half_to_float(0x3E0F));
    // Encoded: HDR constants come back within BC6H's step (2^-5 relative),
    // signed ones keep their sign, unsigned ones lose it.
    for (float v : { 0.001f, 0.5f, 3.0f, 100.0f, 30000.0f }) {
        Image img(4, 4, 3);
        for (std::size_t i = 0; i < img.pixels.size(); ++i)
            img.pixels[i] = i % 3 == 1 ? -v : v;
        const auto u =
            decode_level(gpu_format("bc6h"),
                         encode_gpu_level(img, gpu_format("bc6h"), GpuQuality::normal), 4, 4);
        const auto s =
            decode_level(gpu_format("bc6h-signed"),
                         encode_gpu_level(img, gpu_format("bc6h-signed"), GpuQuality::normal),
                         4, 4);
        for (int t = 0; t < 16; ++t) {
            EXPECT_NEAR(u[4 * t], v, v / 32) << v;
            EXPECT_EQ(u[4 * t + 1], 0.0f) << v;
            EXPECT_NEAR(s[4 * t], v, v / 32) << v;
            EXPECT_NEAR(s[4 * t + 1], -v, v / 32) << v;
        }
    }
}

TEST(GpuEncode, Bc6hTwoRegionsWhereOneLineCannotHoldTheBlock)
{
    // Three HDR colours of different hue, no two on a line with the third:
    // one colour on one side of a partition shape of BC6H's (the diagonal
    // 0xFEC8, shape 6 of BC7's list too), the other two alternating on the
    // other. One line (mode 11) cannot hold them; two regions hold each at
    // the ends' precision (within 2^-5 relative).
    const std::array<float, 3> colours[][3] = {
        { { 1.0f, 0.8f, 0.6f }, { 0.85f, 0.95f, 0.7f }, { 0.9f, 0.7f, 0.75f } },
        { { 40.0f, 32.0f, 30.0f }, { 34.0f, 38.0f, 28.0f }, { 36.0f, 30.0f, 38.0f } },
        { { 0.02f, 0.016f, 0.012f }, { 0.017f, 0.019f, 0.014f }, { 0.018f, 0.014f, 0.015f } },
    };
    for (bool is_signed : { false, true }) {
        const GpuFormat& f = gpu_format(is_signed ? "bc6h-signed" : "bc6h");
        for (const auto& abc : colours) {
            Image img(4, 4, 3);
            for (int i = 0; i < 16; ++i)
                for (int c = 0; c < 3; ++c)
                    img.pixels[std::size_t(3 * i + c)] =
                        abc[0xFEC8 >> i & 1 ? 1 + i % 2 : 0][std::size_t(c)]
                        * (is_signed && c == 1 ? -1.0f : 1.0f);
            const auto blocks = encode_gpu_level(img, f, GpuQuality::normal);
            EXPECT_NE(blocks[0] & 0x1F, 0x03) << f.name << ": mode 11 (one region) was kept";
            const auto px = decode_level(f, blocks, 4, 4);
            for (int i = 0; i < 16; ++i)
                for (int c = 0; c < 3; ++c) {
                    const float want = img.pixels[std::size_t(3 * i + c)];
                    EXPECT_NEAR(px[std::size_t(4 * i + c)], want, std::abs(want) / 32)
                        << f.name << " " << abc[0][0] << " texel " << i << " channel " << c;
                }
        }
    }
}

TEST(GpuEncode, Bc6hSignedBlocksThatMixSignsStayWithinTheirRange)
{
    // An HDR texture with photographic range (0.01 to 50), less 0.5: most
    // blocks mix signs. BC6H interpolates signed ends as integers, so a
    // mixed block's palette steps through octaves of both signs; an
    // encoder that fits there alone kept -0.002 against +0.002 and gave
    // back -226 for -0.38 (15.6 times a block's largest magnitude on this
    // texture). Held: no texel off by more than its block's largest
    // magnitude (0.64 now), and the mixed blocks' error against that
    // magnitude at least 18 dB on average (21.1 now; 8.1 before).
    const int w = 64, h = 64;
    Image img(w, h, 3);
    uint32_t state = 7;
    auto rnd       = [&] {
        state = state * 1103515245u + 12345u;
        return float(state >> 8) / float(1 << 24);
    };
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const float base = 3 * std::sin(0.3f * float(x)) * std::cos(0.23f * float(y))
                               + 1.5f * (rnd() - 0.5f);
            for (int c = 0; c < 3; ++c)
                img.at(x, y)[c] =
                    std::exp(base + 0.6f * (rnd() - 0.5f) + 0.2f * float(c)) - 0.5f;
        }
    const GpuFormat& f = gpu_format("bc6h-signed");
    const std::vector<float> px =
        decode_level(f, encode_gpu_level(img, f, GpuQuality::normal), w, h);
    double rel_sum = 0, worst = 0;
    int mixed = 0;
    for (int by = 0; by < h; by += 4)
        for (int bx = 0; bx < w; bx += 4) {
            bool pos = false, neg = false;
            double peak = 0, se = 0, off = 0;
            for (int y = by; y < by + 4; ++y)
                for (int x = bx; x < bx + 4; ++x)
                    for (int c = 0; c < 3; ++c) {
                        const double v = img.at(x, y)[c],
                                     d = px[(std::size_t(y) * w + x) * 4 + c] - v;
                        pos |= v > 0, neg |= v < 0;
                        peak = std::max(peak, std::abs(v));
                        se += d * d, off = std::max(off, std::abs(d));
                    }
            if (!(pos && neg))
                continue;
            ++mixed;
            rel_sum += se / 48 / (peak * peak);
            worst = std::max(worst, off / peak);
        }
    ASSERT_GT(mixed, 100);
    EXPECT_LE(worst, 1.0) << "a texel off by this many times its block's largest magnitude";
    EXPECT_GE(-10 * std::log10(rel_sum / mixed), 18.0) << mixed << " mixed-sign blocks";
}

TEST(Dds, OpenImageIODecodesRandomBc6hBlocksOfEveryModeAsTexkitDoes)
{
    // Random bits under each of BC6H's fourteen mode headers: OpenImageIO's
    // decoder (bcdec) and texkit's read every end, delta, partition and
    // index the same way, to the bit (signed and unsigned).
    const uint8_t headers[14] = { 0x00, 0x01, 0x02, 0x06, 0x0A, 0x0E, 0x12,
                                  0x16, 0x1A, 0x1E, 0x03, 0x07, 0x0B, 0x0F };
    TempDir dir;
    uint64_t state = 0x9E3779B97F4A7C15ull;
    for (const char* name : { "bc6h", "bc6h-signed" }) {
        const GpuFormat& f = gpu_format(name);
        detail::GpuTexture t;
        t.format = &f;
        t.width = 4 * 16, t.height = 4 * 14; // 16 blocks of each mode
        std::vector<uint8_t> blocks(std::size_t(16 * 14) * 16);
        for (int b = 0; b < 16 * 14; ++b) {
            uint8_t* block = &blocks[std::size_t(b) * 16];
            for (int k = 0; k < 16; ++k) {
                state ^= state << 13, state ^= state >> 7, state ^= state << 17;
                block[k] = uint8_t(state >> 24);
            }
            const uint8_t mode = headers[b / 16];
            block[0]           = uint8_t((block[0] & (mode < 2 ? 0xFC : 0xE0)) | mode);
        }
        t.levels               = { { blocks } };
        const std::string path = dir.file(std::string(name) + ".dds");
        const auto bytes       = detail::dds_bytes(t);
        std::ofstream(path, std::ios::binary)
            .write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
        auto in = OIIO::ImageInput::open(path);
        ASSERT_TRUE(in) << name << ": " << OIIO::geterror();
        std::vector<float> oiio(std::size_t(t.width) * t.height * 3);
        ASSERT_EQ(in->spec().nchannels, 3);
        ASSERT_TRUE(in->read_image(0, 0, 0, 3, OIIO::TypeDesc::FLOAT, oiio.data()));
        const auto mine = decode_level(f, blocks, t.width, t.height);
        for (std::size_t i = 0; i < mine.size() / 4; ++i)
            for (std::size_t c = 0; c < 3; ++c)
                ASSERT_EQ(oiio[3 * i + c], mine[4 * i + c])
                    << name << " mode " << (i / std::size_t(t.width) / 4 + 1) << " texel " << i
                    << " channel " << c;
    }
}

TEST(Dds, OpenImageIODecodesRandomBc7BlocksOfEveryModeAsTexkitDoes)
{
    // Random bits under each of BC7's eight mode prefixes (rotations, index
    // selection, p-bits, two and three subsets): OpenImageIO's decoder
    // (bcdec) and texkit's give the same texels, to the code value.
    TempDir dir;
    uint64_t state     = 0x2545F4914F6CDD1Dull;
    const GpuFormat& f = gpu_format("bc7");
    detail::GpuTexture t;
    t.format = &f;
    t.width = 4 * 32, t.height = 4 * 8; // 32 blocks of each mode
    std::vector<uint8_t> blocks(std::size_t(32 * 8) * 16);
    for (int b = 0; b < 32 * 8; ++b) {
        uint8_t* block = &blocks[std::size_t(b) * 16];
        for (int k = 0; k < 16; ++k) {
            state ^= state << 13, state ^= state >> 7, state ^= state << 17;
            block[k] = uint8_t(state >> 24);
        }
        const int mode = b / 32;
        block[0]       = uint8_t(((block[0] << (mode + 1)) | (1 << mode)) & 0xFF);
    }
    t.levels               = { { blocks } };
    const std::string path = dir.file("bc7.dds");
    const auto bytes       = detail::dds_bytes(t);
    std::ofstream(path, std::ios::binary)
        .write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
    auto in = OIIO::ImageInput::open(path);
    ASSERT_TRUE(in) << OIIO::geterror();
    std::vector<uint8_t> oiio(std::size_t(t.width) * t.height * 4);
    ASSERT_EQ(in->spec().nchannels, 4);
    ASSERT_TRUE(in->read_image(0, 0, 0, 4, OIIO::TypeDesc::UINT8, oiio.data()));
    const auto mine = decode_level(f, blocks, t.width, t.height);
    for (std::size_t i = 0; i < mine.size(); ++i)
        ASSERT_EQ(int(oiio[i]), int(std::lround(mine[i] * 255.0f)))
            << "mode " << (i / 4 / std::size_t(t.width) / 4) << " texel " << i / 4
            << " channel " << i % 4;
    // And texkit's own DDS reader gives the same texels.
    ReadOptions ro;
    ro.data         = true;
    const Image img = read_image(path, ro);
    ASSERT_EQ(img.channels, 4);
    for (std::size_t i = 0; i < mine.size(); ++i)
        ASSERT_EQ(img.pixels[i], mine[i]) << "texel " << i / 4;
}

TEST(Ktx2, HeaderLevelIndexAndDfdFieldByField)
{
    // 13x7 BC1 with four levels (13x7, 6x3, 3x1, 1x1): 4x2, 2x1, 1x1, 1x1 blocks.
    detail::GpuTexture t;
    t.format            = &gpu_format("bc1");
    t.width             = 13;
    t.height            = 7;
    t.faces             = 1;
    const int blocks[4] = { 8, 2, 1, 1 };
    for (int l = 0; l < 4; ++l)
        t.levels.push_back(
            { std::vector<uint8_t>(std::size_t(blocks[l]) * 8, uint8_t(l + 1)) });
    t.keys               = { { "KTXwriter", "texkit" }, { "KTXorientation", "rd" } };
    const auto b         = detail::ktx2_bytes(t);
    const uint8_t id[12] = { 0xAB, 'K', 'T', 'X', ' ', '2', '0', 0xBB, '\r', '\n', 0x1A, '\n' };
    ASSERT_EQ(std::memcmp(b.data(), id, 12), 0);
    EXPECT_EQ(u32(b, 12), 131u); // VK_FORMAT_BC1_RGB_UNORM_BLOCK
    EXPECT_EQ(u32(b, 16), 1u);   // typeSize
    EXPECT_EQ(u32(b, 20), 13u);
    EXPECT_EQ(u32(b, 24), 7u);
    EXPECT_EQ(u32(b, 28), 0u); // depth
    EXPECT_EQ(u32(b, 32), 0u); // layers
    EXPECT_EQ(u32(b, 36), 1u); // faces
    EXPECT_EQ(u32(b, 40), 4u); // levels
    EXPECT_EQ(u32(b, 44), 0u); // supercompression
    // The index: the DFD right after the level index (80 + 4 * 24).
    EXPECT_EQ(u32(b, 48), 176u);
    EXPECT_EQ(u32(b, 52), 44u); // dfdByteLength: 4 + 24 + 16
    // Key/values sorted by key, each padded to 4 bytes.
    EXPECT_EQ(u32(b, 56), 220u);
    // "KTXorientation\0rd\0" (18 bytes) and "KTXwriter\0texkit\0" (17), each
    // after its 4-byte length and padded to 24.
    EXPECT_EQ(u32(b, 60), 48u);
    EXPECT_EQ(std::string(reinterpret_cast<const char*>(&b[224])), "KTXorientation");
    EXPECT_EQ(u64(b, 64), 0u); // no supercompression global data
    EXPECT_EQ(u64(b, 72), 0u);
    // The DFD of BC1 as the Khronos Data Format Specification gives it.
    const uint32_t dfd[11] = {
        44, 0, 2 | 40u << 16, 128 | 1u << 8 | 1u << 16, 3 | 3u << 8, 8, 0, 63u << 16,
        0,  0, 0xFFFFFFFFu
    };
    for (int i = 0; i < 11; ++i)
        EXPECT_EQ(u32(b, 176 + 4 * std::size_t(i)), dfd[i]) << "DFD word " << i;
    // Levels: smallest first in the file, each 8-aligned, level 0 last.
    uint64_t end = 268;
    for (int l = 3; l >= 0; --l) {
        uint64_t off = u64(b, 80 + 24 * std::size_t(l)), len = u64(b, 88 + 24 * std::size_t(l));
        EXPECT_EQ(off % 8, 0u);
        EXPECT_GE(off, end);
        EXPECT_EQ(len, uint64_t(blocks[l]) * 8);
        EXPECT_EQ(u64(b, 96 + 24 * std::size_t(l)), len);
        EXPECT_EQ(b[off], l + 1);
        end = off + len;
    }
    EXPECT_EQ(end, b.size());
}

TEST(Ktx2, DfdOfUncompressedAndSharedExponentFormats)
{
    // R8G8B8A8_SRGB: four 8-bit samples, alpha (15) marked linear.
    auto d = detail::ktx2_dfd(gpu_format("rgba8-srgb"));
    ASSERT_EQ(d.size(), 1 + 6 + 16u);
    EXPECT_EQ(d[0], 92u);
    EXPECT_EQ(d[3], 1 | 1u << 8 | 2u << 16); // RGBSDA, BT.709, sRGB
    EXPECT_EQ(d[5], 4u);
    for (uint32_t c = 0; c < 4; ++c) {
        EXPECT_EQ(d[7 + 4 * c], (8 * c) | 7u << 16 | (c == 3 ? 0x1Fu : c) << 24);
        EXPECT_EQ(d[9 + 4 * c], 0u);
        EXPECT_EQ(d[10 + 4 * c], 255u);
    }
    // R16G16B16A16_SFLOAT: float and signed, -1.0 .. 1.0.
    d = detail::ktx2_dfd(gpu_format("rgba16f"));
    EXPECT_EQ(d[3] >> 16 & 0xFF, 1u); // linear
    EXPECT_EQ(d[7], 15u << 16 | 0xC0u << 24);
    EXPECT_EQ(d[9], 0xBF800000u);
    EXPECT_EQ(d[10], 0x3F800000u);
    // E5B9G9R9: six samples, exponents at bit 27 with bounds 15 .. 31.
    d = detail::ktx2_dfd(gpu_format("rgb9e5"));
    ASSERT_EQ(d.size(), 1 + 6 + 24u);
    EXPECT_EQ(d[7], 0 | 8u << 16);
    EXPECT_EQ(d[10], 8448u);
    EXPECT_EQ(d[11], 27 | 4u << 16 | 0x20u << 24);
    EXPECT_EQ(d[13], 15u);
    EXPECT_EQ(d[14], 31u);
    // ASTC 6x6: one 128-bit sample, block 6x6, 16 bytes.
    d = detail::ktx2_dfd(gpu_format("astc-6x6-srgb"));
    EXPECT_EQ(d[3], 162 | 1u << 8 | 2u << 16);
    EXPECT_EQ(d[4], 5 | 5u << 8);
    EXPECT_EQ(d[5], 16u);
    EXPECT_EQ(d[7], 127u << 16);
}

TEST(Dds, HeadersLegacyWhereTheyCanAndDx10Otherwise)
{
    detail::GpuTexture t;
    t.format = &gpu_format("bc1");
    t.width  = 8;
    t.height = 8;
    t.levels = { { std::vector<uint8_t>(32, 1) },
                 { std::vector<uint8_t>(8, 2) },
                 { std::vector<uint8_t>(8, 3) },
                 { std::vector<uint8_t>(8, 4) } };
    auto b   = detail::dds_bytes(t);
    EXPECT_EQ(u32(b, 0), 0x20534444u); // "DDS "
    EXPECT_EQ(u32(b, 4), 124u);
    EXPECT_EQ(u32(b, 8), 0x1u | 0x2 | 0x4 | 0x1000 | 0x20000 | 0x80000);
    EXPECT_EQ(u32(b, 12), 8u);
    EXPECT_EQ(u32(b, 16), 8u);
    EXPECT_EQ(u32(b, 20), 32u); // level 0's bytes
    EXPECT_EQ(u32(b, 28), 4u);  // MIP levels
    EXPECT_EQ(u32(b, 76), 32u);
    EXPECT_EQ(u32(b, 80), 0x4u);
    EXPECT_EQ(u32(b, 84), 0x31545844u); // "DXT1"
    EXPECT_EQ(u32(b, 108), 0x1000u | 0x8 | 0x400000);
    EXPECT_EQ(b.size(), 128u + 32 + 3 * 8);
    EXPECT_EQ(b[128 + 32], 2);
    // sRGB BC1 needs the DX10 header; a cube map lists its six faces.
    t.format = &gpu_format("bc1-srgb");
    t.faces  = 6;
    for (auto& level : t.levels)
        level.resize(6, level[0]);
    b = detail::dds_bytes(t);
    EXPECT_EQ(u32(b, 84), 0x30315844u); // "DX10"
    EXPECT_EQ(u32(b, 112), 0x200u | 0xFC00u);
    EXPECT_EQ(u32(b, 128), 72u); // DXGI_FORMAT_BC1_UNORM_SRGB
    EXPECT_EQ(u32(b, 132), 3u);  // TEXTURE2D
    EXPECT_EQ(u32(b, 136), 4u);  // TEXTURECUBE
    EXPECT_EQ(u32(b, 140), 1u);
    EXPECT_EQ(b.size(), 148u + 6 * (32 + 3 * 8));
    // Face 1 starts after face 0's whole chain.
    EXPECT_EQ(b[148 + 32 + 3 * 8], 1);
    t.format = &gpu_format("astc-4x4");
    EXPECT_THROW(detail::dds_bytes(t), Error);
}

TEST(Dds, OpenImageIOReadsEveryLevelAsTexkitDecodesIt)
{
    TempDir dir;
    const Image img = photo_like(40, 24);
    for (const char* name : { "bc1", "bc3", "bc4", "bc5", "bc6h", "bc7", "rgba8", "r8" }) {
        const GpuFormat& f = gpu_format(name);
        std::vector<std::vector<Image>> levels;
        for (auto s :
             { std::pair { 40, 24 }, { 20, 12 }, { 10, 6 }, { 5, 3 }, { 2, 1 }, { 1, 1 } }) {
            Image l = photo_like(s.first, s.second);
            levels.push_back({ l });
        }
        const std::string path = dir.file(std::string(name) + ".dds");
        WriteOptions o;
        o.gpu_format = name;
        write_gpu_texture(path, levels, o);
        auto in = OIIO::ImageInput::open(path);
        ASSERT_TRUE(in) << name << ": " << OIIO::geterror();
        for (std::size_t l = 0; l < levels.size(); ++l) {
            ASSERT_TRUE(in->seek_subimage(0, int(l))) << name << " level " << l;
            const OIIO::ImageSpec& spec = in->spec();
            const Image& src            = levels[l][0];
            ASSERT_EQ(spec.width, src.width);
            ASSERT_EQ(spec.height, src.height);
            std::vector<float> oiio(std::size_t(spec.width) * spec.height * spec.nchannels);
            ASSERT_TRUE(in->read_image(0, int(l), 0, spec.nchannels, OIIO::TypeDesc::FLOAT,
                                       oiio.data()));
            // texkit's view of the same file's blocks. OpenImageIO 2.4
            // decodes BC1-BC3 with its own copy of squish, whose
            // interpolated colours differ from the exact thirds by up to
            // 1.33 code values (the D3D specification allows that).
            auto blocks = encode_gpu_level(src, f, GpuQuality::normal);
            std::vector<float> mine(std::size_t(src.width) * src.height * 4);
            if (f.codec == GpuCodec::raw)
                unpack_texels(f, blocks.data(), mine.size() / 4, mine.data());
            else
                mine = decode_level(f, blocks, src.width, src.height);
            const int comps = f.components == 4 ? 4 : f.components;
            for (std::size_t i = 0; i < mine.size() / 4; ++i)
                for (int k = 0; k < comps && k < spec.nchannels; ++k)
                    ASSERT_NEAR(oiio[i * std::size_t(spec.nchannels) + std::size_t(k)],
                                mine[4 * i + std::size_t(k)], 2.0 / 255 + 1e-6)
                        << name << " level " << l << " texel " << i << " component " << k;
        }
    }
}
