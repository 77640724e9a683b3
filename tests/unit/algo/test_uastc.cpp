// UASTC blocks (uastc.h), block by block: every mode's bit layout through
// texels it must hold exactly, the encoder's choices and determinism. The
// decoder itself is held against Basis Universal's transcoder in the CLI
// tests (tests/cli/gpu.sh: texkit_uastc_blocks, tests/node/uastc-transcode.mjs).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <random>

#include <gtest/gtest.h>

#include "texkit/algo/gpu/uastc.h"

using namespace texkit;

namespace {

// What texels each mode holds: colour (0-7, 18), colour and alpha (9-14),
// luminance and alpha (15-17), one colour (8).
enum class Kind { rgb, rgba, la, solid };
Kind kind_of(int mode)
{
    if (mode == 8)
        return Kind::solid;
    if (mode >= 15 && mode <= 17)
        return Kind::la;
    if (mode >= 9 && mode <= 14)
        return Kind::rgba;
    return Kind::rgb;
}

// Makes texel i's channels fit the kind: opaque, or grey.
void fit_kind(uint8_t* p, Kind k)
{
    if (k == Kind::rgb)
        p[3] = 255;
    if (k == Kind::la)
        p[1] = p[2] = p[0];
}

long squared_error(const uint8_t a[64], const uint8_t b[64])
{
    long e = 0;
    for (int i = 0; i < 64; ++i)
        e += long(a[i] - b[i]) * (a[i] - b[i]);
    return e;
}

// A photo-like block: a gradient per channel, grain, and every other
// block an edge to a second colour.
void photo_block(std::mt19937& rng, Kind k, bool edge, uint8_t px[64])
{
    std::uniform_real_distribution<float> u(0, 1);
    std::normal_distribution<float> grain(0, 2);
    float base[4], other[4], dx[4], dy[4];
    for (int c = 0; c < 4; ++c) {
        base[c] = 30 + 190 * u(rng), dx[c] = 20 * (u(rng) - 0.5f), dy[c] = 20 * (u(rng) - 0.5f);
        other[c] = std::clamp(base[c] + 180 * (u(rng) - 0.5f), 0.0f, 255.0f);
    }
    const float cut = u(rng) * 3, slope = u(rng) - 0.5f;
    for (int i = 0; i < 16; ++i) {
        const int x = i % 4, y = i / 4;
        const bool beyond = edge && x + slope * y > cut;
        for (int c = 0; c < 4; ++c) {
            const float v = (beyond ? other[c] : base[c]) + dx[c] * x + dy[c] * y + grain(rng);
            px[4 * i + c] = uint8_t(std::clamp(std::lround(v), 0L, 255L));
        }
        fit_kind(px + 4 * i, k);
    }
}

} // namespace

TEST(Uastc, EveryModeHoldsTwoExtremeColoursExactly)
{
    // Texels each one of two colours whose channels are 0 or 255: every
    // range has both ends, every weight range its ends, so any mode holds
    // them exactly, whatever the partition. A mistake in a mode's bit
    // layout (anchors, ends' order, trits and quints) shows as an error.
    std::mt19937 rng(7);
    for (int mode = 0; mode < 19; ++mode) {
        const Kind k = kind_of(mode);
        for (int trial = 0; trial < 200; ++trial) {
            uint8_t c[2][4], px[64];
            for (int s = 0; s < 2; ++s) {
                for (int ch = 0; ch < 4; ++ch)
                    c[s][ch] = rng() & 1 ? 255 : 0;
                fit_kind(c[s], k);
            }
            // Two colours on a line (one subset) or either side of a cut.
            const uint32_t pick = k == Kind::solid ? 0 : uint32_t(rng());
            for (int i = 0; i < 16; ++i)
                std::memcpy(px + 4 * i, c[pick >> i & 1], 4);
            uint8_t block[16], back[64];
            ASSERT_TRUE(encode_uastc_block_in_mode(px, mode, block)) << "mode " << mode;
            ASSERT_EQ(uastc_block_mode(block), mode);
            ASSERT_TRUE(decode_uastc_block(block, false, back)) << "mode " << mode;
            // Dual-plane modes hold one line per plane: the two colours'
            // channels each on their own; three subsets the same. Every
            // mode can: two colours are one line in each channel.
            EXPECT_EQ(squared_error(px, back), 0) << "mode " << mode << " trial " << trial;
        }
    }
}

