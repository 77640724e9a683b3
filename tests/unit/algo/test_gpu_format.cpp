// GPU formats: the table's sizes, the packed encodings against their
// specifications' worked values, and the BC decoders on hand-made blocks.
#include <cmath>
#include <cstring>
#include <limits>

#include <gtest/gtest.h>

#include "texkit/algo/gpu/gpu_format.h"

#include "test_util.h"

using namespace texkit;

TEST(GpuFormat, SizesAndBytesOfEveryFormat)
{
    // 13x7 texels: 4x2 blocks of 4x4; ASTC 6x6 3x2; 12x12 2x1.
    EXPECT_EQ(gpu_level_bytes(gpu_format("bc1"), 13, 7), 4u * 2 * 8);
    EXPECT_EQ(gpu_level_bytes(gpu_format("bc3-srgb"), 13, 7), 4u * 2 * 16);
    EXPECT_EQ(gpu_level_bytes(gpu_format("bc4"), 1, 1), 8u);
    EXPECT_EQ(gpu_level_bytes(gpu_format("bc5"), 13, 7), 4u * 2 * 16);
    EXPECT_EQ(gpu_level_bytes(gpu_format("astc-6x6"), 13, 7), 3u * 2 * 16);
    EXPECT_EQ(gpu_level_bytes(gpu_format("astc-12x12-hdr"), 13, 7), 2u * 1 * 16);
    EXPECT_EQ(gpu_level_bytes(gpu_format("rgba16f"), 13, 7), 13u * 7 * 8);
    EXPECT_EQ(gpu_level_bytes(gpu_format("rgb9e5"), 13, 7), 13u * 7 * 4);
    EXPECT_EQ(gpu_level_bytes(gpu_format("r8"), 13, 7), 13u * 7);
    // Bits per texel as the man page lists them.
    EXPECT_DOUBLE_EQ(gpu_format("bc1").bits_per_texel(), 4);
    EXPECT_DOUBLE_EQ(gpu_format("bc5").bits_per_texel(), 8);
    EXPECT_DOUBLE_EQ(gpu_format("astc-8x8").bits_per_texel(), 2);
    EXPECT_DOUBLE_EQ(gpu_format("rgba32f").bits_per_texel(), 128);
    // VkFormat and DXGI numbers from the Vulkan and DXGI headers.
    EXPECT_EQ(gpu_format("bc1-srgb").vk_format, 132u);
    EXPECT_EQ(gpu_format("bc1-srgb").dxgi_format, 72u);
    EXPECT_EQ(gpu_format("bc5").vk_format, 141u);
    EXPECT_EQ(gpu_format("rgba8-srgb").vk_format, 43u);
    EXPECT_EQ(gpu_format("r11g11b10f").dxgi_format, 26u);
    EXPECT_EQ(gpu_format("astc-4x4-srgb").vk_format, 158u);
    EXPECT_EQ(gpu_format("astc-12x12").vk_format, 183u);
    EXPECT_EQ(gpu_format("astc-6x6-hdr").vk_format, 1000066004u);
    EXPECT_EQ(gpu_format("astc-6x6").dxgi_format, 0u); // DDS cannot hold it
    // Every name unique, every unknown one a usage error that lists them.
    for (const GpuFormat& f : gpu_formats())
        EXPECT_EQ(&gpu_format(f.name), &f);
    try {
        gpu_format("bc9");
        FAIL();
    } catch (const Error& e) {
        EXPECT_EQ(e.kind(), Error::Kind::usage);
        EXPECT_NE(std::string(e.what()).find("bc5"), std::string::npos);
    }
}

