// GPU texel formats: what each stores, how its texels are packed, and the
// block decoders texkit checks its encoders with.
//
// Every format takes texels as 4 floats (R, G, B, A) in the encoding it
// stores: sRGB formats want sRGB-encoded colour (alpha stays linear), the
// rest linear values or plain data. gpu_texels() makes those from an Image.
// Uncompressed formats are packed here; BC1-BC7 are encoded by texkit's
// own encoders (bc_encode.h, run block by block in the I/O layer's
// gpu.cpp) and ASTC by libastcenc there, and the BC formats decoded here
// for tests and quality figures.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "texkit/core/image.h"
#include "texkit/core/math.h"

namespace texkit {

enum class GpuCodec {
    raw,   // one texel per "block", packed by pack_texels
    bc1,   // 4x4 RGB, 4 bits per texel
    bc3,   // 4x4 RGBA, 8 bits per texel (BC1 colour + BC4 alpha)
    bc4,   // 4x4 one channel, 4 bits per texel
    bc5,   // 4x4 two channels, 8 bits per texel (two BC4 blocks)
    bc7,   // 4x4 RGBA, 8 bits per texel (texkit writes modes 6 and 1)
    bc6h,  // 4x4 RGB half floats, 8 bits per texel (texkit writes mode 11)
    astc,  // 4x4 to 12x12, 128 bits per block (libastcenc)
    uastc, // Basis Universal's UASTC 4x4, 128 bits per block (texkit's encoder)
};

enum class RawLayout {
    none,       // block compressed
    unorm8,     // 8-bit unsigned normalised per component
    half,       // 16-bit float per component
    float32,    // 32-bit float per component
    r11g11b10f, // packed unsigned floats, 32 bits a texel
    rgb9e5,     // shared-exponent unsigned floats, 32 bits a texel
};

struct GpuFormat {
    std::string name; // --gpu-format's name: "bc1-srgb", "astc-6x6-hdr", ...
    GpuCodec codec;
    RawLayout raw;
    int components; // channels stored: 1 (R), 2 (RG), 3 (RGB) or 4 (RGBA)
    int block_w;    // texels a block covers (1x1 for raw formats)
    int block_h;
    int block_bytes;      // bytes a block (a texel for raw formats) takes
    bool srgb;            // colour stored with the sRGB transfer (alpha linear)
    bool hdr;             // holds values over 1 (float formats, ASTC HDR)
    uint32_t vk_format;   // VkFormat, for KTX2
    uint32_t dxgi_format; // DXGI_FORMAT for DDS; 0 = DDS cannot hold it
    int type_size;        // KTX2 typeSize: bytes of the unit of endianness
    double bits_per_texel() const { return 8.0 * block_bytes / (block_w * block_h); }
};

// Every format, in the order help lists them.
const std::vector<GpuFormat>& gpu_formats();
// The format of that name; a usage Error listing every name otherwise.
const GpuFormat& gpu_format(const std::string& name);
// The names, space-separated, ASTC sizes folded ("astc-WxH[-srgb|-hdr]").
std::string gpu_format_choices();

// Blocks across and down a width x height level, and its bytes.
int blocks_across(const GpuFormat& f, int width);
int blocks_down(const GpuFormat& f, int height);
uint64_t gpu_level_bytes(const GpuFormat& f, int width, int height);

// The texels of `img` (linear light, or data) as the format stores them:
// width*height*4 floats, RGBA. One channel fills R (and G, B for RGB
// formats: grey); two are R,G for RG formats, grey and alpha for RGBA ones
// when the second is alpha; a missing alpha is 1 (uastc-normal: the first
// channel, X, in R, G and B, the second, Y, in A). sRGB formats get the
// sRGB transfer on R, G, B. Throws Error when `img` has over 4 channels.
LargeVector<float> gpu_texels(const Image& img, const GpuFormat& f);
// The same for rows [y0, y1) only.
LargeVector<float> gpu_texels(const Image& img, const GpuFormat& f, int y0, int y1);

// Packs n texels (4 floats each, stored encoding) of a raw format: unorm8
// rounds to nearest and clamps; floats round to nearest even; the packed
// unsigned floats clamp negatives to 0 and overflow to their maximum.
void pack_texels(const GpuFormat& f, const float* rgba, std::size_t n, uint8_t* out);
// The inverse: n texels of a raw format to 4 floats each (missing
// components 0, missing alpha 1).
void unpack_texels(const GpuFormat& f, const uint8_t* in, std::size_t n, float* rgba);

// Decodes one block of BC1, BC3, BC4 or BC5 to 16 texels, RGBA floats in
// [0, 1] (BC4: R, G = B = 0; BC5: R, G, B = 0; alpha 1 but BC3's), the
// values the D3D and Vulkan specifications give; BC7 and BC6H blocks of
// every mode (BC6H's floats as they are); UASTC blocks as Basis
// Universal's transcoder unpacks them to RGBA32. Throws Error for other
// codecs.
void decode_bc_block(const GpuFormat& f, const uint8_t* block, float rgba[64]);

// (IEEE half floats, float_to_half and half_to_float: texkit/core/math.h.)

} // namespace texkit