TEST(Uastc, EveryModeEncodesPhotoBlocksWithinItsPrecision)
{
    // Each mode on blocks it can hold: decodable, the mode asked for, and
    // within an error its ends' and weights' precision allow.
    std::mt19937 rng(11);
    for (int mode = 0; mode < 19; ++mode) {
        const Kind k = kind_of(mode);
        long total   = 0;
        for (int trial = 0; trial < 300; ++trial) {
            uint8_t px[64], block[16], back[64];
            photo_block(rng, k, false, px);
            if (k == Kind::solid)
                for (int i = 1; i < 16; ++i)
                    std::memcpy(px + 4 * i, px, 4);
            ASSERT_TRUE(encode_uastc_block_in_mode(px, mode, block));
            ASSERT_EQ(uastc_block_mode(block), mode);
            ASSERT_TRUE(decode_uastc_block(block, false, back));
            total += squared_error(px, back);
        }
        // Gradients with grain of sigma 2: every mode's line fit leaves
        // about the grain (4 per value); 1-bit and 2-bit weights more.
        const double rms = std::sqrt(double(total) / (300.0 * 64));
        EXPECT_LT(rms, mode == 13 ? 12.0 : 6.0) << "mode " << mode;
    }
}

TEST(Uastc, ModesRefuseTexelsTheyCannotHold)
{
    uint8_t px[64], block[16] = {};
    for (int i = 0; i < 64; ++i)
        px[i] = uint8_t(i * 37);
    for (int mode : { 0, 1, 2, 3, 4, 5, 6, 7, 18 }) // colour modes: alpha below 255
        EXPECT_FALSE(encode_uastc_block_in_mode(px, mode, block)) << mode;
    for (int mode : { 15, 16, 17 }) // luminance modes: colour
        EXPECT_FALSE(encode_uastc_block_in_mode(px, mode, block)) << mode;
    EXPECT_FALSE(encode_uastc_block_in_mode(px, 8, block)); // not one colour
    EXPECT_FALSE(encode_uastc_block_in_mode(px, 19, block));
    for (uint8_t b : block)
        EXPECT_EQ(b, 0);
}

TEST(Uastc, TheReservedModeCodeIsRefused)
{
    // The 7-bit code 0x45 is the format's reserved one (no 19th mode).
    uint8_t block[16] = { 0x45 }, back[64];
    std::memset(back, 7, sizeof back);
    EXPECT_EQ(uastc_block_mode(block), -1);
    EXPECT_FALSE(decode_uastc_block(block, false, back));
    for (uint8_t v : back)
        EXPECT_EQ(v, 0);
}

TEST(Uastc, TheEncoderTakesTheCheapestModeThatHoldsTheBlock)
{
    std::mt19937 rng(3);
    // One colour: the solid mode, exactly.
    uint8_t px[64], block[16], back[64];
    for (int i = 0; i < 16; ++i) {
        const uint8_t c[4] = { 12, 200, 77, 255 };
        std::memcpy(px + 4 * i, c, 4);
    }
    for (int effort = 0; effort < 3; ++effort) {
        encode_uastc_block(px, effort, block);
        EXPECT_EQ(uastc_block_mode(block), 8);
        ASSERT_TRUE(decode_uastc_block(block, false, back));
        EXPECT_EQ(squared_error(px, back), 0);
    }
    // Opaque blocks take opaque modes (alpha decodes 255), blocks with alpha
    // a mode with alpha; grey ones with alpha may take luminance modes.
    for (int trial = 0; trial < 200; ++trial) {
        const Kind k = trial % 3 == 0 ? Kind::rgb : trial % 3 == 1 ? Kind::rgba : Kind::la;
        photo_block(rng, k, trial % 2 == 1, px);
        encode_uastc_block(px, 1, block);
        const int mode = uastc_block_mode(block);
        ASSERT_TRUE(decode_uastc_block(block, false, back));
        if (k == Kind::rgb)
            EXPECT_TRUE(kind_of(mode) == Kind::rgb || kind_of(mode) == Kind::la) << mode;
        else if (k == Kind::rgba)
            EXPECT_EQ(kind_of(mode), Kind::rgba) << mode;
        for (int i = 0; i < 16; ++i)
            if (k == Kind::rgb)
                EXPECT_EQ(back[4 * i + 3], 255);
    }
}

