#include "gpu/gpu_read.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>

#include <astcenc.h>
#include <sys/stat.h>
#include <zstd.h>

#include "texkit/algo/gpu/gpu_format.h"
#include "texkit/core/error.h"

namespace texkit::detail {

namespace {

uint32_t u32_at(const std::vector<unsigned char>& b, std::size_t at)
{
    return uint32_t(b[at]) | uint32_t(b[at + 1]) << 8 | uint32_t(b[at + 2]) << 16
           | uint32_t(b[at + 3]) << 24;
}

uint64_t u64_at(const std::vector<unsigned char>& b, std::size_t at)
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

uint64_t level_bytes(const Layout& l, int level)
{
    const uint64_t w = std::max(1, l.width >> level), h = std::max(1, l.height >> level);
    return (w + uint64_t(l.block_w) - 1) / uint64_t(l.block_w)
           * ((h + uint64_t(l.block_h) - 1) / uint64_t(l.block_h)) * uint64_t(l.block_bytes);
}

int max_levels(int w, int h)
{
    int n = 1;
    for (int s = std::max(w, h); s > 1; s >>= 1)
        ++n;
    return n;
}

void check_size(const std::string& path, const Layout& l, const Limits& limits,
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

const GpuFormat* by_dxgi(uint32_t dxgi)
{
    for (const GpuFormat& f : gpu_formats())
        if (f.dxgi_format == dxgi)
            return &f;
    return nullptr;
}

const GpuFormat* by_vk(uint32_t vk)
{
    for (const GpuFormat& f : gpu_formats())
        if (f.vk_format == vk)
            return &f;
    return nullptr;
}

std::string fourcc_text(uint32_t c)
{
    std::string s;
    for (int i = 0; i < 4; ++i) {
        char ch = char(c >> (8 * i));
        s += ch >= 32 && ch < 127 ? std::string(1, ch) : "\\x" + std::to_string(uint8_t(ch));
    }
    return "'" + s + "'";
}

void use_table(Layout& l, const GpuFormat& f)
{
    l.table       = &f;
    l.block_w     = f.block_w;
    l.block_h     = f.block_h;
    l.block_bytes = f.block_bytes;
}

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

Layout parse_ktx2(const std::vector<unsigned char>& b, const std::string& path,
                  const Limits& limits, std::string& colorspace,
                  std::map<std::string, std::string>& attributes)
{
    if (b.size() < 80)
        throw Error(path, "its KTX2 header is cut short (" + std::to_string(b.size())
                              + " bytes): the file is damaged");
    Layout l;
    const uint32_t vk    = u32_at(b, 12);
    l.width              = int(std::min<uint32_t>(u32_at(b, 20), 1u << 30));
    l.height             = int(std::min<uint32_t>(u32_at(b, 24), 1u << 30));
    const uint32_t depth = u32_at(b, 28), layers = u32_at(b, 32), faces = u32_at(b, 36);
    const uint32_t levels = u32_at(b, 40), scheme = u32_at(b, 44);
    l.levels         = int(std::min<uint32_t>(std::max<uint32_t>(levels, 1), 1u << 30));
    l.claimed_levels = levels;
    if (depth > 0)
        throw Error(path, "is a KTX2 volume texture; texkit reads 2D textures and cube maps");
    if (layers > 1)
        throw Error(path, "is a KTX2 array of " + std::to_string(layers)
                              + " layers; texkit reads single textures");
    if (faces != 1 && faces != 6)
        throw Error(path, "its KTX2 header claims " + std::to_string(faces)
                              + " faces (1 or 6 are possible): the file is damaged");
    l.faces = int(faces);
    if (scheme != 0 && scheme != 2)
        throw Error(path, "is a supercompressed KTX2 (scheme " + std::to_string(scheme)
                              + "); texkit reads uncompressed and Zstandard (2) KTX2 levels");
    if (vk == 0)
        throw Error(path, "is a KTX2 of VK_FORMAT_UNDEFINED (Basis Universal); texkit "
                          "does not read it");
    const GpuFormat* f = by_vk(vk);
    if (!f)
        throw Error(path, "is a KTX2 of VkFormat " + std::to_string(vk)
                              + ", which texkit does not read (it reads the formats it "
                                "writes: see --gpu-format in mkmip(1))");
    use_table(l, *f);
    l.what = "KTX2 " + f->name;
    check_size(path, l, limits, "KTX2");
    const uint64_t index_end = 80 + 24 * uint64_t(l.levels);
    if (index_end > b.size())
        throw Error(path, "its KTX2 level index is cut short: the file is damaged");
    const uint64_t lv0_at = u64_at(b, 80), lv0_len = u64_at(b, 88), lv0_raw = u64_at(b, 96);
    const uint64_t expect = level_bytes(l, 0) * uint64_t(l.faces);
    if (scheme == 2) { // Zstandard: level 0 decompressed to exactly its size
        if (lv0_raw != expect)
            throw Error(path, "its KTX2 level 0 claims " + std::to_string(lv0_raw)
                                  + " bytes uncompressed where " + std::to_string(l.width) + "x"
                                  + std::to_string(l.height) + " " + f->name + " needs "
                                  + std::to_string(expect) + ": the file is damaged");
        if (lv0_at > b.size() || lv0_len > b.size() - lv0_at)
            throw Error(path, "is cut short: its KTX2 level 0 lies past the file's "
                                  + std::to_string(b.size()) + " bytes");
        l.unpacked.resize(std::size_t(expect));
        const std::size_t got = ZSTD_decompress(l.unpacked.data(), l.unpacked.size(),
                                                b.data() + lv0_at, std::size_t(lv0_len));
        if (ZSTD_isError(got) || got != expect)
            throw Error(path,
                        std::string("its KTX2 level 0 does not decompress (Zstandard: ")
                            + (ZSTD_isError(got) ? ZSTD_getErrorName(got) : "a wrong size")
                            + "): the file is damaged");
        for (int face = 0; face < l.faces; ++face)
            l.level0.push_back(uint64_t(face) * level_bytes(l, 0));
    } else if (lv0_len != expect || lv0_raw != expect)
        throw Error(path, "its KTX2 level 0 holds " + std::to_string(lv0_len) + " bytes where "
                              + std::to_string(l.width) + "x" + std::to_string(l.height) + " "
                              + f->name + " needs " + std::to_string(expect)
                              + ": the file is damaged");
    if (scheme == 0) {
        if (lv0_at > b.size() || lv0_len > b.size() - lv0_at)
            throw Error(path, "is cut short: its KTX2 level 0 lies past the file's "
                                  + std::to_string(b.size()) + " bytes");
        for (int face = 0; face < l.faces; ++face)
            l.level0.push_back(lv0_at + uint64_t(face) * level_bytes(l, 0));
    }
    // The colour transfer from the data format descriptor, when there is one.
    colorspace            = f->srgb ? "sRGB" : "linear";
    const uint64_t dfd_at = u32_at(b, 48), dfd_len = u32_at(b, 52);
    if (dfd_len >= 16 && dfd_at <= b.size() && dfd_len <= b.size() - dfd_at) {
        const uint32_t transfer = (u32_at(b, std::size_t(dfd_at) + 12) >> 16) & 0xFF;
        if (transfer == 2)
            colorspace = "sRGB";
    }
    // texkit's own keys (texkit:convention, texkit:roughness ...).
    const uint64_t kvd_at = u32_at(b, 56), kvd_len = u32_at(b, 60);
    if (kvd_at <= b.size() && kvd_len <= b.size() - kvd_at) {
        uint64_t p = kvd_at, end = kvd_at + kvd_len;
        while (p + 4 <= end) {
            const uint64_t n = u32_at(b, std::size_t(p));
            if (n > end - p - 4)
                break;
            const char* kv            = reinterpret_cast<const char*>(b.data() + p + 4);
            const std::size_t key_len = strnlen(kv, std::size_t(n));
            if (key_len < n) {
                std::string key(kv, key_len);
                std::string value(kv + key_len + 1, std::size_t(n - key_len - 1));
                while (!value.empty() && value.back() == '\0')
                    value.pop_back();
                if (key.rfind("texkit:", 0) == 0)
                    attributes[key] = value;
            }
            p += 4 + (n + 3) / 4 * 4;
        }
    }
    return l;
}

bool has_srgb_twin(const GpuFormat& f)
{
    for (const GpuFormat& g : gpu_formats())
        if (g.srgb && g.codec == f.codec && g.raw == f.raw && g.components == f.components)
            return true;
    return false;
}

// BC1's three-colour mode (c0 <= c1) makes index 3 transparent black.
bool bc1_transparent(const unsigned char* b, int t)
{
    return (b[0] | b[1] << 8) <= (b[2] | b[3] << 8) && (b[4 + t / 4] >> (2 * (t % 4)) & 3) == 3;
}

class GpuFileReader : public codec::Reader {
public:
    // `bytes`: the file, held by the caller (`owned` empty) or moved into
    // `owned` (then bytes points at it).
    GpuFileReader(std::vector<unsigned char> owned, const std::vector<unsigned char>* bytes,
                  const std::string& path, const std::string& format, const Limits& limits)
        : owned_(std::move(owned)), bytes_(bytes ? *bytes : owned_), path_(path)
    {
        std::string colorspace;
        std::map<std::string, std::string> attributes;
        layout_             = format == "dds" ? parse_dds(bytes_, path, limits)
                                              : parse_ktx2(bytes_, path, limits, colorspace, attributes);
        const Layout& l     = layout_;
        header_.width       = l.width;
        header_.height      = l.height * l.faces;
        header_.format_name = format;
        header_.attributes  = attributes;
        // A cube map is sampled with world directions (texkit's gl) unless
        // texkit said otherwise (texkit:convention threejs).
        if (l.faces == 6 && !header_.attributes.count("texkit:convention")) {
            header_.attributes["texkit:convention"] = "gl";
            header_.attributes["texkit:frame"]      = "a GPU cube map";
        }
        int channels = 4;
        if (l.decode == Decode::table) {
            channels = l.table->components;
            if (l.table->codec == GpuCodec::bc1 && bc1_has_transparency())
                channels = 4;
            header_.format = !l.table->hdr                        ? DataFormat::uint8
                             : l.table->raw == RawLayout::float32 ? DataFormat::float32
                                                                  : DataFormat::half;
            // DDS: a DX10 format says sRGB or not; a legacy FourCC cannot
            // (DXT1, DXT5: untagged, the 8-bit default); formats with no sRGB
            // twin (BC4, BC5, the floats) hold data or linear values.
            if (colorspace.empty()) {
                const bool legacy = u32_at(bytes_, 84) != 0x30315844u;
                colorspace        = l.table->srgb                       ? "sRGB"
                                    : legacy && has_srgb_twin(*l.table) ? ""
                                                                        : "linear";
            }
        } else if (l.decode == Decode::masks) {
            channels = 0;
            while (channels < 4 && l.mask[channels].mask)
                ++channels;
            if (l.mask[3].mask && channels < 4) { // luminance/alpha: L and A
                l_alpha_ = true;
                channels = 2;
            }
            header_.format = DataFormat::uint8;
            for (const MaskChannel& m : l.mask)
                if (m.mask && m.max > 255)
                    header_.format = DataFormat::uint16;
        } else {
            header_.format = DataFormat::uint8;
        }
        header_.channels            = channels;
        header_.colorspace          = colorspace;
        header_.alpha_channel       = channels == 4 || l_alpha_ ? channels - 1 : -1;
        static const char* names4[] = { "R", "G", "B", "A" };
        for (int c = 0; c < channels; ++c)
            header_.channel_names.push_back(l_alpha_ && c == 1 ? "A" : names4[c]);
    }

    const codec::Header& header() const override { return header_; }

    void read(float* dst) override
    {
        const Layout& l = layout_;
        const int C     = header_.channels;
        std::vector<float> face(std::size_t(l.width) * std::size_t(l.height) * 4);
        for (int f = 0; f < l.faces; ++f) {
            decode_face(level_base() + l.level0[std::size_t(f)], face.data());
            float* out = dst
                         + std::size_t(f) * std::size_t(l.width) * std::size_t(l.height)
                               * std::size_t(C);
            for (std::size_t i = 0; i < std::size_t(l.width) * std::size_t(l.height); ++i) {
                const float* p = &face[4 * i];
                if (l_alpha_) {
                    out[2 * i]     = p[0];
                    out[2 * i + 1] = p[3];
                    continue;
                }
                for (int c = 0; c < C; ++c)
                    out[std::size_t(C) * i + std::size_t(c)] = p[c];
            }
        }
    }

private:
    std::vector<unsigned char> owned_;
    const std::vector<unsigned char>& bytes_;
    // Where level0's offsets point: the file, or its decompressed level 0.
    const unsigned char* level_base() const
    {
        return layout_.unpacked.empty() ? bytes_.data() : layout_.unpacked.data();
    }
    std::string path_;
    Layout layout_;
    codec::Header header_;
    bool l_alpha_ = false;

    // Any BC1 block in three-colour mode that uses index 3 (transparent).
    bool bc1_has_transparency() const
    {
        const Layout& l  = layout_;
        const uint64_t n = level_bytes(l, 0) / 8;
        for (int f = 0; f < l.faces; ++f) {
            const unsigned char* b = level_base() + l.level0[std::size_t(f)];
            for (uint64_t i = 0; i < n; ++i, b += 8)
                for (int t = 0; t < 16; ++t)
                    if (bc1_transparent(b, t))
                        return true;
        }
        return false;
    }

    // One face's level 0 as RGBA floats, row by row.
    void decode_face(const unsigned char* src, float* rgba) const
    {
        const Layout& l     = layout_;
        const std::size_t W = std::size_t(l.width), H = std::size_t(l.height);
        if (l.decode == Decode::masks) {
            for (std::size_t i = 0; i < W * H; ++i, src += l.mask_bytes) {
                uint32_t v = 0;
                for (int k = 0; k < l.mask_bytes; ++k)
                    v |= uint32_t(src[k]) << (8 * k);
                for (int c = 0; c < 4; ++c) {
                    const MaskChannel& m = l.mask[c];
                    rgba[4 * i + std::size_t(c)] =
                        m.mask ? float(double((v & m.mask) >> m.shift) / m.max)
                               : (c == 3 ? 1.0f : 0.0f);
                }
                if (l.mask[0].mask && !l.mask[1].mask && !l.mask[2].mask)
                    rgba[4 * i + 1] = rgba[4 * i + 2] = rgba[4 * i]; // luminance
            }
            return;
        }
        const GpuFormat* f = l.table;
        if (f && f->codec == GpuCodec::raw) {
            unpack_texels(*f, src, W * H, rgba);
            return;
        }
        if (f && f->codec == GpuCodec::astc) {
            decode_astc(src, rgba);
            return;
        }
        const std::size_t bw = (W + 3) / 4, bh = (H + 3) / 4;
        const GpuFormat& bc3 = gpu_format("bc3"); // BC2's colour half, below
        float px[64];
        for (std::size_t by = 0; by < bh; ++by)
            for (std::size_t bx = 0; bx < bw; ++bx, src += l.block_bytes) {
                if (l.decode == Decode::bc2) {
                    // BC2's colour half is read as BC3's (four colours always).
                    uint8_t as_bc3[16] = { 255, 255 };
                    std::memcpy(as_bc3 + 8, src + 8, 8);
                    decode_bc_block(bc3, as_bc3, px);
                    for (int t = 0; t < 16; ++t)
                        px[4 * t + 3] = float(src[t / 2] >> (4 * (t % 2)) & 15) / 15.0f;
                } else {
                    decode_bc_block(*f, src, px);
                    for (int t = 0; f->codec == GpuCodec::bc1 && t < 16; ++t)
                        if (bc1_transparent(src, t))
                            px[4 * t + 3] = 0.0f;
                }
                if (l.premultiplied)
                    for (int t = 0; t < 16; ++t) {
                        const float a = px[4 * t + 3];
                        for (int c = 0; c < 3; ++c)
                            px[4 * t + c] = a > 0 ? std::min(1.0f, px[4 * t + c] / a) : 0.0f;
                    }
                for (int y = 0; y < 4; ++y)
                    for (int x = 0; x < 4; ++x) {
                        const std::size_t X = 4 * bx + std::size_t(x),
                                          Y = 4 * by + std::size_t(y);
                        if (X < W && Y < H)
                            std::memcpy(&rgba[4 * (Y * W + X)], &px[4 * (4 * y + x)],
                                        4 * sizeof(float));
                    }
            }
    }

    void decode_astc(const unsigned char* src, float* rgba) const
    {
        const Layout& l         = layout_;
        const GpuFormat& f      = *l.table;
        astcenc_profile profile = f.hdr    ? ASTCENC_PRF_HDR
                                  : f.srgb ? ASTCENC_PRF_LDR_SRGB
                                           : ASTCENC_PRF_LDR;
        astcenc_config config;
        astcenc_context* ctx = nullptr;
        if (astcenc_config_init(profile, unsigned(f.block_w), unsigned(f.block_h), 1,
                                ASTCENC_PRE_FAST, ASTCENC_FLG_DECOMPRESS_ONLY, &config)
                != ASTCENC_SUCCESS
            || astcenc_context_alloc(&config, 1, &ctx) != ASTCENC_SUCCESS)
            throw Error(path_, "astcenc cannot decode " + f.name);
        void* slice = rgba;
        astcenc_image img { unsigned(l.width), unsigned(l.height), 1, ASTCENC_TYPE_F32,
                            &slice };
        const astcenc_swizzle swz { ASTCENC_SWZ_R, ASTCENC_SWZ_G, ASTCENC_SWZ_B,
                                    ASTCENC_SWZ_A };
        astcenc_error err =
            astcenc_decompress_image(ctx, src, std::size_t(level_bytes(l, 0)), &img, &swz, 0);
        astcenc_context_free(ctx);
        if (err != ASTCENC_SUCCESS)
            throw Error(path_, std::string("astcenc: ") + astcenc_get_error_string(err));
    }
};

} // namespace

std::unique_ptr<codec::Reader> open_gpu_file(const std::string& path,
                                             const std::vector<unsigned char>* memory,
                                             const std::string& format, const Limits& limits)
{
    std::vector<unsigned char> bytes;
    if (!memory) {
        struct stat st;
        if (stat(path.c_str(), &st) != 0)
            throw Error(path, std::strerror(errno));
        if (uint64_t(st.st_size) > limits.max_memory)
            throw Error(path, "the " + format + " file is larger than the memory budget; raise "
                                  + option("max-memory"));
        std::unique_ptr<FILE, int (*)(FILE*)> f(std::fopen(path.c_str(), "rb"), &std::fclose);
        if (!f)
            throw Error(path, std::strerror(errno));
        bytes.resize(std::size_t(st.st_size));
        if (std::fread(bytes.data(), 1, bytes.size(), f.get()) != bytes.size())
            throw Error(path, "cannot read: " + std::string(std::strerror(errno)));
    }
    return std::make_unique<GpuFileReader>(std::move(bytes), memory, path, format, limits);
}

} // namespace texkit::detail
