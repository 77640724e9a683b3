// DDS headers: the legacy pixel formats (FourCC and bit masks) and DX10's.
#include <cstring>

#include "gpu/gpu_layout.h"

namespace texkit::detail::gpu_file {

namespace {

// The masks of a DDS pixel format: non-zero where the layout needs them,
// within the texel's bits, each one run of set bits.
void use_masks(Layout& l, const std::string& path, uint32_t flags, uint32_t bits,
               const uint32_t m[4])
{
    const bool alpha_only = (flags & 0x2) && !(flags & (0x40 | 0x20000));
    if (bits != 8 && bits != 16 && bits != 24 && bits != 32)
        throw Error(path, "DDS texels of " + std::to_string(bits)
                              + " bits are not supported (texkit reads 8, 16, 24 and 32-bit "
                                "masked layouts, BC1-BC7 and the DX10 formats it writes)");
    const uint64_t within = bits == 32 ? 0xFFFFFFFFull : (1ull << bits) - 1;
    const int used[4]     = { alpha_only ? 0 : 1,
                          (flags & 0x40) ? 1 : 0, // RGB: G and B too
                          (flags & 0x40) ? 1 : 0, (flags & 0x1) || alpha_only ? 1 : 0 };
    // Luminance with a green mask is luminance-alpha in some writers' eyes,
    // R8G8 in others': take G as given when it is set.
    for (int c = 0; c < 4; ++c) {
        uint32_t mask = m[c];
        if (!used[c] && !(c == 1 && (flags & 0x20000) && mask))
            continue;
        if (mask == 0)
            throw Error(path, std::string("its DDS pixel format has a zero ") + "RGBA"[c]
                                  + " mask: the file is damaged");
        if (mask & ~within)
            throw Error(path, std::string("its DDS ") + "RGBA"[c]
                                  + " mask reaches past the texel's " + std::to_string(bits)
                                  + " bits: the file is damaged");
        int shift = 0;
        while (!(mask >> shift & 1))
            ++shift;
        const uint64_t run = uint64_t(mask) >> shift;
        if (run & (run + 1))
            throw Error(path, std::string("its DDS ") + "RGBA"[c]
                                  + " mask is not one run of bits: the file is damaged");
        l.mask[c] = { mask, shift, double(run) };
    }
    if (alpha_only) { // an alpha-only layout: A in the first place
        l.mask[0] = l.mask[3];
        l.mask[3] = {};
    }
    l.decode      = Decode::masks;
    l.mask_bytes  = int(bits / 8);
    l.block_bytes = l.mask_bytes;
}

} // namespace

Layout parse_dds(const std::vector<unsigned char>& b, const std::string& path,
                 const Limits& limits)
{
    if (b.size() < 128 || u32_at(b, 4) != 124 || u32_at(b, 76) != 32)
        throw Error(path, "its DDS header is cut short or damaged (" + std::to_string(b.size())
                              + " bytes)");
    Layout l;
    const uint32_t flags    = u32_at(b, 8);
    l.height                = int(std::min<uint32_t>(u32_at(b, 12), 1u << 30));
    l.width                 = int(std::min<uint32_t>(u32_at(b, 16), 1u << 30));
    const uint32_t pitch    = u32_at(b, 20);
    const uint32_t depth    = u32_at(b, 24);
    const uint32_t mips     = u32_at(b, 28);
    l.levels                = int(std::min<uint32_t>(std::max<uint32_t>(mips, 1), 1u << 30));
    l.claimed_levels        = mips;
    const uint32_t pf_flags = u32_at(b, 80), fourcc = u32_at(b, 84), bits = u32_at(b, 88);
    const uint32_t masks[4] = { u32_at(b, 92), u32_at(b, 96), u32_at(b, 100), u32_at(b, 104) };
    const uint32_t caps2    = u32_at(b, 112);
    if ((caps2 & 0x200000) || ((flags & 0x800000) && depth > 1))
        throw Error(path, "is a volume DDS texture; texkit reads 2D textures and cube maps");
    if (caps2 & 0x200) {
        if ((caps2 & 0xFC00) != 0xFC00)
            throw Error(path, "is a DDS cube map without all six faces; texkit reads whole "
                              "cube maps");
        l.faces = 6;
    }
    std::size_t data = 128;
    if (pf_flags & 0x4) { // FourCC
        switch (fourcc) {
        case 0x31545844u:
            use_table(l, gpu_format("bc1"));
            l.what = "DDS DXT1";
            break;
        case 0x32545844u:
        case 0x33545844u:
            l.decode        = Decode::bc2;
            l.premultiplied = fourcc == 0x32545844u;
            l.block_w = l.block_h = 4;
            l.block_bytes         = 16;
            l.what                = fourcc == 0x32545844u ? "DDS DXT2" : "DDS DXT3";
            break;
        case 0x34545844u:
        case 0x35545844u:
            use_table(l, gpu_format("bc3"));
            l.premultiplied = fourcc == 0x34545844u;
            l.what          = l.premultiplied ? "DDS DXT4" : "DDS DXT5";
            break;
        case 0x31495441u:
        case 0x55344342u:
            use_table(l, gpu_format("bc4"));
            l.what = "DDS BC4";
            break;
        case 0x32495441u:
        case 0x55354342u:
            use_table(l, gpu_format("bc5"));
            l.what = "DDS BC5";
            break;
        case 113:
            use_table(l, gpu_format("rgba16f"));
            l.what = "DDS A16B16G16R16F";
            break;
        case 116:
            use_table(l, gpu_format("rgba32f"));
            l.what = "DDS A32B32G32R32F";
            break;
        case 111:
            use_table(l, gpu_format("r16f"));
            l.what = "DDS R16F";
            break;
        case 112:
            use_table(l, gpu_format("rg16f"));
            l.what = "DDS G16R16F";
            break;
        case 0x30315844u: { // "DX10"
            if (b.size() < 148)
                throw Error(path, "its DDS DX10 header is cut short: the file is damaged");
            data                = 148;
            const uint32_t dxgi = u32_at(b, 128), dim = u32_at(b, 132), misc = u32_at(b, 136),
                           array = u32_at(b, 140);
            if (dim != 3)
                throw Error(path, "is a DDS resource of dimension " + std::to_string(dim)
                                      + "; texkit reads 2D textures (3)");
            if (array > 1)
                throw Error(path, "is a DDS array of " + std::to_string(array)
                                      + " textures; texkit reads single textures");
            if (misc & 0x4)
                l.faces = 6;
            const GpuFormat* f = by_dxgi(dxgi);
            if (dxgi == 74 || dxgi == 75) { // BC2
                l.decode  = Decode::bc2;
                l.block_w = l.block_h = 4;
                l.block_bytes         = 16;
                l.what                = "DDS BC2";
                break;
            }
            if (dxgi == 87 || dxgi == 91) { // B8G8R8A8 as masks
                const uint32_t bgra[4] = { 0x00FF0000u, 0x0000FF00u, 0x000000FFu, 0xFF000000u };
                use_masks(l, path, 0x41, 32, bgra);
                l.what = "DDS B8G8R8A8";
                break;
            }
            if (!f)
                throw Error(path, "is a DDS of DXGI format " + std::to_string(dxgi)
                                      + ", which texkit does not read (it reads BC1-BC7, "
                                        "8-bit, half and float RGBA/RG/R and packed floats)");
            use_table(l, *f);
            l.what = "DDS " + f->name;
            break;
        }
        default:
            throw Error(path, "is a DDS of FourCC " + fourcc_text(fourcc)
                                  + ", which texkit does not read (DXT1-5, ATI1/2, BC4/5, "
                                    "DX10 and masked RGB, luminance and alpha layouts)");
        }
    } else if (pf_flags & (0x40 | 0x20000 | 0x2)) {
        use_masks(l, path, pf_flags, bits, masks);
        l.what = "DDS " + std::to_string(bits) + "-bit masked";
    } else {
        throw Error(path, "its DDS pixel format names no layout (flags "
                              + std::to_string(pf_flags) + "): the file is damaged");
    }
    check_size(path, l, limits, "DDS");
    // Uncompressed layouts' pitch, where given, is one tight row.
    if (l.block_w == 1 && (flags & 0x8) && pitch != 0
        && uint64_t(pitch) != uint64_t(l.width) * uint64_t(l.block_bytes))
        throw Error(path, "its DDS pitch of " + std::to_string(pitch)
                              + " bytes is not a row of " + std::to_string(l.width)
                              + " texels of " + std::to_string(l.block_bytes)
                              + " bytes: the file is damaged");
    uint64_t chain = 0;
    for (int lv = 0; lv < l.levels; ++lv)
        chain += level_bytes(l, lv);
    const uint64_t need = chain * uint64_t(l.faces);
    if (need > b.size() - data)
        throw Error(path, "is cut short: its " + l.what + " header claims "
                              + std::to_string(l.faces) + " face(s) of "
                              + std::to_string(l.levels) + " level(s), " + std::to_string(need)
                              + " bytes, but " + std::to_string(b.size() - data)
                              + " follow the header");
    for (int f = 0; f < l.faces; ++f)
        l.level0.push_back(data + uint64_t(f) * chain);
    return l;
}

} // namespace texkit::detail::gpu_file