TEST(Uastc, MoreEffortIsNeverWorseOnAverageAndAlwaysTheSameBytes)
{
    std::mt19937 rng(5);
    long err[3] = {};
    for (int trial = 0; trial < 400; ++trial) {
        uint8_t px[64];
        photo_block(rng, trial % 4 == 3 ? Kind::rgba : Kind::rgb, trial % 2 == 1, px);
        for (int effort = 0; effort < 3; ++effort) {
            uint8_t a[16], b[16], back[64];
            encode_uastc_block(px, effort, a);
            encode_uastc_block(px, effort, b);
            ASSERT_EQ(std::memcmp(a, b, 16), 0); // deterministic
            ASSERT_TRUE(decode_uastc_block(a, false, back));
            err[effort] += squared_error(px, back);
        }
    }
    EXPECT_LE(err[1], err[0]);
    EXPECT_LE(err[2], err[1]);
}

TEST(Uastc, NormalAndBestKeepTheBc7TranscodeCloseToTheUastcTexels)
{
    // The transcode to BC7 requantises the ends to BC7's bits and p-bits:
    // judged by the UASTC error alone (fast), blocks lose more there;
    // normal and best weigh that loss too (a photo's smooth blocks lose
    // most: 1.1 dB of PSNR on the forest at fast's rule, 0.43 at normal).
    std::mt19937 rng(12);
    double uastc[3] = {}, bc7[3] = {};
    for (int trial = 0; trial < 400; ++trial) {
        uint8_t px[64];
        photo_block(rng, Kind::rgb, trial % 2 == 1, px);
        for (int effort = 0; effort < 3; ++effort) {
            uint8_t block[16], u[64], t[64];
            encode_uastc_block(px, effort, block);
            ASSERT_TRUE(decode_uastc_block(block, false, u));
            ASSERT_TRUE(decode_uastc_block_as_bc7(block, t));
            uastc[effort] += double(squared_error(px, u));
            bc7[effort] += double(squared_error(px, t));
        }
    }
    // (Measured when written: fast 7.2% more, normal 3.1%, best 2.7%.)
    EXPECT_GT(bc7[0], 1.06 * uastc[0]); // what the weighing is for
    EXPECT_LT(bc7[1], 1.045 * uastc[1]);
    EXPECT_LT(bc7[2], 1.045 * uastc[2]);
    EXPECT_LT(bc7[1], bc7[0]);
}

TEST(Uastc, SrgbDecodingWidensTheEndsAsAstcDoes)
{
    // ASTC's sRGB decode widens an end v to v * 256 + 128 (linear: v * 257):
    // a block's ends decode alike, the steps between may differ by one.
    std::mt19937 rng(9);
    for (int trial = 0; trial < 100; ++trial) {
        uint8_t px[64], block[16], lin[64], srgb[64];
        photo_block(rng, Kind::rgb, false, px);
        encode_uastc_block(px, 1, block);
        ASSERT_TRUE(decode_uastc_block(block, false, lin));
        ASSERT_TRUE(decode_uastc_block(block, true, srgb));
        for (int i = 0; i < 64; ++i)
            EXPECT_LE(std::abs(lin[i] - srgb[i]), 1);
    }
}
