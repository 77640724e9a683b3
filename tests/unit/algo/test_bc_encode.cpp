// The block encoders of bc_encode.h, block by block, in the algorithm
// binary (no files): what each block comes back as through texkit's own
// decoders (gpu_format.h's, checked against the specifications there and
// against OpenImageIO's in the I/O tests).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "texkit/algo/gpu/bc_encode.h"
#include "texkit/algo/gpu/gpu_format.h"

using namespace texkit;

namespace {

// Efforts as --quality names them (gpu.cpp): fast, normal, best.
constexpr int efforts[] = { 1, 4, 8 };

// A block like a photo's: a gradient in each channel and some grain; every
// other block also an edge to a second colour (where a partitioned mode or
// a cluster fit earns its cost); with `alpha`, a coverage edge. Code
// values 0 to 255, RGBA.
std::vector<float> photo_block(std::mt19937& rng, bool alpha, bool edge)
{
    std::uniform_real_distribution<float> u(0, 1);
    std::normal_distribution<float> grain(0, 1.5);
    float base[4], other[4], dx[4], dy[4];
    for (int c = 0; c < 4; ++c) {
        base[c] = 40 + 170 * u(rng), dx[c] = 16 * (u(rng) - 0.5f), dy[c] = 16 * (u(rng) - 0.5f);
        other[c] = std::clamp(base[c] + 160 * (u(rng) - 0.5f), 0.0f, 255.0f);
    }
    const float cut = u(rng) * 3, slope = u(rng) - 0.5f;
    const float cut2 = u(rng) * 3, slope2 = u(rng) - 0.5f;
    std::vector<float> px(64);
    for (int y = 0; y < 4; ++y)
        for (int x = 0; x < 4; ++x)
            for (int c = 0; c < 4; ++c) {
                const bool beyond = edge && x + slope * y > cut;
                float v = (beyond ? other[c] : base[c]) + dx[c] * x + dy[c] * y + grain(rng);
                if (c == 3)
                    v = !alpha ? 255.0f : (y + slope2 * x > cut2 ? 255.0f : 30 + 10 * u(rng));
                px[std::size_t(4 * (4 * y + x) + c)] = std::clamp(std::round(v), 0.0f, 255.0f);
            }
    return px;
}

float bc7_error(const std::vector<float>& px, const uint8_t block[16])
{
    uint8_t back[64];
    EXPECT_TRUE(decode_bc7_block(block, back));
    float e = 0;
    for (int i = 0; i < 64; ++i)
        e += (px[std::size_t(i)] - back[i]) * (px[std::size_t(i)] - back[i]);
    return e;
}

} // namespace

TEST(Bc7Block, ConstantBlocksComeBackWithinTheSharedPBit)
{
    // Any RGBA constant, at every effort: within one code value (the ends
    // share a p-bit across channels), opaque alpha exactly 255.
    std::mt19937 rng(7);
    std::uniform_int_distribution<int> code(0, 255);
    for (int k = 0; k < 200; ++k) {
        const float c[4] = { float(code(rng)), float(code(rng)), float(code(rng)),
                             k % 2 ? 255.0f : float(code(rng)) };
        std::vector<float> px(64);
        for (int i = 0; i < 64; ++i)
            px[std::size_t(i)] = c[i % 4];
        for (int effort : efforts) {
            uint8_t block[16], back[64];
            encode_bc7_block(px.data(), effort, block);
            ASSERT_TRUE(decode_bc7_block(block, back));
            for (int i = 0; i < 64; ++i) {
                ASSERT_LE(std::abs(back[i] - c[i % 4]), 1.0f)
                    << "colour " << c[0] << "," << c[1] << "," << c[2] << "," << c[3]
                    << " effort " << effort << " component " << i % 4;
                if (i % 4 == 3 && c[3] == 255)
                    ASSERT_EQ(back[i], 255) << "opaque alpha, effort " << effort;
            }
        }
    }
}