TEST(GpuFormat, HalfFloatsRoundToNearestEven)
{
    EXPECT_EQ(float_to_half(1.0f), 0x3C00);
    EXPECT_EQ(float_to_half(-2.0f), 0xC000);
    EXPECT_EQ(float_to_half(65504.0f), 0x7BFF);
    // Past the largest half a finite value saturates (never Inf); Inf stays.
    EXPECT_EQ(float_to_half(65520.0f), 0x7BFF);
    EXPECT_EQ(float_to_half(-3e38f), 0xFBFF);
    EXPECT_EQ(float_to_half(std::numeric_limits<float>::infinity()), 0x7C00);
    EXPECT_EQ(float_to_half(std::ldexp(1.0f, -24)), 0x0001);
    EXPECT_EQ(float_to_half(std::ldexp(1.0f, -26)), 0x0000);
    // 1 + 2^-11 lies halfway between 1 and 1 + 2^-10: to the even one.
    EXPECT_EQ(float_to_half(1.0f + std::ldexp(1.0f, -11)), 0x3C00);
    EXPECT_EQ(float_to_half(1.0f + 3 * std::ldexp(1.0f, -11)), 0x3C02);
    EXPECT_TRUE(std::isnan(half_to_float(float_to_half(NAN))));
    for (uint32_t h = 0; h < 0x7C00; ++h) // every finite positive half comes back
        ASSERT_EQ(float_to_half(half_to_float(uint16_t(h))), h);
}

TEST(GpuFormat, PackedFloatsMatchTheirSpecifications)
{
    const GpuFormat& f = gpu_format("r11g11b10f");
    uint8_t b[4];
    float in[4] = { 1.0f, 0.5f, 2.0f, 1.0f }, out[4];
    pack_texels(f, in, 1, b);
    uint32_t v =
        uint32_t(b[0]) | uint32_t(b[1]) << 8 | uint32_t(b[2]) << 16 | uint32_t(b[3]) << 24;
    // 11-bit: exponent 15 for 1.0, 14 for 0.5; 10-bit: 16 for 2.0.
    EXPECT_EQ(v & 2047u, 15u << 6);
    EXPECT_EQ((v >> 11) & 2047u, 14u << 6);
    EXPECT_EQ(v >> 22, 16u << 5);
    unpack_texels(f, b, 1, out);
    EXPECT_EQ(out[0], 1.0f);
    EXPECT_EQ(out[1], 0.5f);
    EXPECT_EQ(out[2], 2.0f);
    // Negative and NaN are 0; beyond the largest (65024 for 11 bits) clamps.
    float odd[4] = { -1.0f, NAN, 1e9f, 1 };
    pack_texels(f, odd, 1, b);
    unpack_texels(f, b, 1, out);
    EXPECT_EQ(out[0], 0.0f);
    EXPECT_EQ(out[1], 0.0f);
    EXPECT_EQ(out[2], 64512.0f); // 10-bit: (2 - 2^-5) 2^15

    const GpuFormat& e = gpu_format("rgb9e5");
    float ones[4]      = { 1.0f, 1.0f, 1.0f, 1.0f };
    pack_texels(e, ones, 1, b);
    v = uint32_t(b[0]) | uint32_t(b[1]) << 8 | uint32_t(b[2]) << 16 | uint32_t(b[3]) << 24;
    // EXT_texture_shared_exponent: 1.0 has shared exponent 16, mantissas 256.
    EXPECT_EQ(v, (16u << 27) | 256u | 256u << 9 | 256u << 18);
    // Random HDR colours: each within half a unit of the shared exponent.
    texkit::Image img = texkit_test::random_image(64, 64, 4, 7);
    for (float& x : img.pixels)
        x = std::ldexp(x, int(x * 24) - 10); // below the largest, 65408
    std::vector<uint8_t> packed(64 * 64 * 4);
    std::vector<float> back(64 * 64 * 4);
    pack_texels(e, img.pixels.data(), 64 * 64, packed.data());
    unpack_texels(e, packed.data(), 64 * 64, back.data());
    for (std::size_t i = 0; i < 64 * 64; ++i) {
        const float* p = &img.pixels[4 * i];
        float m        = std::max({ p[0], p[1], p[2] });
        for (int k = 0; k < 3; ++k)
            ASSERT_NEAR(back[4 * i + std::size_t(k)], p[k], m / 512.0f * 1.0001f + 1e-30f);
    }
}

