#include "texkit/algo/gpu/gpu_format.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "texkit/algo/gpu/bc_encode.h"
#include "texkit/algo/gpu/uastc.h"
#include "texkit/core/error.h"
#include "texkit/core/parallel.h"

namespace texkit {

namespace {

// The ASTC block footprints, in VkFormat's order.
constexpr int astc_sizes[][2] = { { 4, 4 },  { 5, 4 },   { 5, 5 },   { 6, 5 },  { 6, 6 },
                                  { 8, 5 },  { 8, 6 },   { 8, 8 },   { 10, 5 }, { 10, 6 },
                                  { 10, 8 }, { 10, 10 }, { 12, 10 }, { 12, 12 } };

std::vector<GpuFormat> make_formats()
{
    using C                  = GpuCodec;
    using R                  = RawLayout;
    std::vector<GpuFormat> v = {
        // name, codec, raw, components, block, bytes, srgb, hdr, vk, dxgi, typeSize
        { "rgba8", C::raw, R::unorm8, 4, 1, 1, 4, false, false, 37, 28, 1 },
        { "rgba8-srgb", C::raw, R::unorm8, 4, 1, 1, 4, true, false, 43, 29, 1 },
        { "rg8", C::raw, R::unorm8, 2, 1, 1, 2, false, false, 16, 49, 1 },
        { "r8", C::raw, R::unorm8, 1, 1, 1, 1, false, false, 9, 61, 1 },
        { "rgba16f", C::raw, R::half, 4, 1, 1, 8, false, true, 97, 10, 2 },
        { "rg16f", C::raw, R::half, 2, 1, 1, 4, false, true, 83, 34, 2 },
        { "r16f", C::raw, R::half, 1, 1, 1, 2, false, true, 76, 54, 2 },
        { "rgba32f", C::raw, R::float32, 4, 1, 1, 16, false, true, 109, 2, 4 },
        { "r11g11b10f", C::raw, R::r11g11b10f, 3, 1, 1, 4, false, true, 122, 26, 4 },
        { "rgb9e5", C::raw, R::rgb9e5, 3, 1, 1, 4, false, true, 123, 67, 4 },
        { "bc1", C::bc1, R::none, 3, 4, 4, 8, false, false, 131, 71, 1 },
        { "bc1-srgb", C::bc1, R::none, 3, 4, 4, 8, true, false, 132, 72, 1 },
        { "bc3", C::bc3, R::none, 4, 4, 4, 16, false, false, 137, 77, 1 },
        { "bc3-srgb", C::bc3, R::none, 4, 4, 4, 16, true, false, 138, 78, 1 },
        { "bc4", C::bc4, R::none, 1, 4, 4, 8, false, false, 139, 80, 1 },
        { "bc5", C::bc5, R::none, 2, 4, 4, 16, false, false, 141, 83, 1 },
        { "bc7", C::bc7, R::none, 4, 4, 4, 16, false, false, 145, 98, 1 },
        { "bc7-srgb", C::bc7, R::none, 4, 4, 4, 16, true, false, 146, 99, 1 },
        { "bc6h", C::bc6h, R::none, 3, 4, 4, 16, false, true, 143, 95, 1 },
        { "bc6h-signed", C::bc6h, R::none, 3, 4, 4, 16, false, true, 144, 96, 1 },
        // UASTC: VK_FORMAT_UNDEFINED, its data format descriptor names it.
        { "uastc", C::uastc, R::none, 4, 4, 4, 16, false, false, 0, 0, 1 },
        { "uastc-srgb", C::uastc, R::none, 4, 4, 4, 16, true, false, 0, 0, 1 },
        // A normal map as Basis Universal's normal-map mode stores it: X in
        // R, G and B, Y in alpha (a shader reads .r and .a).
        { "uastc-normal", C::uastc, R::none, 4, 4, 4, 16, false, false, 0, 0, 1 },
    };
    // ASTC: VK_FORMAT_ASTC_WxH_UNORM_BLOCK = 157 + 2i, _SRGB_ = 158 + 2i,
    // _SFLOAT_ = 1000066000 + i. No DDS reader takes ASTC, so none is
    // written (dxgi 0).
    for (int i = 0; i < 14; ++i) {
        int w = astc_sizes[i][0], h = astc_sizes[i][1];
        std::string n = "astc-" + std::to_string(w) + "x" + std::to_string(h);
        v.push_back(
            { n, C::astc, R::none, 4, w, h, 16, false, false, uint32_t(157 + 2 * i), 0, 1 });
        v.push_back({ n + "-srgb", C::astc, R::none, 4, w, h, 16, true, false,
                      uint32_t(158 + 2 * i), 0, 1 });
        v.push_back({ n + "-hdr", C::astc, R::none, 4, w, h, 16, false, true,
                      uint32_t(1000066000 + i), 0, 1 });
    }
    return v;
}

float srgb_encode(float v)
{
    if (!(v > 0.0f))
        return 0.0f;
    if (v >= 1.0f)
        return 1.0f;
    return v <= 0.0031308f ? 12.92f * v : 1.055f * std::pow(v, 1.0f / 2.4f) - 0.055f;
}

// An unsigned float of 5 exponent bits and `mbits` mantissa bits (the 11-
// and 10-bit floats of R11G11B10F), rounded to nearest even.
uint32_t pack_ufloat(float v, int mbits)
{
    if (!(v > 0.0f)) // zero, negative or NaN
        return 0;
    const uint32_t max_code = (30u << mbits) | ((1u << mbits) - 1);
    const float max_value   = std::ldexp(2.0f - std::ldexp(1.0f, -mbits), 15);
    if (v >= max_value)
        return max_code;
    int e;
    std::frexp(v, &e); // v = m 2^e, m in [0.5, 1)
    int biased = e - 1 + 15;
    if (biased <= 0) // subnormal: mantissa in units of 2^(-14 - mbits)
        return uint32_t(std::nearbyint(std::ldexp(v, 14 + mbits)));
    uint32_t mant = uint32_t(std::nearbyint(std::ldexp(v, mbits - (e - 1)))) - (1u << mbits);
    uint32_t code = (uint32_t(biased) << mbits) + mant; // a carry moves into the exponent
    return std::min(code, max_code);
}

float unpack_ufloat(uint32_t code, int mbits)
{
    uint32_t e = code >> mbits, m = code & ((1u << mbits) - 1);
    if (e == 0)
        return std::ldexp(float(m), -14 - mbits);
    if (e == 31)
        return m ? NAN : INFINITY;
    return std::ldexp(float(m + (1u << mbits)), int(e) - 15 - mbits);
}

// EXT_texture_shared_exponent's rule: 9-bit mantissas, a 5-bit exponent
// (bias 15) shared by the largest component.
uint32_t pack_rgb9e5(const float* rgb)
{
    const float max_value = std::ldexp(511.0f / 512.0f, 16);
    float c[3];
    for (int i = 0; i < 3; ++i)
        c[i] = rgb[i] > 0.0f ? std::min(rgb[i], max_value) : 0.0f; // NaN -> 0
    float maxc = std::max({ c[0], c[1], c[2] });
    if (maxc <= 0.0f)
        return 0;
    int e;
    std::frexp(maxc, &e); // floor(log2(maxc)) = e - 1
    int shared   = std::max(-16, e - 1) + 1 + 15;
    double scale = std::ldexp(1.0, -(shared - 15 - 9));
    if (std::floor(maxc * scale + 0.5) == 512.0) {
        ++shared;
        scale *= 0.5;
    }
    uint32_t out = uint32_t(shared) << 27;
    for (int i = 0; i < 3; ++i)
        out |= std::min(uint32_t(std::floor(c[i] * scale + 0.5)), 511u) << (9 * i);
    return out;
}

void unpack_rgb9e5(uint32_t v, float* rgb)
{
    int e = int(v >> 27);
    for (int i = 0; i < 3; ++i)
        rgb[i] = std::ldexp(float((v >> (9 * i)) & 511u), e - 15 - 9);
}

// A BC4 block's eight values (the D3D rule: r0 > r1 gives six interpolated
// values, else four and the two ends 0 and 1).
void bc4_values(const uint8_t* b, float* out)
{
    uint64_t bits = 0;
    for (int i = 0; i < 6; ++i)
        bits |= uint64_t(b[2 + i]) << (8 * i);
    float pal[8];
    bc4_palette(b[0], b[1], pal);
    for (int t = 0; t < 16; ++t)
        out[t] = pal[(bits >> (3 * t)) & 7] / 255.0f;
}

// A BC1 colour block; `four` forces four colours (BC3's colour block).
void bc1_colours(const uint8_t* b, bool four, float* rgba)
{
    uint16_t c[2] = { uint16_t(b[0] | b[1] << 8), uint16_t(b[2] | b[3] << 8) };
    float pal[4][4];
    for (int i = 0; i < 2; ++i) {
        int r = c[i] >> 11, g = (c[i] >> 5) & 63, bl = c[i] & 31;
        pal[i][0] = float((r << 3) | (r >> 2));
        pal[i][1] = float((g << 2) | (g >> 4));
        pal[i][2] = float((bl << 3) | (bl >> 2));
        pal[i][3] = 255.0f;
    }
    for (int k = 0; k < 3; ++k) {
        if (four || c[0] > c[1]) {
            pal[2][k] = (2.0f * pal[0][k] + pal[1][k]) / 3.0f;
            pal[3][k] = (pal[0][k] + 2.0f * pal[1][k]) / 3.0f;
        } else {
            pal[2][k] = (pal[0][k] + pal[1][k]) / 2.0f;
            pal[3][k] = 0.0f; // black (transparent where alpha is read)
        }
    }
    pal[2][3] = pal[3][3] = 255.0f;
    uint32_t idx =
        uint32_t(b[4]) | uint32_t(b[5]) << 8 | uint32_t(b[6]) << 16 | uint32_t(b[7]) << 24;
    for (int t = 0; t < 16; ++t)
        for (int k = 0; k < 4; ++k)
            rgba[4 * t + k] = pal[(idx >> (2 * t)) & 3][k] / 255.0f;
}

} // namespace

const std::vector<GpuFormat>& gpu_formats()
{
    static const std::vector<GpuFormat> formats = make_formats();
    return formats;
}

std::string gpu_format_choices()
{
    std::string out;
    for (const GpuFormat& f : gpu_formats())
        if (f.codec != GpuCodec::astc)
            out += f.name + " ";
    return out
           + "astc-WxH[-srgb|-hdr] (4x4, 5x4, 5x5, 6x5, 6x6, 8x5, 8x6, 8x8, 10x5, 10x6, "
             "10x8, 10x10, 12x10, 12x12)";
}

const GpuFormat& gpu_format(const std::string& name)
{
    for (const GpuFormat& f : gpu_formats())
        if (f.name == name)
            return f;
    throw usage_error("unknown " + option("gpu-format") + " '" + name + "' (use "
                      + gpu_format_choices() + ")");
}

int blocks_across(const GpuFormat& f, int width)
{
    return (width + f.block_w - 1) / f.block_w;
}
int blocks_down(const GpuFormat& f, int height)
{
    return (height + f.block_h - 1) / f.block_h;
}

uint64_t gpu_level_bytes(const GpuFormat& f, int width, int height)
{
    return uint64_t(blocks_across(f, width)) * uint64_t(blocks_down(f, height))
           * uint64_t(f.block_bytes);
}

LargeVector<float> gpu_texels(const Image& img, const GpuFormat& f)
{
    return gpu_texels(img, f, 0, img.height);
}

LargeVector<float> gpu_texels(const Image& img, const GpuFormat& f, int y0, int y1)
{
    if (img.channels < 1 || img.channels > 4)
        throw Error("", "a GPU format holds 1 to 4 channels; this image has "
                            + std::to_string(img.channels));
    const std::size_t first = std::size_t(y0) * std::size_t(img.width);
    const std::size_t n     = std::size_t(y1 - y0) * std::size_t(img.width);
    LargeVector<float> out(n * 4); // every value written below
    const int ch          = img.channels;
    const bool grey_alpha = ch == 2 && img.alpha_channel == 1 && f.components >= 3;
    const bool xy_normal  = f.name == "uastc-normal";
    parallel_for(
        0, int64_t(n),
        [&](int64_t b, int64_t e) {
            for (std::size_t i = std::size_t(b); i < std::size_t(e); ++i) {
                const float* p = img.pixels.data() + (first + i) * std::size_t(ch);
                float* o       = out.data() + 4 * i;
                if (xy_normal) {
                    o[0] = o[1] = o[2] = p[0];
                    o[3]               = ch >= 2 ? p[1] : 0.5f;
                } else if (ch == 1 || grey_alpha) {
                    o[0] = p[0];
                    o[1] = f.components >= 3 ? p[0] : 0.0f;
                    o[2] = f.components >= 3 ? p[0] : 0.0f;
                    o[3] = grey_alpha ? p[1] : 1.0f;
                } else {
                    o[0] = p[0];
                    o[1] = p[1];
                    o[2] = ch >= 3 ? p[2] : 0.0f;
                    o[3] = ch == 4 ? p[3] : 1.0f;
                }
                if (f.srgb)
                    for (int k = 0; k < 3; ++k)
                        o[k] = srgb_encode(o[k]);
            }
        },
        4096);
    return out;
}

void pack_texels(const GpuFormat& f, const float* rgba, std::size_t n, uint8_t* out)
{
    const int c = f.components;
    for (std::size_t i = 0; i < n; ++i) {
        const float* p = rgba + 4 * i;
        uint8_t* o     = out + i * std::size_t(f.block_bytes);
        switch (f.raw) {
        case RawLayout::unorm8:
            for (int k = 0; k < c; ++k) {
                float v = std::isnan(p[k]) ? 0.0f : std::clamp(p[k], 0.0f, 1.0f);
                o[k]    = uint8_t(std::nearbyint(v * 255.0f));
            }
            break;
        case RawLayout::half:
            for (int k = 0; k < c; ++k) {
                uint16_t h   = float_to_half(p[k]);
                o[2 * k]     = uint8_t(h);
                o[2 * k + 1] = uint8_t(h >> 8);
            }
            break;
        case RawLayout::float32:
            std::memcpy(o, p, 4 * std::size_t(c)); // little-endian machines only
            break;
        case RawLayout::r11g11b10f:
        case RawLayout::rgb9e5: {
            uint32_t v = f.raw == RawLayout::rgb9e5
                             ? pack_rgb9e5(p)
                             : pack_ufloat(p[0], 6) | pack_ufloat(p[1], 6) << 11
                                   | pack_ufloat(p[2], 5) << 22;
            for (int k = 0; k < 4; ++k)
                o[k] = uint8_t(v >> (8 * k));
            break;
        }
        case RawLayout::none: throw Error("", f.name + " is block compressed, not packed");
        }
    }
}

void unpack_texels(const GpuFormat& f, const uint8_t* in, std::size_t n, float* rgba)
{
    const int c = f.components;
    for (std::size_t i = 0; i < n; ++i) {
        const uint8_t* p = in + i * std::size_t(f.block_bytes);
        float* o         = rgba + 4 * i;
        o[0] = o[1] = o[2] = 0.0f;
        o[3]               = 1.0f;
        switch (f.raw) {
        case RawLayout::unorm8:
            for (int k = 0; k < c; ++k)
                o[k] = p[k] / 255.0f;
            break;
        case RawLayout::half:
            for (int k = 0; k < c; ++k)
                o[k] = half_to_float(uint16_t(p[2 * k] | p[2 * k + 1] << 8));
            break;
        case RawLayout::float32: std::memcpy(o, p, 4 * std::size_t(c)); break;
        case RawLayout::r11g11b10f:
        case RawLayout::rgb9e5: {
            uint32_t v = uint32_t(p[0]) | uint32_t(p[1]) << 8 | uint32_t(p[2]) << 16
                         | uint32_t(p[3]) << 24;
            if (f.raw == RawLayout::rgb9e5) {
                unpack_rgb9e5(v, o);
            } else {
                o[0] = unpack_ufloat(v & 2047u, 6);
                o[1] = unpack_ufloat((v >> 11) & 2047u, 6);
                o[2] = unpack_ufloat(v >> 22, 5);
            }
            break;
        }
        case RawLayout::none: throw Error("", f.name + " is block compressed, not packed");
        }
    }
}

void decode_bc_block(const GpuFormat& f, const uint8_t* block, float rgba[64])
{
    float a[16], b[16];
    switch (f.codec) {
    case GpuCodec::bc1: bc1_colours(block, false, rgba); break;
    case GpuCodec::bc3:
        bc1_colours(block + 8, true, rgba);
        bc4_values(block, a);
        for (int t = 0; t < 16; ++t)
            rgba[4 * t + 3] = a[t];
        break;
    case GpuCodec::bc4:
    case GpuCodec::bc5:
        bc4_values(block, a);
        if (f.codec == GpuCodec::bc5)
            bc4_values(block + 8, b);
        for (int t = 0; t < 16; ++t) {
            rgba[4 * t]     = a[t];
            rgba[4 * t + 1] = f.codec == GpuCodec::bc5 ? b[t] : 0.0f;
            rgba[4 * t + 2] = 0.0f;
            rgba[4 * t + 3] = 1.0f;
        }
        break;
    case GpuCodec::bc7: {
        uint8_t px[64];
        decode_bc7_block(block, px); // the reserved mode decodes as zeros
        for (int i = 0; i < 64; ++i)
            rgba[i] = px[i] / 255.0f;
        break;
    }
    case GpuCodec::bc6h: {
        float px[48];
        if (!decode_bc6h_block(block, f.name == "bc6h-signed", px))
            throw Error("", "a BC6H block of a reserved mode");
        for (int t = 0; t < 16; ++t) {
            for (int c = 0; c < 3; ++c)
                rgba[4 * t + c] = px[3 * t + c];
            rgba[4 * t + 3] = 1.0f;
        }
        break;
    }
    case GpuCodec::uastc: {
        uint8_t px[64];
        if (!decode_uastc_block(block, false, px))
            throw Error("", "a UASTC block of the reserved mode or a partition it lacks");
        for (int i = 0; i < 64; ++i)
            rgba[i] = px[i] / 255.0f;
        break;
    }
    default:
        throw Error("", "texkit decodes BC1, BC3, BC4, BC5, BC6H, BC7 and UASTC blocks, not "
                            + f.name);
    }
}

} // namespace texkit