TEST(Bc7Block, MoreEffortIsCloserOverManyBlocks)
{
    // Over 300 photo-like blocks, opaque and with alpha edges: the summed
    // squared error falls with the effort (best at least 3% below normal),
    // and no block at any effort is further than a flat mean colour would
    // be (every mode's first try is at least a line through the texels).
    for (bool alpha : { false, true }) {
        std::mt19937 rng(alpha ? 11 : 5);
        double total[3] = {};
        for (int k = 0; k < 300; ++k) {
            const std::vector<float> px = photo_block(rng, alpha, k % 2 == 1);
            double mean[4] = {}, flat = 0;
            for (int i = 0; i < 64; ++i)
                mean[i % 4] += px[std::size_t(i)] / 16;
            for (int i = 0; i < 64; ++i)
                flat += (px[std::size_t(i)] - std::round(mean[i % 4]))
                        * (px[std::size_t(i)] - std::round(mean[i % 4]));
            for (int e = 0; e < 3; ++e) {
                uint8_t block[16];
                encode_bc7_block(px.data(), efforts[e], block);
                const float err = bc7_error(px, block);
                total[e] += err;
                ASSERT_LE(err, flat + 64) << "block " << k << " effort " << efforts[e];
            }
        }
        // (Measured: opaque 92410, 90210, 74849; alpha 2882015, 293862,
        // 274477.)
        EXPECT_LT(total[1], total[0]) << (alpha ? "alpha" : "opaque") << ": normal vs fast";
        EXPECT_LT(total[2], 0.97 * total[1])
            << (alpha ? "alpha" : "opaque") << ": best vs normal";
    }
}

TEST(Bc1Block, ConstantColoursComeBackWithinTheirSingleColourTables)
{
    // Every 8-bit grey and 300 random colours: the 5:6:5 pair chosen for
    // each value decodes (texkit's decoder: thirds rounded) within two
    // code values in red and blue (5 bits) and one in green (6 bits).
    const GpuFormat& bc1 = gpu_format("bc1");
    std::mt19937 rng(3);
    std::uniform_int_distribution<int> code(0, 255);
    for (int k = 0; k < 256 + 300; ++k) {
        const float c[3] = { float(k < 256 ? k : code(rng)), float(k < 256 ? k : code(rng)),
                             float(k < 256 ? k : code(rng)) };
        float px[48];
        for (int i = 0; i < 48; ++i)
            px[i] = c[i % 3];
        for (int effort : efforts) {
            uint8_t block[8];
            encode_bc1_block(px, effort, block);
            float back[64];
            decode_bc_block(bc1, block, back);
            for (int t = 0; t < 16; ++t)
                for (int ch = 0; ch < 3; ++ch)
                    ASSERT_LE(std::abs(back[4 * t + ch] * 255 - c[ch]), ch == 1 ? 1.0f : 2.0f)
                        << "colour " << c[0] << "," << c[1] << "," << c[2] << " channel " << ch;
        }
    }
}

TEST(Bc1Block, BestIsCloserThanNormalOverManyBlocks)
{
    const GpuFormat& bc1 = gpu_format("bc1");
    std::mt19937 rng(9);
    double normal = 0, best = 0;
    for (int k = 0; k < 300; ++k) {
        const std::vector<float> rgba = photo_block(rng, false, k % 2 == 1);
        float px[48];
        for (int t = 0; t < 16; ++t)
            for (int ch = 0; ch < 3; ++ch)
                px[3 * t + ch] = rgba[std::size_t(4 * t + ch)];
        uint8_t a[8], b[8];
        encode_bc1_block(px, 4, a);
        encode_bc1_block_best(px, true, b);
        float da[64], db[64];
        decode_bc_block(bc1, a, da);
        decode_bc_block(bc1, b, db);
        for (int t = 0; t < 16; ++t)
            for (int ch = 0; ch < 3; ++ch) {
                normal += std::pow(da[4 * t + ch] * 255 - px[3 * t + ch], 2.0f);
                best += std::pow(db[4 * t + ch] * 255 - px[3 * t + ch], 2.0f);
            }
    }
    // (Measured: 405853 and 391137, under texkit's decoder; best judges
    // by both common decoders.)
    EXPECT_LT(best, 0.985 * normal);
}