TEST(GpuFormat, Unorm8RoundsAndClamps)
{
    const GpuFormat& f = gpu_format("rgba8");
    float in[8]        = { 0.0f, 1.0f, 0.5f, 2.0f, -1.0f, 127.4f / 255, 127.6f / 255, NAN };
    uint8_t b[8];
    pack_texels(f, in, 2, b);
    const uint8_t want[8] = { 0, 255, 128, 255, 0, 127, 128, 0 };
    for (int i = 0; i < 8; ++i)
        EXPECT_EQ(b[i], want[i]) << i;
}

TEST(GpuFormat, TexelsFollowTheChannelsAndTheTransfer)
{
    Image grey(1, 1, 1);
    grey.pixels[0] = 0.5f;
    auto t         = gpu_texels(grey, gpu_format("rgba8"));
    EXPECT_EQ(t[0], 0.5f);
    EXPECT_EQ(t[1], 0.5f);
    EXPECT_EQ(t[2], 0.5f);
    EXPECT_EQ(t[3], 1.0f);
    t = gpu_texels(grey, gpu_format("rg8"));
    EXPECT_EQ(t[1], 0.0f);
    // sRGB formats encode colour, never alpha: 0.5 linear is 0.7354.
    Image c(1, 1, 4);
    c.pixels = { 0.5f, 0.0f, 1.0f, 0.5f };
    t        = gpu_texels(c, gpu_format("rgba8-srgb"));
    EXPECT_NEAR(t[0], 0.735357f, 1e-5);
    EXPECT_EQ(t[1], 0.0f);
    EXPECT_EQ(t[2], 1.0f);
    EXPECT_EQ(t[3], 0.5f);
    EXPECT_THROW(gpu_texels(Image(1, 1, 5), gpu_format("rgba8")), Error);
}

TEST(GpuFormat, Bc1AndBc4BlocksDecodeAsTheSpecificationSays)
{
    // BC1: c0 = pure red (0xF800) > c1 = pure blue (0x001F): four colours.
    // Indices 0, 1, 2, 3 across the first row, the rest 0.
    const uint8_t bc1[8] = { 0x00, 0xF8, 0x1F, 0x00, 0xE4, 0x00, 0x00, 0x00 };
    float px[64];
    decode_bc_block(gpu_format("bc1"), bc1, px);
    EXPECT_EQ(px[0], 1.0f);                     // c0 red
    EXPECT_EQ(px[4 + 2], 1.0f);                 // c1 blue
    EXPECT_NEAR(px[8 + 0], 2.0f / 3.0f, 1e-6);  // 2/3 c0 + 1/3 c1
    EXPECT_NEAR(px[12 + 2], 2.0f / 3.0f, 1e-6); // 1/3 c0 + 2/3 c1
    EXPECT_EQ(px[60], 1.0f);
    // c0 <= c1: three colours and black.
    const uint8_t bc1b[8] = { 0x1F, 0x00, 0x00, 0xF8, 0xC0, 0x00, 0x00, 0x00 };
    decode_bc_block(gpu_format("bc1"), bc1b, px);
    EXPECT_EQ(px[12], 0.0f);
    EXPECT_EQ(px[14], 0.0f);
    // BC4: r0 = 200 > r1 = 100: index 2 is (6 r0 + r1) / 7.
    const uint8_t bc4[8] = { 200, 100, 2, 0, 0, 0, 0, 0 };
    decode_bc_block(gpu_format("bc4"), bc4, px);
    EXPECT_NEAR(px[0], (6 * 200 + 100) / 7.0f / 255.0f, 1e-6);
    EXPECT_EQ(px[4], 200 / 255.0f);
    // r0 <= r1: indices 6 and 7 are 0 and 1.
    const uint8_t bc4b[8] = { 10, 20, 0xFE, 0, 0, 0, 0, 0 }; // texel 0: 6, texel 1: 7
    decode_bc_block(gpu_format("bc4"), bc4b, px);
    EXPECT_EQ(px[0], 0.0f);
    EXPECT_EQ(px[4], 1.0f);
    EXPECT_THROW(decode_bc_block(gpu_format("astc-4x4"), bc4, px), Error);
}
