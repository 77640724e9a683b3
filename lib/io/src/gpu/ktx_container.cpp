// The bytes of KTX 2.0 (header, level index, data format descriptor,
// key/values, levels) and KTX 1.1 files.
#include <algorithm>
#include <cstring>
#include <numeric>

#include "texkit/core/error.h"

#include "bytes.h"
#include "gpu/gpu_container.h"

namespace texkit::detail {

namespace {

// KTX's key/value data (KTX2's and KTX 1's alike): each pair sorted by
// key, its byte size, key NUL value NUL, padded to 4.
void put_keys(Bytes& b, std::vector<std::pair<std::string, std::string>> keys)
{
    std::sort(keys.begin(), keys.end());
    for (const auto& kv : keys) {
        b.u32(uint32_t(kv.first.size() + 1 + kv.second.size() + 1));
        b.v.insert(b.v.end(), kv.first.begin(), kv.first.end());
        b.u8(0);
        b.v.insert(b.v.end(), kv.second.begin(), kv.second.end());
        b.u8(0);
        b.pad_to(4);
    }
}

// Khronos Data Format Specification 1.3 values.
constexpr uint32_t model_rgbsda = 1, model_bc1a = 128, model_bc3 = 130, model_bc4 = 131,
                   model_bc5 = 132, model_bc6h = 133, model_bc7 = 134, model_astc = 162,
                   model_uastc           = 166;
constexpr uint32_t primaries_unspecified = 0, primaries_bt709 = 1, transfer_linear = 1,
                   transfer_srgb = 2;
constexpr uint32_t flag_linear = 0x10, flag_exponent = 0x20, flag_signed = 0x40,
                   flag_float    = 0x80;
constexpr uint32_t channel_alpha = 15;
constexpr uint32_t one_f = 0x3F800000u, minus_one_f = 0xBF800000u;

struct Sample {
    uint32_t offset, bits, channel, lower, upper;
};

std::vector<Sample> dfd_samples(const GpuFormat& f, bool alpha, uint32_t& model)
{
    // A compressed block's sample: its bits, the whole unsigned range.
    auto whole = [](uint32_t offset, uint32_t bits, uint32_t channel) {
        return Sample { offset, bits, channel, 0, 0xFFFFFFFFu };
    };
    std::vector<Sample> s;
    switch (f.codec) {
    case GpuCodec::raw: {
        model = model_rgbsda;
        if (f.raw == RawLayout::rgb9e5) { // as dfdutils: mantissa and exponent per channel
            for (uint32_t c = 0; c < 3; ++c) {
                s.push_back({ 9 * c, 9, c, 0, 8448 });
                s.push_back({ 27, 5, c | flag_exponent, 15, 31 });
            }
            break;
        }
        if (f.raw == RawLayout::r11g11b10f) {
            const uint32_t bits[3] = { 11, 11, 10 }, at[3] = { 0, 11, 22 };
            for (uint32_t c = 0; c < 3; ++c)
                s.push_back({ at[c], bits[c], c | flag_float, 0, one_f });
            break;
        }
        const uint32_t bytes = uint32_t(f.block_bytes / f.components);
        for (uint32_t c = 0; c < uint32_t(f.components); ++c) {
            uint32_t ch = c == 3 ? channel_alpha : c;
            if (f.raw == RawLayout::unorm8) {
                if (f.srgb && ch == channel_alpha)
                    ch |= flag_linear;
                s.push_back({ 8 * c * bytes, 8 * bytes, ch, 0, (1u << (8 * bytes)) - 1 });
            } else {
                s.push_back({ 8 * c * bytes, 8 * bytes, ch | flag_float | flag_signed,
                              minus_one_f, one_f });
            }
        }
        break;
    }
    case GpuCodec::bc1:
        model = model_bc1a;
        s.push_back(whole(0, 64, 0));
        break;
    case GpuCodec::bc3:
        model = model_bc3;
        s.push_back(whole(0, 64, channel_alpha | (f.srgb ? flag_linear : 0)));
        s.push_back(whole(64, 64, 0));
        break;
    case GpuCodec::bc4:
        model = model_bc4;
        s.push_back(whole(0, 64, 0));
        break;
    case GpuCodec::bc5:
        model = model_bc5;
        s.push_back(whole(0, 64, 0));
        s.push_back(whole(64, 64, 1));
        break;
    case GpuCodec::bc6h: // dfdutils: UFLOAT 0.0 .. 1.0, SFLOAT -1.0 .. 1.0
        model = model_bc6h;
        if (f.name == "bc6h-signed")
            s.push_back({ 0, 128, flag_float | flag_signed, minus_one_f, one_f });
        else
            s.push_back({ 0, 128, flag_float, 0, one_f });
        break;
    case GpuCodec::bc7:
        model = model_bc7;
        s.push_back(whole(0, 128, 0));
        break;
    case GpuCodec::uastc: // KHR_DF_MODEL_UASTC; channel RGB (0) or RGBA (3)
        model = model_uastc;
        s.push_back(whole(0, 128, alpha ? 3 : 0));
        break;
    case GpuCodec::astc:
        model = model_astc;
        if (f.hdr)
            s.push_back({ 0, 128, flag_float | flag_signed, minus_one_f, one_f });
        else
            s.push_back(whole(0, 128, 0));
        break;
    }
    return s;
}

uint64_t lcm4(uint64_t n)
{
    return std::lcm(n, uint64_t(4));
}

} // namespace

std::vector<uint32_t> ktx2_dfd(const GpuFormat& f, bool data, bool premultiplied, bool alpha)
{
    uint32_t model                 = 0;
    const std::vector<Sample> smps = dfd_samples(f, alpha, model);
    const uint32_t block_size      = 24 + 16 * uint32_t(smps.size());
    std::vector<uint32_t> d;
    d.push_back(4 + block_size);       // dfdTotalSize
    d.push_back(0);                    // vendor Khronos, descriptor type basic
    d.push_back(2 | block_size << 16); // version 2 (KDFS 1.3), block size
    d.push_back(model | (data ? primaries_unspecified : primaries_bt709) << 8
                | (f.srgb ? transfer_srgb : transfer_linear) << 16
                | uint32_t(premultiplied) << 24); // flags: bit 0, premultiplied alpha
    d.push_back(uint32_t(f.block_w - 1) | uint32_t(f.block_h - 1) << 8);
    d.push_back(uint32_t(f.block_bytes)); // bytesPlane0
    d.push_back(0);
    for (const Sample& s : smps) {
        d.push_back(s.offset | (s.bits - 1) << 16 | s.channel << 24);
        d.push_back(0); // sample position 0,0,0,0
        d.push_back(s.lower);
        d.push_back(s.upper);
    }
    return d;
}

ContainerLayout ktx2_layout(const GpuTexture& t, int levels)
{
    const GpuFormat& f   = *t.format;
    const uint32_t count = uint32_t(levels);
    Bytes b;
    static const uint8_t id[12] = { 0xAB, 'K',  'T',  'X',  ' ',  '2',
                                    '0',  0xBB, '\r', '\n', 0x1A, '\n' };
    b.v.assign(id, id + 12);
    b.u32(f.vk_format);
    b.u32(uint32_t(f.type_size));
    b.u32(uint32_t(t.width));
    b.u32(uint32_t(t.height));
    b.u32(0); // pixelDepth: 2D
    b.u32(0); // layerCount: not an array
    b.u32(uint32_t(t.faces));
    b.u32(count);
    const bool zstd = !t.zstd_lengths.empty();
    b.u32(zstd ? 2 : 0); // supercompressionScheme: Zstandard or none
    const std::size_t index_at = b.v.size();
    b.v.resize(index_at + 32 + 24 * std::size_t(count)); // index and level index, filled below
    const std::size_t dfd_at  = b.v.size();
    std::vector<uint32_t> dfd = ktx2_dfd(f, t.data, t.premultiplied, t.alpha);
    if (zstd) // a supercompressed texture's bytesPlane0 is 0
        dfd[5] &= ~0xFFu;
    for (uint32_t w : dfd)
        b.u32(w);
    const std::size_t dfd_len = b.v.size() - dfd_at;
    const std::size_t kvd_at  = b.v.size();
    put_keys(b, t.keys);
    const std::size_t kvd_len = b.v.size() - kvd_at;
    b.put_u32(index_at, uint32_t(dfd_at));
    b.put_u32(index_at + 4, uint32_t(dfd_len));
    b.put_u32(index_at + 8, t.keys.empty() ? 0 : uint32_t(kvd_at));
    b.put_u32(index_at + 12, uint32_t(kvd_len));
    // sgdByteOffset, sgdByteLength stay 0.
    const uint64_t align = zstd ? 1 : lcm4(uint64_t(f.block_bytes));
    ContainerLayout out;
    out.offsets.assign(count, std::vector<uint64_t>(std::size_t(t.faces)));
    uint64_t at = b.v.size();
    for (uint32_t l = count; l-- > 0;) { // smallest level first
        at = (at + align - 1) / align * align;
        const uint64_t face =
            gpu_level_bytes(f, std::max(1, t.width >> l), std::max(1, t.height >> l));
        for (int i = 0; i < t.faces; ++i)
            out.offsets[l][std::size_t(i)] = at + uint64_t(i) * face;
        const uint64_t raw      = face * uint64_t(t.faces);
        const uint64_t len      = zstd ? t.zstd_lengths[l] : raw;
        const std::size_t entry = index_at + 32 + 24 * std::size_t(l);
        b.put_u64(entry, at);
        b.put_u64(entry + 8, len);
        b.put_u64(entry + 16, raw); // uncompressedByteLength
        at += len;
    }
    out.header = std::move(b.v);
    out.size   = at;
    return out;
}

bool ktx1_gl_format(const GpuFormat& f, uint32_t (&gl)[5])
{
    // OpenGL's enums (glcorearb.h, and the S3TC, RGTC, BPTC and ASTC
    // extensions): type, type size, format, internal format, base format.
    constexpr uint32_t ubyte = 0x1401, half = 0x140B, float32 = 0x1406, r11g11b10 = 0x8C3B,
                       e5b9g9r9 = 0x8C3E, red = 0x1903, rg = 0x8227, rgb = 0x1907,
                       rgba = 0x1908, srgb_alpha = 0x8C42;
    struct Row {
        uint32_t vk, type, size, format, internal, base;
    };
    static const Row rows[] = {
        { 37, ubyte, 1, rgba, 0x8058, rgba },       // RGBA8
        { 43, ubyte, 1, rgba, 0x8C43, srgb_alpha }, // SRGB8_ALPHA8
        { 16, ubyte, 1, rg, 0x822B, rg },           // RG8
        { 9, ubyte, 1, red, 0x8229, red },          // R8
        { 97, half, 2, rgba, 0x881A, rgba },        // RGBA16F
        { 83, half, 2, rg, 0x822F, rg },            // RG16F
        { 76, half, 2, red, 0x822D, red },          // R16F
        { 109, float32, 4, rgba, 0x8814, rgba },    // RGBA32F
        { 122, r11g11b10, 4, rgb, 0x8C3A, rgb },    // R11F_G11F_B10F
        { 123, e5b9g9r9, 4, rgb, 0x8C3D, rgb },     // RGB9_E5
        { 131, 0, 1, 0, 0x83F0, rgb },              // COMPRESSED_RGB_S3TC_DXT1
        { 132, 0, 1, 0, 0x8C4C, rgb },              // COMPRESSED_SRGB_S3TC_DXT1
        { 137, 0, 1, 0, 0x83F3, rgba },             // COMPRESSED_RGBA_S3TC_DXT5
        { 138, 0, 1, 0, 0x8C4F, rgba },             // ..._SRGB_ALPHA_S3TC_DXT5
        { 139, 0, 1, 0, 0x8DBB, red },              // COMPRESSED_RED_RGTC1
        { 141, 0, 1, 0, 0x8DBD, rg },               // COMPRESSED_RG_RGTC2
        { 143, 0, 1, 0, 0x8E8F, rgb },              // ..._RGB_BPTC_UNSIGNED_FLOAT
        { 144, 0, 1, 0, 0x8E8E, rgb },              // ..._RGB_BPTC_SIGNED_FLOAT
        { 145, 0, 1, 0, 0x8E8C, rgba },             // COMPRESSED_RGBA_BPTC_UNORM
        { 146, 0, 1, 0, 0x8E8D, rgba },             // ..._SRGB_ALPHA_BPTC_UNORM
    };
    for (const Row& r : rows)
        if (r.vk == f.vk_format) {
            gl[0] = r.type, gl[1] = r.size, gl[2] = r.format, gl[3] = r.internal,
            gl[4] = r.base;
            return true;
        }
    if (f.codec == GpuCodec::astc && f.vk_format >= 157 && f.vk_format < 185) {
        // COMPRESSED_RGBA_ASTC_WxH 0x93B0 + i, the SRGB8_ALPHA8 ones 0x93D0 + i.
        const uint32_t i = (f.vk_format - 157) / 2;
        gl[0] = 0, gl[1] = 1, gl[2] = 0, gl[3] = (f.srgb ? 0x93D0 : 0x93B0) + i, gl[4] = rgba;
        return true;
    }
    return false;
}

ContainerLayout ktx1_layout(const GpuTexture& t, int level_count)
{
    const GpuFormat& f = *t.format;
    uint32_t gl[5];
    if (!ktx1_gl_format(f, gl))
        throw usage_error("KTX 1 (.ktx) has no OpenGL name for " + f.name + "; write a .ktx2");
    Bytes b;
    static const uint8_t id[12] = { 0xAB, 'K',  'T',  'X',  ' ',  '1',
                                    '1',  0xBB, '\r', '\n', 0x1A, '\n' };
    b.v.assign(id, id + 12);
    b.u32(0x04030201); // endianness: little-endian, as written
    for (uint32_t v : gl)
        b.u32(v);
    b.u32(uint32_t(t.width));
    b.u32(uint32_t(t.height));
    b.u32(0); // pixelDepth: 2D
    b.u32(0); // numberOfArrayElements: not an array
    b.u32(uint32_t(t.faces));
    b.u32(uint32_t(level_count));
    const std::size_t kvd_at = b.v.size();
    b.u32(0); // bytesOfKeyValueData, filled below
    put_keys(b, t.keys);
    b.put_u32(kvd_at, uint32_t(b.v.size() - kvd_at - 4));
    ContainerLayout out;
    out.offsets.assign(std::size_t(level_count), std::vector<uint64_t>(std::size_t(t.faces)));
    uint64_t at = b.v.size();
    for (int l = 0; l < level_count; ++l) {
        // imageSize: one face's bytes for a cube that is not an array,
        // the level's otherwise; each face padded to 4 (cubePadding), the
        // level too (mipPadding).
        const uint64_t face =
            gpu_level_bytes(f, std::max(1, t.width >> l), std::max(1, t.height >> l));
        Bytes size;
        size.u32(uint32_t(face));
        out.between.push_back({ at, size.v });
        at += 4;
        for (int i = 0; i < t.faces; ++i) {
            out.offsets[std::size_t(l)][std::size_t(i)] = at;
            at += (face + 3) / 4 * 4;
        }
    }
    out.header = std::move(b.v);
    out.size   = at;
    return out;
}

} // namespace texkit::detail