TEST(Bc4Block, PaletteIsWhatTheDecoderInterpolates)
{
    // Both modes (r0 > r1: six values between; else four, then 0 and 255):
    // each index of a block decodes to bc4_palette's value for it.
    const GpuFormat& bc4 = gpu_format("bc4");
    for (auto [r0, r1] : { std::pair { 200, 17 }, std::pair { 17, 200 }, std::pair { 255, 0 },
                           std::pair { 90, 90 } }) {
        float pal[8];
        bc4_palette(r0, r1, pal);
        EXPECT_EQ(pal[0], float(r0));
        EXPECT_EQ(pal[1], float(r1));
        for (int i = 2; i < 8; ++i) {
            const float want = r0 > r1  ? ((8 - i) * r0 + (i - 1) * r1) / 7.0f
                               : i < 6  ? ((6 - i) * r0 + (i - 1) * r1) / 5.0f
                               : i == 6 ? 0.0f
                                        : 255.0f;
            EXPECT_NEAR(pal[i], want, 1e-4) << r0 << "," << r1 << " index " << i;
        }
        // A block of the 16 texels taking indices 0..7 twice.
        uint8_t block[8] = { uint8_t(r0), uint8_t(r1) };
        uint64_t bits    = 0;
        for (int t = 0; t < 16; ++t)
            bits |= uint64_t(t % 8) << (3 * t);
        for (int b = 0; b < 6; ++b)
            block[2 + b] = uint8_t(bits >> (8 * b));
        float back[64];
        decode_bc_block(bc4, block, back);
        for (int t = 0; t < 16; ++t)
            EXPECT_NEAR(back[4 * t] * 255, pal[t % 8], 0.5f)
                << r0 << "," << r1 << " texel " << t;
    }
}

TEST(Bc4Block, RampsComeBackWithinHalfAStep)
{
    // A ramp between two code values: eight palette entries seven steps
    // apart hold it to within half a step (plus rounding) at every effort.
    const GpuFormat& bc4 = gpu_format("bc4");
    for (auto [lo, hi] :
         { std::pair { 10, 80 }, std::pair { 0, 255 }, std::pair { 120, 134 } }) {
        float v[16];
        for (int t = 0; t < 16; ++t)
            v[t] = std::round(lo + (hi - lo) * t / 15.0f);
        for (int effort : efforts) {
            uint8_t block[8];
            encode_bc4_block(v, effort, block);
            float back[64];
            decode_bc_block(bc4, block, back);
            for (int t = 0; t < 16; ++t)
                ASSERT_LE(std::abs(back[4 * t] * 255 - v[t]), (hi - lo) / 14.0f + 1)
                    << lo << ".." << hi << " texel " << t << " effort " << effort;
        }
    }
}

TEST(Bc6hBlock, ConstantColoursKeepTheirValueAndSign)
{
    // A constant colour, unsigned and signed: within the ends' quantisation
    // of the half's bits (10-bit ends of mode 11: a relative step of 2^-5
    // at most, a half of it rounding), and a signed value keeps its sign.
    std::mt19937 rng(13);
    std::uniform_real_distribution<float> mag(-6, 6); // log2 of the value
    for (int k = 0; k < 200; ++k) {
        for (bool is_signed : { false, true }) {
            float c[3];
            for (float& x : c) {
                x = std::exp2(mag(rng));
                if (is_signed && rng() % 2)
                    x = -x;
            }
            float px[48];
            for (int i = 0; i < 48; ++i)
                px[i] = c[i % 3];
            uint8_t block[16];
            encode_bc6h_block(px, is_signed, 4, block);
            float back[48];
            ASSERT_TRUE(decode_bc6h_block(block, is_signed, back));
            for (int i = 0; i < 48; ++i) {
                const float want = c[i % 3];
                ASSERT_LE(std::abs(back[i] - want), std::abs(want) / 32)
                    << (is_signed ? "signed " : "unsigned ") << want << " got " << back[i];
                ASSERT_EQ(std::signbit(back[i]), std::signbit(want));
            }
        }
    }
}
