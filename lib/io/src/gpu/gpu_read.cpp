#include "gpu/gpu_read.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>

#include <astcenc.h>
#include <sys/stat.h>

#include "texkit/algo/gpu/gpu_format.h"
#include "texkit/core/error.h"

#include "gpu/gpu_layout.h"

namespace texkit::detail {

using namespace gpu_file;

namespace {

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
                    try { // a reserved BC6H mode, a UASTC block of no mode
                        decode_bc_block(*f, src, px);
                    } catch (const Error& e) {
                        throw Error(path_, std::string(e.what()) + " (block "
                                               + std::to_string(bx) + ", " + std::to_string(by)
                                               + " of level 0): the file is damaged");
                    }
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
