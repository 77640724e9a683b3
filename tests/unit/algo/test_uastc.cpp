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

namespace {

// The error uastc_rdo_rows weighs: the UASTC texels' and half of their
// BC7 transcode's, every channel (the normal-map mode: X and Y alone).
double rdo_error(const uint8_t block[16], const uint8_t px[64], bool normal_map)
{
    uint8_t u[64], t[64];
    EXPECT_TRUE(decode_uastc_block(block, false, u));
    EXPECT_TRUE(decode_uastc_block_as_bc7(block, t));
    double e = 0;
    for (int i = 0; i < 64; ++i) {
        if (normal_map && (i % 4 == 1 || i % 4 == 2))
            continue;
        e += double((u[i] - px[i]) * (u[i] - px[i])) + 0.5 * (t[i] - px[i]) * (t[i] - px[i]);
    }
    return e;
}

} // namespace

TEST(Uastc, RdoRepeatsNeighboursBytesForNoMoreErrorThanTheBitsAreWorth)
{
    // Rows of photo blocks in every mode (neighbours alike but for their
    // grain, as in a photo), through the RDO at its least and most lambda.
    // Every block stays a valid block; one that changed either is a whole
    // block it could repeat (8 before on its row, or the three above) or
    // keeps its mode and repeats at least 3 bytes of one of them at the
    // same place; and the error it gains is at most what the bits it can
    // save are worth (16 literal bytes of 13 bits, 0.2 x lambda x 48 of a
    // block's squared error each: uastc.h).
    constexpr int across = 24, down = 3, n = across * down;
    for (int mode = 0; mode < 19; ++mode) {
        if (mode == 8)
            continue;
        const bool normal_map = mode >= 15 && mode <= 17;
        std::vector<uint8_t> px(64 * n), blocks(16 * n);
        std::mt19937 rng(100 + mode);
        bool held = true;
        for (int b = 0; b < n; ++b) {
            std::mt19937 like(uint32_t(rng() % 3)); // three kinds of block, mixed
            photo_block(like, kind_of(mode), b % 5 == 0, &px[64 * b]);
            std::normal_distribution<float> grain(0, 3);
            for (int i = 0; i < 64; ++i)
                if (i % 4 != 3 || kind_of(mode) != Kind::rgb)
                    px[64 * b + i] = uint8_t(
                        std::clamp(long(px[64 * b + i]) + std::lround(grain(rng)), 0L, 255L));
            for (int i = 0; i < 16; ++i)
                fit_kind(&px[64 * b + 4 * i], kind_of(mode));
            held = held && encode_uastc_block_in_mode(&px[64 * b], mode, &blocks[16 * b]);
        }
        ASSERT_TRUE(held) << "mode " << mode;
        for (float lambda : { 0.1f, 10.0f }) {
            std::vector<uint8_t> out = blocks;
            uastc_rdo_rows(out.data(), px.data(), across, down, lambda, normal_map);
            int changed = 0;
            for (int b = 0; b < n; ++b) {
                const uint8_t *was = &blocks[16 * b], *now = &out[16 * b];
                const uint8_t* texels = &px[64 * b];
                if (std::memcmp(was, now, 16) == 0)
                    continue;
                ++changed;
                std::vector<int> earlier;
                for (int j = b - 1; j >= b - std::min(b % across, 32); --j)
                    earlier.push_back(j);
                for (int dx = -1; dx <= 1; ++dx)
                    if (b >= across && b % across + dx >= 0 && b % across + dx < across)
                        earlier.push_back(b - across + dx);
                bool whole = false, run = false;
                for (std::size_t k = 0; k < earlier.size(); ++k) {
                    const uint8_t* prev = &out[16 * earlier[k]];
                    whole               = whole
                            || ((k < 8 || earlier[k] < b - b % across)
                                && std::memcmp(prev, now, 16) == 0);
                    for (int s = 0; s + 3 <= 16; ++s)
                        run = run
                              || (std::memcmp(prev + s, now + s, 3) == 0
                                  && std::memcmp(prev + s, was + s, 3) != 0);
                }
                EXPECT_TRUE(whole || (run && uastc_block_mode(now) == mode))
                    << "mode " << mode << " block " << b;
                EXPECT_LE(rdo_error(now, texels, normal_map),
                          rdo_error(was, texels, normal_map) + 0.2 * lambda * 48 * 16 * 13)
                    << "mode " << mode << " block " << b << " lambda " << lambda;
            }
            if (lambda > 1)
                EXPECT_GT(changed, n / 4) << "mode " << mode; // it does act
        }
    }
}

TEST(Uastc, RdoLeavesRepeatsAndFlatBlocksAsTheyAre)
{
    // Blocks that already repeat, and one-colour blocks, gain nothing.
    std::mt19937 rng(3);
    uint8_t one[64];
    photo_block(rng, Kind::rgb, true, one);
    std::vector<uint8_t> px, blocks;
    for (int b = 0; b < 16; ++b) {
        uint8_t flat[64];
        for (int i = 0; i < 16; ++i)
            for (int c = 0; c < 4; ++c)
                flat[4 * i + c] = uint8_t(c == 3 ? 255 : 40 + 10 * b + 20 * c);
        const uint8_t* texels = b < 8 ? one : flat;
        uint8_t block[16];
        encode_uastc_block(texels, 1, block);
        px.insert(px.end(), texels, texels + 64);
        blocks.insert(blocks.end(), block, block + 16);
    }
    std::vector<uint8_t> out = blocks;
    uastc_rdo_rows(out.data(), px.data(), 16, 1, 10.0f, false);
    EXPECT_EQ(out, blocks);
}
