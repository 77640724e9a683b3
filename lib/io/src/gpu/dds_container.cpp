// The bytes of DDS files: the legacy header where it names the format,
// DX10's otherwise.
#include <algorithm>
#include <cstring>
#include <numeric>

#include "texkit/core/error.h"

#include "bytes.h"
#include "gpu/gpu_container.h"

namespace texkit::detail {

ContainerLayout dds_layout(const GpuTexture& t, int level_count)
{
    const GpuFormat& f = *t.format;
    if (f.dxgi_format == 0)
        throw usage_error("DDS cannot hold " + f.name + "; write a .ktx2");
    // Formats every DDS reader knows from the legacy header (OpenImageIO
    // 2.4's reader takes the DX10 header only for BC4, BC5, BC6H and BC7).
    uint32_t fourcc   = 0;
    uint32_t masks[4] = {}, mask_flags = 0, mask_bits = 0;
    switch (f.codec) {
    case GpuCodec::bc1: fourcc = f.srgb ? 0 : 0x31545844u; break; // "DXT1"
    case GpuCodec::bc3: fourcc = f.srgb ? 0 : 0x35545844u; break; // "DXT5"
    case GpuCodec::bc4: fourcc = 0x31495441u; break;              // "ATI1"
    case GpuCodec::bc5: fourcc = 0x32495441u; break;              // "ATI2"
    default:
        if (f.name == "rgba8") {
            mask_flags = 0x40 | 0x1; // RGB with alpha
            mask_bits  = 32;
            masks[0]   = 0x000000FFu;
            masks[1]   = 0x0000FF00u;
            masks[2]   = 0x00FF0000u;
            masks[3]   = 0xFF000000u;
        } else if (f.name == "r8") {
            mask_flags = 0x20000; // luminance
            mask_bits  = 8;
            masks[0]   = 0xFFu;
        }
        break;
    }
    const bool rgba_masks = mask_flags != 0;
    const bool dx10       = fourcc == 0 && !rgba_masks;
    const bool compressed = f.codec != GpuCodec::raw;
    const uint32_t levels = uint32_t(level_count);
    Bytes b;
    b.u32(0x20534444u); // "DDS "
    b.u32(124);
    uint32_t flags =
        0x1 | 0x2 | 0x4 | 0x1000 | 0x20000; // caps, height, width, pixel format, mips
    flags |= compressed ? 0x80000 : 0x8;    // linear size : pitch
    b.u32(flags);
    b.u32(uint32_t(t.height));
    b.u32(uint32_t(t.width));
    b.u32(compressed ? uint32_t(gpu_level_bytes(f, t.width, t.height))
                     : uint32_t(t.width) * uint32_t(f.block_bytes));
    b.u32(0); // depth
    b.u32(levels);
    for (int i = 0; i < 11; ++i)
        b.u32(0);
    // DDS_PIXELFORMAT
    b.u32(32);
    if (rgba_masks) {
        b.u32(mask_flags);
        b.u32(0);
        b.u32(mask_bits);
        for (uint32_t m : masks)
            b.u32(m);
    } else {
        b.u32(0x4);                         // FourCC
        b.u32(dx10 ? 0x30315844u : fourcc); // "DX10"
        for (int i = 0; i < 5; ++i)
            b.u32(0);
    }
    uint32_t caps = 0x1000; // texture
    if (levels > 1)
        caps |= 0x8 | 0x400000; // complex, mipmap
    if (t.faces == 6)
        caps |= 0x8;
    b.u32(caps);
    b.u32(t.faces == 6 ? 0x200u | 0xFC00u : 0u); // cube map with all six faces
    b.u32(0);
    b.u32(0);
    b.u32(0);
    if (dx10) {
        b.u32(f.dxgi_format);
        b.u32(3);                        // TEXTURE2D
        b.u32(t.faces == 6 ? 0x4u : 0u); // TEXTURECUBE
        b.u32(1);                        // array size
        b.u32(0);                        // alpha mode unknown
    }
    ContainerLayout out;
    out.offsets.assign(levels, std::vector<uint64_t>(std::size_t(t.faces)));
    uint64_t at = b.v.size();
    for (int face = 0; face < t.faces; ++face)
        for (uint32_t l = 0; l < levels; ++l) {
            out.offsets[l][std::size_t(face)] = at;
            at += gpu_level_bytes(f, std::max(1, t.width >> l), std::max(1, t.height >> l));
        }
    out.header = std::move(b.v);
    out.size   = at;
    return out;
}

} // namespace texkit::detail
