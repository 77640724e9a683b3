#include "texkit/io/gpu.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <thread>

#include <astcenc.h>
#include <fcntl.h>
#include <unistd.h>
#include <zstd.h>

#include "texkit/algo/gpu/bc_encode.h"
#include "texkit/algo/gpu/uastc.h"
#include "texkit/core/check.h"
#include "texkit/core/error.h"
#include "texkit/core/parallel.h"
#include "texkit/io/color.h"
#include "texkit/io/io.h"
#include "texkit/texkit.h"

#include "gpu/gpu_container.h"
#include "gpu/gpu_write.h"
#include "output_file.h"

namespace texkit {

namespace {

// "ktx2", "ktx" (KTX 1) or "dds" for a GPU output, else ""
// (output_format_name's table).
std::string container_of(const std::string& path, const std::string& format)
{
    try {
        std::string f = output_format_name(path, format);
        return f == "ktx2" || f == "ktx" || f == "dds" ? f : "";
    } catch (const Error&) {
        return ""; // no extension: not a GPU container (the write says why)
    }
}

using Faces = std::vector<const Image*>; // level 0: one image, or a cube's six

bool outside_unit_range(const Faces& faces)
{
    for (const Image* img : faces)
        for (float v : img->pixels)
            if (v < 0.0f || v > 1.0f)
                return true;
    return false;
}

bool has_alpha_below_one(const Faces& faces)
{
    for (const Image* img : faces) {
        if (img->alpha_channel < 0)
            continue;
        for (std::size_t i = 0; i < img->pixel_count(); ++i)
            if (img->pixels[i * std::size_t(img->channels) + std::size_t(img->alpha_channel)]
                < 1.0f)
                return true;
    }
    return false;
}

// Whether 8-bit colour goes to the GPU with the sRGB curve: unless the
// encoding the tool stores is linear (io's rule for outputs: sRGB for
// integer sources). The GPU decodes only sRGB, so colour in another
// encoding (an OCIO space such as Gamma 2.2) is converted to sRGB.
bool stored_as_srgb(const Image& level0, const WriteOptions& opts)
{
    if (level0.colorspace == "data")
        return false;
    if (opts.colorspace.empty())
        return is_integer(level0.source_format);
    return !same_colorspace(opts.colorspace, "linear");
}

// The most negative colour value and the largest colour magnitude.
void colour_range(const Faces& faces, float& most_negative, float& largest)
{
    most_negative = 0, largest = 0;
    for (const Image* img : faces)
        for (std::size_t i = 0; i < img->pixels.size(); ++i)
            if (int(i % std::size_t(img->channels)) != img->alpha_channel) {
                most_negative = std::min(most_negative, img->pixels[i]);
                largest       = std::max(largest, std::fabs(img->pixels[i]));
            }
}

// A block's 16 texels as RGBA8 (past the level's edge: its last texels).
void gather_rgba8(const LargeVector<float>& t, int w, int h, int bx, int by, uint8_t* rgba)
{
    for (int y = 0; y < 4; ++y)
        for (int x = 0; x < 4; ++x) {
            int i  = 4 * y + x;
            int sx = std::min(4 * bx + x, w - 1), sy = std::min(4 * by + y, h - 1);
            const float* p = &t[(std::size_t(sy) * std::size_t(w) + std::size_t(sx)) * 4];
            for (int k = 0; k < 4; ++k) {
                float v         = std::isnan(p[k]) ? 0.0f : std::clamp(p[k], 0.0f, 1.0f);
                rgba[4 * i + k] = uint8_t(std::nearbyint(v * 255.0f));
            }
        }
}

// BC1/BC3/BC4/BC5 by texkit's own encoders (texkit/algo/gpu/bc_encode.h);
// best takes the cluster fit for the colour blocks. UASTC with
// `uastc_rdo` > 0: its rate-distortion pass (uastc.h) after.
void encode_bc(const LargeVector<float>& t, int w, int h, const GpuFormat& f, GpuQuality q,
               float uastc_rdo, uint8_t* out)
{
    const int refinements = q == GpuQuality::fast ? 1 : q == GpuQuality::normal ? 4 : 8;
    const int bw = blocks_across(f, w), bh = blocks_down(f, h);
    parallel_for(
        0, int64_t(bw) * bh,
        [&](int64_t b, int64_t e) {
            uint8_t rgba8[64];
            float px[64], rgb[48], chan[16];
            for (int64_t i = b; i < e; ++i) {
                const int bx = int(i % bw), by = int(i / bw);
                gather_rgba8(t, w, h, bx, by, rgba8);
                for (int k = 0; k < 64; ++k)
                    px[k] = float(rgba8[k]);
                uint8_t* dst = out + i * f.block_bytes;
                auto channel = [&](int c) {
                    for (int k = 0; k < 16; ++k)
                        chan[k] = px[4 * k + c];
                    return chan;
                };
                if (f.codec == GpuCodec::bc6h) { // the floats as they are
                    for (int k = 0; k < 16; ++k) {
                        const int X = std::min(4 * bx + k % 4, w - 1);
                        const int Y = std::min(4 * by + k / 4, h - 1);
                        for (int c = 0; c < 3; ++c)
                            rgb[3 * k + c] =
                                t[(std::size_t(Y) * std::size_t(w) + std::size_t(X)) * 4
                                  + std::size_t(c)];
                    }
                    encode_bc6h_block(rgb, f.name == "bc6h-signed", refinements, dst);
                    continue;
                }
                if (f.codec == GpuCodec::bc7) {
                    encode_bc7_block(px, refinements, dst);
                    continue;
                }
                if (f.codec == GpuCodec::uastc) {
                    encode_uastc_block(rgba8, int(q), dst, f.name == "uastc-normal");
                    continue;
                }
                if (f.codec == GpuCodec::bc4 || f.codec == GpuCodec::bc5) {
                    encode_bc4_block(channel(0), refinements, dst);
                    if (f.codec == GpuCodec::bc5)
                        encode_bc4_block(channel(1), refinements, dst + 8);
                    continue;
                }
                uint8_t* colour = f.codec == GpuCodec::bc3 ? dst + 8 : dst;
                if (f.codec == GpuCodec::bc3)
                    encode_bc4_block(channel(3), refinements, dst);
                for (int k = 0; k < 16; ++k)
                    for (int c = 0; c < 3; ++c)
                        rgb[3 * k + c] = px[4 * k + c];
                if (q == GpuQuality::best)
                    encode_bc1_block_best(rgb, f.codec == GpuCodec::bc1, colour);
                else
                    encode_bc1_block(rgb, refinements, colour);
            }
        },
        16);
    if (f.codec == GpuCodec::uastc && uastc_rdo > 0) {
        // Slabs of 4 block rows, each on its own (the same bytes for any
        // --threads): measured on back01, a 1% larger zstd than one slab.
        constexpr int slab = 4;
        parallel_for(
            0, (bh + slab - 1) / slab,
            [&](int64_t s0, int64_t s1) {
                std::vector<uint8_t> rgba8(std::size_t(bw) * slab * 64);
                for (int64_t s = s0; s < s1; ++s) {
                    const int y = int(s) * slab, rows = std::min(slab, bh - y);
                    for (int i = 0; i < bw * rows; ++i)
                        gather_rgba8(t, w, h, i % bw, y + i / bw, &rgba8[std::size_t(i) * 64]);
                    uastc_rdo_rows(out + std::size_t(y) * std::size_t(bw) * 16, rgba8.data(),
                                   bw, rows, uastc_rdo, f.name == "uastc-normal");
                }
            },
            1);
    }
}

void encode_astc(const LargeVector<float>& t, int w, int h, const GpuFormat& f, GpuQuality q,
                 uint8_t* out, std::size_t out_len)
{
    astcenc_profile profile = f.hdr    ? ASTCENC_PRF_HDR
                              : f.srgb ? ASTCENC_PRF_LDR_SRGB
                                       : ASTCENC_PRF_LDR;
    float preset            = q == GpuQuality::fast   ? ASTCENC_PRE_FAST
                              : q == GpuQuality::best ? ASTCENC_PRE_THOROUGH
                                                      : ASTCENC_PRE_MEDIUM;
    astcenc_config config;
    astcenc_error err = astcenc_config_init(profile, unsigned(f.block_w), unsigned(f.block_h),
                                            1, preset, 0, &config);
    if (err != ASTCENC_SUCCESS)
        throw Error("", std::string("astcenc: ") + astcenc_get_error_string(err));
    const unsigned n     = unsigned(std::max(1, threads()));
    astcenc_context* ctx = nullptr;
    err                  = astcenc_context_alloc(&config, n, &ctx);
    if (err != ASTCENC_SUCCESS)
        throw Error("", std::string("astcenc: ") + astcenc_get_error_string(err));
    // LDR data as 8-bit code values, as the astcenc command reads a PNG;
    // HDR as floats.
    std::vector<uint8_t> u8;
    std::vector<float> f32;
    void* slice = nullptr;
    astcenc_image img { unsigned(w), unsigned(h), 1, ASTCENC_TYPE_U8, &slice };
    if (f.hdr) {
        f32.assign(t.begin(), t.end());
        for (float& v : f32)
            v = std::isfinite(v) ? std::max(v, 0.0f) : 0.0f;
        img.data_type = ASTCENC_TYPE_F32;
        slice         = f32.data();
    } else {
        u8.resize(t.size());
        for (std::size_t i = 0; i < t.size(); ++i) {
            float v = std::isnan(t[i]) ? 0.0f : std::clamp(t[i], 0.0f, 1.0f);
            u8[i]   = uint8_t(std::nearbyint(v * 255.0f));
        }
        slice = u8.data();
    }
    const astcenc_swizzle swz { ASTCENC_SWZ_R, ASTCENC_SWZ_G, ASTCENC_SWZ_B, ASTCENC_SWZ_A };
    // Each of astcenc's threads takes blocks as they come; the blocks'
    // bytes do not depend on which thread encoded them.
    std::vector<astcenc_error> errs(n, ASTCENC_SUCCESS);
    std::vector<std::thread> team;
    for (unsigned i = 1; i < n; ++i)
        team.emplace_back(
            [&, i] { errs[i] = astcenc_compress_image(ctx, &img, &swz, out, out_len, i); });
    errs[0] = astcenc_compress_image(ctx, &img, &swz, out, out_len, 0);
    for (auto& th : team)
        th.join();
    astcenc_context_free(ctx);
    for (astcenc_error e : errs)
        if (e != ASTCENC_SUCCESS)
            throw Error("", std::string("astcenc: ") + astcenc_get_error_string(e));
}

} // namespace

bool is_gpu_container(const std::string& path, const std::string& format)
{
    return !container_of(path, format).empty();
}

const GpuFormat& choose_gpu_format(const Image& level0, const WriteOptions& opts,
                                   std::string* why)
{
    return choose_gpu_format(Faces { &level0 }, opts, why);
}

const GpuFormat& choose_gpu_format(const std::vector<const Image*>& faces,
                                   const WriteOptions& opts, std::string* why)
{
    const Image& level0 = *faces.at(0);
    const bool data     = level0.colorspace == "data";
    if (!opts.gpu_format.empty()) {
        const GpuFormat& f = gpu_format(opts.gpu_format);
        if (opts.normal_map && (f.hdr || f.srgb || f.components == 1))
            throw usage_error(option("gpu-format") + " " + f.name
                              + " cannot hold a normal map's x and y in [0, 1]; use bc5, rg8, "
                                "rgba8, bc1, bc3, astc-WxH or uastc-normal");
        if (opts.normal_map && level0.alpha_channel >= 0
            && (f.components < 4 || f.name == "uastc-normal"))
            throw usage_error(option("gpu-format") + " " + f.name
                              + " has no alpha for the normal map's variance; use bc7, bc3 "
                                "or rgba8");
        if (data && f.srgb)
            throw usage_error(option("gpu-format") + " " + f.name
                              + " would store data (heights, normals, tables) with the sRGB "
                                "curve; use the format without -srgb");
        if (why)
            *why = f.name + " (asked for)";
        return f;
    }
    // Float colour (an HDR photo, an environment) stays HDR whatever its
    // range; data only when it leaves [0, 1].
    const bool float_source = level0.source_format == DataFormat::half
                              || level0.source_format == DataFormat::float32
                              || level0.source_format == DataFormat::float64;
    const bool hdr = (float_source && !data) || outside_unit_range(faces);
    std::string name, reason;
    if (opts.normal_map && level0.alpha_channel >= 0) {
        name   = "bc7";
        reason = "a normal map with a variance in alpha: BC7 (BC5 has no alpha)";
    } else if (opts.normal_map) {
        name   = "bc5";
        reason = "a normal map: x and y in BC5, z rebuilt by the shader";
    } else if (hdr && !data && level0.channels >= 3 && !has_alpha_below_one(faces)) {
        // Signed BC6H gives up a bit of every value for the negatives:
        // only for negatives that matter, past 1/256 of the largest value
        // (an HDRI's -0.004 of filter ringing clamps to 0 unseen).
        float most_negative, largest;
        colour_range(faces, most_negative, largest);
        if (most_negative < -largest / 256) {
            name   = "bc6h-signed";
            reason = "float (HDR) colour with negative values in signed BC6H";
        } else {
            name   = "bc6h";
            reason = most_negative < 0 ? "float (HDR) colour in BC6H; negatives down to "
                                             + std::to_string(most_negative)
                                             + ", under 1/256 of the largest value, clamp to 0"
                                       : "float (HDR) colour in BC6H";
        }
    } else if (hdr) {
        name   = level0.channels == 1 ? "r16f" : level0.channels == 2 ? "rg16f" : "rgba16f";
        reason = data ? "data outside [0, 1] kept as half floats"
                      : "float (HDR) colour with alpha kept as half floats";
    } else if (level0.channels == 1) {
        name   = "bc4";
        reason = "one channel (height, roughness, mask) in BC4";
    } else if (data) {
        name   = level0.channels == 2 ? "bc5" : "bc7";
        reason = level0.channels == 2 ? "data in [0, 1]: two channels in BC5"
                                      : "data in [0, 1]: linear BC7 (rgba8 stores it exactly)";
    } else if (stored_as_srgb(level0, opts)) {
        name   = "bc7-srgb";
        reason = has_alpha_below_one(faces) ? "colour with alpha: sRGB BC7"
                                            : "colour: sRGB BC7 (bc1-srgb is half the size)";
    } else {
        name   = "bc7";
        reason = "linear colour: linear BC7";
    }
    if (why)
        *why = name + " (" + reason + ")";
    return gpu_format(name);
}

void check_gpu_container(const std::string& path, const WriteOptions& opts, const GpuFormat& f)
{
    const std::string c = container_of(path, opts.format);
    if (c == "dds" && f.dxgi_format == 0)
        throw usage_error("DDS cannot hold " + f.name
                          + (f.codec == GpuCodec::uastc
                                 ? " (Basis Universal's transcoders read UASTC from KTX2)"
                                 : " (no DDS reader takes ASTC)")
                          + "; write a .ktx2 for it");
    uint32_t gl[5];
    if (c == "ktx" && !detail::ktx1_gl_format(f, gl))
        throw usage_error("KTX 1 (.ktx) has no OpenGL name for " + f.name
                          + "; write a .ktx2 for it");
}

std::vector<uint8_t> encode_gpu_level(const Image& level, const GpuFormat& f, GpuQuality q,
                                      float uastc_rdo)
{
    const int w = level.width, h = level.height;
    std::vector<uint8_t> out(std::size_t(gpu_level_bytes(f, w, h)));
    if (f.codec == GpuCodec::astc) { // astcenc takes the whole level
        encode_astc(gpu_texels(level, f), w, h, f, q, out.data(), out.size());
        return out;
    }
    // Bands of 64 rows (whole block rows): the texels in the format's
    // encoding, 16 bytes each, are never held for the whole level.
    const int band = 64;
    for (int y0 = 0; y0 < h; y0 += band) {
        const int y1               = std::min(h, y0 + band);
        const LargeVector<float> t = gpu_texels(level, f, y0, y1);
        if (f.codec == GpuCodec::raw) {
            uint8_t* dst = &out[std::size_t(y0) * std::size_t(w) * std::size_t(f.block_bytes)];
            parallel_for(
                0, y1 - y0,
                [&](int64_t r0, int64_t r1) {
                    for (int64_t r = r0; r < r1; ++r)
                        pack_texels(f, &t[std::size_t(r) * std::size_t(w) * 4], std::size_t(w),
                                    dst
                                        + std::size_t(r) * std::size_t(w)
                                              * std::size_t(f.block_bytes));
                },
                4);
        } else {
            encode_bc(t, w, y1 - y0, f, q, uastc_rdo,
                      &out[std::size_t(y0 / 4) * std::size_t(blocks_across(f, w))
                           * std::size_t(f.block_bytes)]);
        }
    }
    return out;
}

void write_gpu_texture(const std::string& path, const std::vector<std::vector<Image>>& levels,
                       const WriteOptions& opts)
{
    std::vector<std::vector<const Image*>> ptrs(levels.size());
    for (std::size_t l = 0; l < levels.size(); ++l)
        for (const Image& face : levels[l])
            ptrs[l].push_back(&face);
    write_gpu_texture(path, ptrs, opts);
}

namespace detail {

GpuTextureFile::GpuTextureFile(const std::string& path,
                               const std::vector<const Image*>& top_faces,
                               const std::vector<std::pair<int, int>>& sizes,
                               const WriteOptions& opts)
    : path_(path), opts_(opts), sizes_(sizes)
{
    if (sizes.empty() || top_faces.empty())
        throw Error(path, "nothing to write");
    const Image& top   = *top_faces[0];
    const GpuFormat& f = choose_gpu_format(top_faces, opts, &why_);
    check_gpu_container(path, opts, f);
    // An 8-bit format without -srgb stores the code values as they are
    // (nvcompress's and texconv's rule): sRGB colour is re-encoded to its
    // own codes, not stored as linear light (bc4 and bc5 have no sRGB form).
    recode_ = !f.hdr && !f.srgb && stored_as_srgb(top, opts);
    if (recode_)
        why_ += "; colour stored as sRGB code values, as they are";
    const int w = sizes[0].first, h = sizes[0].second;
    if (f.block_w > 1 && (w % f.block_w != 0 || h % f.block_h != 0))
        why_ += "; " + std::to_string(w) + "x" + std::to_string(h)
                + " is not a multiple of the " + std::to_string(f.block_w) + "x"
                + std::to_string(f.block_h)
                + " block (KHR_texture_basisu and some runtimes need one: mkmip --resize "
                  "mult4 or pow2)";
    t_.format                   = &f;
    t_.data                     = top.colorspace == "data" || opts.normal_map;
    t_.premultiplied            = opts.premultiplied_alpha && top.alpha_channel >= 0;
    t_.alpha                    = has_alpha_below_one(top_faces) || f.name == "uastc-normal";
    t_.width                    = w;
    t_.height                   = h;
    t_.faces                    = int(top_faces.size());
    const std::string container = container_of(path, opts.format);
    ktx1_                       = container == "ktx";
    ktx2_                       = container == "ktx2";
    // KTX 1 writes its orientation as "S=r,T=d" and has no KTXwriter.
    t_.keys = ktx1_ ? std::vector<std::pair<std::string, std::string>> { { "KTXorientation",
                                                                           "S=r,T=d" } }
                    : std::vector<std::pair<std::string, std::string>> {
                          { "KTXorientation", "rd" },
                          { "KTXwriter", std::string("texkit ") + version() }
                      };
    // Grey colour in one channel (and alpha in a second) is shown as grey:
    // KTX2's KTXswizzle says how (data channels are what they hold).
    if (!t_.data && top.channels == 1)
        t_.keys.push_back({ "KTXswizzle", "rrr1" });
    if (!t_.data && top.channels == 2 && top.alpha_channel == 1)
        t_.keys.push_back({ "KTXswizzle", "rrrg" });
    // texkit's own attributes of the top level (texkit:roughness, ...) as
    // KTX2 key/values (DDS has none).
    // A consumer's own keys (Filament's "sh") come as "ktx:KEY".
    for (const auto& [key, value] : top.metadata.strings)
        if (key.rfind("texkit:", 0) == 0)
            t_.keys.push_back({ key, value });
        else if (key.rfind("ktx:", 0) == 0 && key.size() > 4)
            t_.keys.push_back({ key.substr(4), value });
    if (opts.zstd_level > 0 && !ktx2_)
        throw usage_error("--zstd is KTX2's supercompression; '" + path + "' is not a .ktx2");
    file_ = std::make_unique<OutputFile>(path);
    // Without Zstandard every level's place is known now.
    if (opts.zstd_level == 0)
        open_file();
}

GpuTextureFile::~GpuTextureFile()
{
    if (fd_ >= 0)
        ::close(fd_);
}

void GpuTextureFile::open_file()
{
    const int n = int(sizes_.size());
    layout_     = ktx2_ ? ktx2_layout(t_, n) : ktx1_ ? ktx1_layout(t_, n) : dds_layout(t_, n);
    fd_         = ::open(file_->path().c_str(), O_WRONLY | O_CLOEXEC);
    if (fd_ < 0)
        throw Error(path_, std::string("cannot write: ") + std::strerror(errno));
    put(layout_.header.data(), layout_.header.size(), 0);
    for (const auto& [at, bytes] : layout_.between)
        put(bytes.data(), bytes.size(), at);
}

void GpuTextureFile::put(const uint8_t* p, std::size_t n, uint64_t at)
{
    while (n > 0) {
        ssize_t w = ::pwrite(fd_, p, n, off_t(at));
        if (w < 0 && errno == EINTR)
            continue;
        if (w <= 0)
            throw Error(path_, std::string("cannot write: ") + std::strerror(errno));
        p += w, n -= std::size_t(w), at += uint64_t(w);
    }
}

void GpuTextureFile::write_band(int level, int face, int y0, const Image& band)
{
    const GpuFormat& f = *t_.format;
    TEXKIT_CHECK(level >= level_ && level < int(sizes_.size()) && y0 % f.block_h == 0
                     && (f.codec != GpuCodec::astc || band.height == sizes_[level].second),
                 "GPU bands in order, whole blocks (ASTC: whole faces)");
    while (level_ < level)
        end_level();
    Image srgb;
    if (recode_) {
        srgb = band;
        convert_colorspace(srgb, "sRGB");
    }
    const std::vector<uint8_t> blocks =
        encode_gpu_level(recode_ ? srgb : band, f, opts_.gpu_quality, opts_.uastc_rdo);
    if (opts_.zstd_level > 0) // a level's faces one after another, each top down
        gathered_.insert(gathered_.end(), blocks.begin(), blocks.end());
    else
        put(blocks.data(), blocks.size(),
            layout_.offsets[std::size_t(level)][std::size_t(face)]
                + uint64_t(y0 / f.block_h) * uint64_t(blocks_across(f, band.width))
                      * uint64_t(f.block_bytes));
    if (face == t_.faces - 1 && y0 + band.height == sizes_[level].second)
        report(opts_.progress, 0.95 * double(level + 1) / double(sizes_.size()));
}

void GpuTextureFile::end_level()
{
    if (opts_.zstd_level > 0) {
        std::vector<uint8_t> z(ZSTD_compressBound(gathered_.size()));
        const std::size_t n = ZSTD_compress(z.data(), z.size(), gathered_.data(),
                                            gathered_.size(), opts_.zstd_level);
        if (ZSTD_isError(n))
            throw Error(path_, std::string("cannot compress level ") + std::to_string(level_)
                                   + ": " + ZSTD_getErrorName(n));
        z.resize(n);
        t_.zstd_lengths.push_back(n);
        packed_.push_back(std::move(z));
        gathered_.clear();
    }
    ++level_;
}

void GpuTextureFile::finish()
{
    while (level_ < int(sizes_.size()))
        end_level();
    if (opts_.zstd_level > 0) { // the level index needs every level's length
        open_file();
        for (std::size_t l = 0; l < packed_.size(); ++l)
            put(packed_[l].data(), packed_[l].size(), layout_.offsets[l][0]);
    }
    // KTX2's alignment padding lies between levels, written as holes: the
    // file is as long as its last level's end.
    if (::ftruncate(fd_, off_t(layout_.size)) != 0)
        throw Error(path_, std::string("cannot write: ") + std::strerror(errno));
    const int fd = fd_;
    fd_          = -1;
    if (::close(fd) != 0)
        throw Error(path_, std::string("cannot write: ") + std::strerror(errno));
    file_->commit();
    report(opts_.progress, 1.0);
    if (opts_.notes) {
        const GpuFormat& f = *t_.format;
        std::string n      = "wrote " + path_ + ": " + std::to_string(t_.width) + "x"
                        + std::to_string(t_.height) + (t_.faces == 6 ? " cube map" : "") + ", "
                        + (ktx2_   ? "KTX2 "
                           : ktx1_ ? "KTX 1 "
                                   : "DDS ")
                        + f.name + ", " + std::to_string(sizes_.size()) + " MIP level"
                        + (sizes_.size() == 1 ? "" : "s") + "; format " + why_;
        if (opts_.uastc_rdo > 0 && f.codec == GpuCodec::uastc) {
            char lambda[32];
            std::snprintf(lambda, sizeof lambda, "%g", double(opts_.uastc_rdo));
            n += std::string("; rate-distortion for zstd, lambda ") + lambda;
        }
        if (!packed_.empty()) {
            uint64_t raw = 0, z = 0;
            for (std::size_t l = 0; l < sizes_.size(); ++l) {
                raw +=
                    gpu_level_bytes(f, sizes_[l].first, sizes_[l].second) * uint64_t(t_.faces);
                z += t_.zstd_lengths[l];
            }
            n += "; zstd level " + std::to_string(opts_.zstd_level) + ": " + std::to_string(z)
                 + " of " + std::to_string(raw) + " bytes";
        }
        note(opts_.notes, n);
    }
}

} // namespace detail

void write_gpu_texture(const std::string& path,
                       const std::vector<std::vector<const Image*>>& levels,
                       const WriteOptions& opts)
{
    if (levels.empty() || levels[0].empty())
        throw Error(path, "nothing to write");
    std::vector<std::pair<int, int>> sizes;
    for (const auto& level : levels)
        sizes.push_back({ level[0]->width, level[0]->height });
    detail::GpuTextureFile file(path, levels[0], sizes, opts);
    for (std::size_t l = 0; l < levels.size(); ++l)
        for (std::size_t i = 0; i < levels[l].size(); ++i)
            file.write_band(int(l), int(i), 0, *levels[l][i]);
    file.finish();
}

} // namespace texkit
