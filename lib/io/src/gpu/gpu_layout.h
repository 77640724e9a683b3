// What DDS and KTX2 headers say about their levels, parsed (dds_read.cpp,
// ktx2_read.cpp) before gpu_read.cpp decodes anything, and the little-endian
// and size checks both parsers share.
#pragma once

#include <algorithm>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "texkit/algo/gpu/gpu_format.h"
#include "texkit/core/error.h"
#include "texkit/io/options.h"

namespace texkit::detail::gpu_file {

inline uint32_t u32_at(const std::vector<unsigned char>& b, std::size_t at)
{
    return uint32_t(b[at]) | uint32_t(b[at + 1]) << 8 | uint32_t(b[at + 2]) << 16
           | uint32_t(b[at + 3]) << 24;
}

inline uint64_t u64_at(const std::vector<unsigned char>& b, std::size_t at)
{
    return uint64_t(u32_at(b, at)) | uint64_t(u32_at(b, at + 4)) << 32;
}

// How a level's bytes become texels, beyond the formats texkit writes.
enum class Decode {
    table, // a GpuFormat of gpu_formats(): its blocks or packed texels
    bc2,   // DXT2/DXT3: BC1 colour (four colours) and 4-bit alpha
    masks, // DDS bit masks: 8 to 32 bits a texel
};

// One channel of a masked DDS texel: its mask, shift and largest value.
struct MaskChannel {
    uint32_t mask = 0;
    int shift     = 0;
    double max    = 1;
};

struct Layout {
    Decode decode          = Decode::table;
    const GpuFormat* table = nullptr;
    bool premultiplied     = false; // DXT2, DXT4: colour times alpha
    int mask_bytes         = 0;     // bytes a masked texel takes
    MaskChannel mask[4];            // R, G, B, A (mask 0: absent)
    int width = 0, height = 0, faces = 1, levels = 1;
    uint32_t claimed_levels = 1; // as the header says (levels is clamped)
    int block_w = 1, block_h = 1, block_bytes = 0;
    std::vector<uint64_t> level0; // each face's level 0, its first byte
    // A supercompressed KTX2's level 0, decompressed: level0 is then into it.
    std::vector<unsigned char> unpacked;
    std::string what; // "DDS BC7", for messages
};

inline uint64_t level_bytes(const Layout& l, int level)
{
    const uint64_t w = std::max(1, l.width >> level), h = std::max(1, l.height >> level);
    return (w + uint64_t(l.block_w) - 1) / uint64_t(l.block_w)
           * ((h + uint64_t(l.block_h) - 1) / uint64_t(l.block_h)) * uint64_t(l.block_bytes);
}

inline int max_levels(int w, int h)
{
    int n = 1;
    for (int s = std::max(w, h); s > 1; s >>= 1)
        ++n;
    return n;
}

inline void check_size(const std::string& path, const Layout& l, const Limits& limits,
                       const char* container)
{
    if (l.width < 1 || l.height < 1)
        throw Error(path, std::string("its ") + container + " header gives a size of "
                              + std::to_string(l.width) + "x" + std::to_string(l.height)
                              + ": the file is damaged");
    if (l.width > limits.max_dimension || l.height > limits.max_dimension)
        throw Error(path, "image is " + std::to_string(l.width) + "x" + std::to_string(l.height)
                              + ", larger than the limit of "
                              + std::to_string(limits.max_dimension) + " texels per side");
    if (l.levels < 1 || l.levels > max_levels(l.width, l.height))
        throw Error(path, std::string("its ") + container + " header claims "
                              + std::to_string(l.claimed_levels) + " MIP levels; a "
                              + std::to_string(l.width) + "x" + std::to_string(l.height)
                              + " texture has at most "
                              + std::to_string(max_levels(l.width, l.height))
                              + ": the file is damaged");
}

inline const GpuFormat* by_dxgi(uint32_t dxgi)
{
    for (const GpuFormat& f : gpu_formats())
        if (f.dxgi_format == dxgi)
            return &f;
    return nullptr;
}

inline const GpuFormat* by_vk(uint32_t vk)
{
    for (const GpuFormat& f : gpu_formats())
        if (f.vk_format == vk)
            return &f;
    return nullptr;
}

inline std::string fourcc_text(uint32_t c)
{
    std::string s;
    for (int i = 0; i < 4; ++i) {
        char ch = char(c >> (8 * i));
        s += ch >= 32 && ch < 127 ? std::string(1, ch) : "\\x" + std::to_string(uint8_t(ch));
    }
    return "'" + s + "'";
}

inline void use_table(Layout& l, const GpuFormat& f)
{
    l.table       = &f;
    l.block_w     = f.block_w;
    l.block_h     = f.block_h;
    l.block_bytes = f.block_bytes;
}

// Every header field checked against the file's size before anything is
// allocated; an Error naming `path` otherwise.
Layout parse_dds(const std::vector<unsigned char>& b, const std::string& path,
                 const Limits& limits);
// `colorspace` and `attributes` from the DFD's transfer function and the
// key/value data.
Layout parse_ktx2(const std::vector<unsigned char>& b, const std::string& path,
                  const Limits& limits, std::string& colorspace,
                  std::map<std::string, std::string>& attributes);

} // namespace texkit::detail::gpu_file
