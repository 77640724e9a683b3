// Writing: formats and their rules, atomic outputs, MIP-mapped textures
// level by level.
#include "texkit/io/io.h"

#include <algorithm>
#include <atomic>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <limits>
#include <memory>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include "texkit/core/check.h"
#include "texkit/core/error.h"
#include "texkit/core/limits.h"
#include "texkit/core/sha1.h"
#include "texkit/io/color.h"
#include "texkit/io/gpu.h"

#include "exr/exr_header.h"
#include "exr/exr_io.h"
#include "gpu/gpu_read.h"
#include "gpu/gpu_write.h"
#include "io_common.h"
#include "oiio/plugin.h"
#include "output_file.h"
#include "png/png_io.h"
#include "sniff.h"
#include "tiff/tiff_io.h"

namespace texkit {

using detail::errno_text;
using detail::guarded;
using detail::note_written;

std::string output_format_name(const std::string& path, const std::string& format)
{
    std::string key = format;
    if (key.empty()) {
        // Streams (stdout, /dev/..., a FIFO) without an extension get EXR.
        struct stat st;
        if (path == "-" || path.rfind("/dev/", 0) == 0
            || (stat(path.c_str(), &st) == 0 && !S_ISREG(st.st_mode) && !S_ISDIR(st.st_mode)))
            return "openexr";
        auto dot   = path.rfind('.');
        auto slash = path.rfind('/');
        if (dot == std::string::npos || (slash != std::string::npos && dot < slash))
            throw usage_error("cannot tell the output format of '" + path
                              + "' without an extension; add one or use " + option("format"));
        key = path.substr(dot + 1);
        for (char& c : key)
            c = char(std::tolower(static_cast<unsigned char>(c)));
    }
    static const std::pair<const char*, const char*> table[] = {
        { "exr", "openexr" }, { "openexr", "openexr" }, { "tif", "tiff" },  { "tiff", "tiff" },
        { "tx", "tiff" },     { "tex", "tiff" },        { "png", "png" },   { "jpg", "jpeg" },
        { "jpeg", "jpeg" },   { "hdr", "hdr" },         { "rgbe", "hdr" },  { "tga", "targa" },
        { "targa", "targa" }, { "bmp", "bmp" },         { "ppm", "pnm" },   { "pgm", "pnm" },
        { "pnm", "pnm" },     { "dpx", "dpx" },         { "ktx2", "ktx2" }, { "dds", "dds" },
        { "ktx", "ktx" },
    };
    for (auto& t : table)
        if (key == t.first)
            return t.second;
    throw usage_error("unknown output format '" + key
                      + "' (use exr, tif, tx, png, jpg, hdr, tga, bmp, ppm, dpx, ktx2, ktx or "
                        "dds)");
}

DataFormat resolve_data_format(const std::string& path, const Image& img,
                               const WriteOptions& opts)
{
    std::string fmt = output_format_name(path, opts.format);
    DataFormat want = opts.data_format;
    if (want == DataFormat::unknown)
        want = img.source_format;
    if (want == DataFormat::unknown)
        want = DataFormat::float32;
    if (fmt == "openexr") {
        if (want == DataFormat::uint8 || want == DataFormat::uint16 || want == DataFormat::int8
            || want == DataFormat::int16)
            return DataFormat::half;
        if (want == DataFormat::float64)
            return DataFormat::float32;
        return want;
    }
    if (fmt == "tiff")
        return want;
    if (fmt == "png" || fmt == "pnm")
        return want == DataFormat::uint16 ? DataFormat::uint16 : DataFormat::uint8;
    if (fmt == "hdr")
        return DataFormat::float32;
    if (fmt == "dpx")
        return want == DataFormat::uint8 ? DataFormat::uint8 : DataFormat::uint16;
    return DataFormat::uint8; // jpeg, targa, bmp
}

namespace {

// The header strings of an EXR that texkit writes.
std::vector<std::pair<std::string, std::string>> exr_attributes(const Image& proto,
                                                                const std::string& target_cs,
                                                                const WriteOptions& opts)
{
    std::vector<std::pair<std::string, std::string>> attrs;
    if (proto.colorspace != "data")
        attrs.emplace_back("oiio:ColorSpace", target_cs);
    if (!opts.software.empty())
        attrs.emplace_back("Software", opts.software);
    if (!source_date().empty())
        attrs.emplace_back("capDate", source_date()); // OIIO's "DateTime"
    return attrs;
}

// The colour encoding a write stores: the option, else integer outputs get
// sRGB and float outputs linear light.
std::string stored_colorspace(const WriteOptions& opts, DataFormat df)
{
    if (!opts.colorspace.empty())
        return opts.colorspace;
    return is_integer(df) ? "sRGB" : "linear";
}

// `img` in the encoding `cs`: itself, or a converted copy in `tmp`.
const Image& encoded(const Image& img, const std::string& cs, Image& tmp,
                     const WriteOptions& opts)
{
    if (img.colorspace == "data" || same_colorspace(img.colorspace, cs))
        return img;
    tmp = img;
    convert_colorspace(tmp, cs, opts.premultiplied_alpha);
    return tmp;
}

// Compressions each output format can store (OIIO's names; EXR's go to
// OpenEXR), and the range of the level after a colon where there is one.
struct CompressionRule {
    const char* format;
    const char* names; // space-separated
    const char* with_level;
    double lo, hi;
};
const CompressionRule compression_rules[] = {
    { "openexr", "none rle zips zip piz pxr24 b44 b44a dwaa dwab", "zip zips dwaa dwab", 0,
      1e6 },
    { "tiff", "none lzw zip packbits jpeg", "zip jpeg", 1, 100 },
    { "png", "zip", "zip", 1, 9 },
    { "jpeg", "jpeg", "jpeg", 1, 100 },
    { "targa", "none rle", "", 0, 0 },
    { "hdr", "rle", "", 0, 0 },
};

} // namespace

const Image& detail::storable(const Image& img, DataFormat df, const std::string& path,
                              Image& tmp)
{
    if (is_integer(df)) // converted with clamping
        return img;
    const float big = df == DataFormat::half ? 65504.0f : std::numeric_limits<float>::max();
    std::size_t nan = 0, over = 0;
    for (float v : img.pixels) {
        nan += std::isnan(v);
        over += std::fabs(v) > big;
    }
    if (nan > 0)
        throw Error(path, std::to_string(nan) + " computed value" + (nan == 1 ? " is" : "s are")
                              + " not a number (from finite input: a texkit defect; please "
                              + "report the command); nothing written");
    if (over == 0)
        return img;
    tmp = img;
    for (float& v : tmp.pixels)
        v = std::clamp(v, -big, big);
    return tmp;
}

std::string source_date()
{
    const char* env = std::getenv("SOURCE_DATE_EPOCH");
    if (!env || !*env)
        return "";
    // Up to the end of year 9999, the last a "YYYY" date can hold.
    constexpr long long last = 253402300799;
    char* end                = nullptr;
    errno                    = 0;
    long long t              = std::strtoll(env, &end, 10);
    if (*end != '\0' || errno == ERANGE || t < 0 || t > last
        || !std::isdigit((unsigned char)*env))
        throw usage_error(std::string("SOURCE_DATE_EPOCH='") + env
                          + "' is not a count of seconds from 0 to " + std::to_string(last));
    time_t tt = time_t(t);
    struct tm tmv {};
    if (!gmtime_r(&tt, &tmv))
        throw usage_error(std::string("SOURCE_DATE_EPOCH='") + env + "' is out of range");
    char buf[32];
    std::strftime(buf, sizeof buf, "%Y:%m:%d %H:%M:%S", &tmv);
    return buf;
}

void check_compression(const std::string& path, const WriteOptions& opts)
{
    if (opts.compression.empty())
        return;
    std::string fmt  = output_format_name(path, opts.format);
    std::string name = opts.compression, level;
    auto colon       = name.find(':');
    if (colon != std::string::npos) {
        level = name.substr(colon + 1);
        name  = name.substr(0, colon);
    }
    auto has = [](const char* list, const std::string& w) {
        std::string l = std::string(" ") + list + " ";
        return !w.empty() && l.find(" " + w + " ") != std::string::npos;
    };
    for (const CompressionRule& r : compression_rules) {
        if (fmt != r.format)
            continue;
        if (!has(r.names, name))
            throw usage_error(option("compression") + " '" + opts.compression + "': " + fmt
                              + " output can store " + r.names);
        if (colon != std::string::npos) {
            char* end = nullptr;
            double v  = std::strtod(level.c_str(), &end);
            bool zip  = name == "zip" || name == "zips";
            double lo = zip ? 0 : r.lo;
            double hi = zip ? 9 : r.hi;
            if (!has(r.with_level, name) || level.empty() || *end || !(v >= lo && v <= hi)
                || (zip && v != std::floor(v)))
                throw usage_error(option("compression") + " '" + opts.compression + "': "
                                  + (has(r.with_level, name)
                                         ? "the level after '" + name + ":' must be "
                                               + std::to_string(int(lo)) + " to "
                                               + std::to_string(int(hi))
                                         : "'" + name + "' takes no level"));
        }
        return;
    }
    throw usage_error(option("compression") + " '" + opts.compression + "': " + fmt
                      + " output has no compression choice");
}

namespace {

// EXR goes through OpenEXR directly (exr_io.h), each level in one band.
void write_exr(const std::string& target, const std::string& path,
               const std::vector<const Image*>& levels, const WriteOptions& opts)
{
    DataFormat df         = resolve_data_format(target, *levels[0], opts);
    std::string target_cs = stored_colorspace(opts, df);
    std::vector<std::pair<int, int>> sizes;
    for (const Image* img : levels)
        sizes.emplace_back(img->width, img->height);
    detail::ExrWriter w(target, path, sizes, *levels[0], df, opts,
                        exr_attributes(*levels[0], target_cs, opts), false);
    for (std::size_t l = 0; l < levels.size(); ++l) {
        Image tmp, in_range;
        w.write_band(int(l), 0,
                     detail::storable(encoded(*levels[l], target_cs, tmp, opts), df, target,
                                      in_range));
    }
    w.finish({});
}

// Writes every level to `file_path`: EXR through OpenEXR, the rest through
// OIIO. `target` is the name the user gave.
void write_levels(const std::string& target, const std::string& file_path,
                  const std::vector<const Image*>& levels, const WriteOptions& opts)
{
    std::string fmt = output_format_name(target, opts.format);
    if (fmt == "openexr") {
        write_exr(target, file_path, levels, opts);
        return;
    }
    DataFormat df         = resolve_data_format(target, *levels[0], opts);
    std::string target_cs = stored_colorspace(opts, df);
    std::vector<Image> converted(levels.size()), in_range(levels.size());
    std::vector<const Image*> stored;
    for (std::size_t li = 0; li < levels.size(); ++li)
        stored.push_back(&detail::storable(encoded(*levels[li], target_cs, converted[li], opts),
                                           df, target, in_range[li]));
    bool data = levels[0]->colorspace == "data";
    if (fmt == "tiff"
        && detail::write_tiff_direct(target, file_path, stored, df, opts,
                                     data ? std::string() : target_cs, source_date()))
        return;
    plugin::oiio(target).write(target, file_path, stored, fmt, df, opts,
                               data ? std::string() : target_cs, source_date());
}

// KTX2 and DDS (texkit/io/gpu.h): the levels in linear light (or data),
// encoded to the GPU format.
void write_gpu_levels(const std::string& path, const std::vector<const Image*>& levels,
                      const WriteOptions& opts)
{
    // Only where not linear or within a float's range already.
    std::vector<Image> converted(levels.size()), in_range(levels.size());
    std::vector<std::vector<const Image*>> linear(levels.size());
    for (std::size_t l = 0; l < levels.size(); ++l)
        linear[l].push_back(&detail::storable(encoded(*levels[l], "linear", converted[l], opts),
                                              DataFormat::float32, path, in_range[l]));
    guarded(path, "write", [&] {
        write_gpu_texture(path, linear, opts);
        return 0;
    });
}

// Writes the levels to an output file (which appears when complete).
void write_any(const std::string& path, const std::vector<const Image*>& levels,
               const WriteOptions& opts)
{
    check_compression(path, opts);
    if (is_gpu_container(path, opts.format)) {
        write_gpu_levels(path, levels, opts);
        return;
    }
    guarded(path, "write", [&] {
        detail::OutputFile file(path);
        write_levels(path, file.path(), levels, opts);
        file.commit();
        return 0;
    });
    report(opts.progress, 1.0);
    if (opts.notes)
        note_written(opts.notes, path, levels[0]->width, levels[0]->height, *levels[0],
                     output_format_name(path, opts.format),
                     resolve_data_format(path, *levels[0], opts), levels.size());
}

} // namespace

void write_mipmap(const std::string& path, const std::vector<Image>& levels,
                  const WriteOptions& opts)
{
    if (levels.empty())
        throw Error(path, "nothing to write");
    std::vector<const Image*> ptrs;
    for (const Image& l : levels)
        ptrs.push_back(&l);
    write_any(path, ptrs, opts);
}

struct TableWriter::Impl {
    std::string path, fmt;
    Image proto; // sizes only, no pixels
    DataFormat type;
    WriteOptions opts;
    std::unique_ptr<detail::OutputFile> file;
    std::unique_ptr<detail::ExrWriter> exr;
    std::vector<unsigned char> gathered; // TIFF in bands: every row, for OIIO's writer
    std::size_t row_bytes = 0;
};

TableWriter::TableWriter(const std::string& path, const Image& proto, DataFormat type,
                         const WriteOptions& opts)
    : impl_(std::make_unique<Impl>())
{
    Impl& m = *impl_;
    m.path  = path;
    m.fmt   = output_format_name(path, opts.format);
    m.type  = type;
    m.opts  = opts;
    if (m.fmt != "openexr" && m.fmt != "tiff")
        throw usage_error("a table must be written as .exr or .tif; '" + path + "' is "
                          + m.fmt);
    if (m.fmt == "openexr" && type == DataFormat::float64)
        throw usage_error("EXR has no double type; write a .tif for " + option("type")
                          + " double");
    check_compression(path, opts);
    m.proto        = like(proto, 0, 0);
    m.proto.width  = proto.width; // sizes only; no pixels
    m.proto.height = proto.height;
    m.row_bytes    = std::size_t(proto.width) * std::size_t(proto.channels)
                  * std::size_t(type == DataFormat::float64 ? 8 : 4);
    guarded(path, "write", [&] {
        m.file = std::make_unique<detail::OutputFile>(path);
        if (m.fmt == "openexr")
            m.exr = std::make_unique<detail::ExrWriter>(path, m.file->path(),
                                                        std::vector<std::pair<int, int>> {
                                                            { proto.width, proto.height } },
                                                        m.proto, type, opts,
                                                        exr_attributes(m.proto, "data", opts),
                                                        false);
        return 0;
    });
}

TableWriter::~TableWriter() = default;

int TableWriter::band_rows() const
{
    return impl_->exr ? impl_->exr->group_rows(0) : impl_->proto.height;
}

void TableWriter::write_band(int y0, int rows, const void* data)
{
    Impl& m = *impl_;
    guarded(m.path, "write", [&] {
        if (m.exr) {
            m.exr->write_raw_band(0, y0, m.proto.width, rows, data);
            return 0;
        }
        // TIFF through OIIO, all rows at once: a whole table as given
        // (band_rows() asks for it), bands gathered first.
        const bool whole = y0 == 0 && rows == m.proto.height;
        if (!whole) {
            m.gathered.resize(m.row_bytes * std::size_t(m.proto.height));
            std::memcpy(m.gathered.data() + std::size_t(y0) * m.row_bytes, data,
                        std::size_t(rows) * m.row_bytes);
        }
        if (y0 + rows == m.proto.height)
            plugin::oiio(m.path).write_tiff_table(m.path, m.file->path(), m.proto, m.type,
                                                  whole ? data : m.gathered.data(), m.opts,
                                                  source_date());
        return 0;
    });
}

void TableWriter::finish()
{
    Impl& m = *impl_;
    guarded(m.path, "write", [&] {
        if (m.exr) {
            m.exr->finish({});
            m.exr.reset();
        }
        m.file->commit();
        return 0;
    });
    report(m.opts.progress, 1.0);
    note_written(m.opts.notes, m.path, m.proto.width, m.proto.height, m.proto, m.fmt, m.type, 1,
                 " table");
}

void write_table(const std::string& path, const Image& proto, DataFormat type, const void* data,
                 const WriteOptions& opts)
{
    TableWriter w(path, proto, type, opts);
    w.write_band(0, proto.height, data);
    w.finish();
}

struct ImageWriter::Impl {
    std::string path, fmt, target_cs;
    Image proto; // sizes only, no pixels
    WriteOptions opts;
    DataFormat df = DataFormat::float32;
    std::unique_ptr<detail::OutputFile> file;
    std::unique_ptr<detail::ExrWriter> exr; // EXR: streamed
    Image pending;                          // EXR: rows short of a whole group of chunks
    Image gathered;                         // other formats: every row, for write_image()
    int next_row = 0;                       // rows given so far
};

ImageWriter::ImageWriter(const std::string& path, const Image& proto, const WriteOptions& opts)
    : impl_(std::make_unique<Impl>())
{
    Impl& m        = *impl_;
    m.path         = path;
    m.opts         = opts;
    m.fmt          = output_format_name(path, opts.format);
    m.proto        = like(proto, 0, 0);
    m.proto.width  = proto.width;
    m.proto.height = proto.height;
    check_compression(path, opts);
    if (m.fmt != "openexr" || is_gpu_container(path, opts.format)) {
        m.gathered = like_for_writing(proto, proto.width, proto.height);
        return;
    }
    // As write_exr() opens a one-level file.
    m.df        = resolve_data_format(path, m.proto, opts);
    m.target_cs = stored_colorspace(opts, m.df);
    guarded(path, "write", [&] {
        m.file = std::make_unique<detail::OutputFile>(path);
        m.exr  = std::make_unique<detail::ExrWriter>(path, m.file->path(),
                                                    std::vector<std::pair<int, int>> {
                                                         { proto.width, proto.height } },
                                                    m.proto, m.df, opts,
                                                    exr_attributes(m.proto, m.target_cs, opts),
                                                    false);
        return 0;
    });
    m.pending = like(m.proto, proto.width, 0);
}

ImageWriter::~ImageWriter() = default;

void ImageWriter::write_rows(const Image& band)
{
    Impl& m = *impl_;
    TEXKIT_CHECK(band.width == m.proto.width && band.channels == m.proto.channels
                     && band.height <= m.proto.height - m.next_row,
                 "ImageWriter: more rows than the image has");
    m.next_row += band.height;
    if (!m.exr) {
        std::copy(band.pixels.begin(), band.pixels.end(),
                  m.gathered.row(m.next_row - band.height));
        return;
    }
    // Whole groups of chunks (the ZIP-pays decision is per group, so other
    // bands would store the file otherwise); the rest waits for the next.
    const int group       = m.exr->group_rows(0);
    const std::size_t row = std::size_t(band.width) * std::size_t(band.channels);
    Image& p              = m.pending;
    p.pixels.reserve((std::size_t(group) + std::size_t(band.height)) * row);
    p.pixels.insert(p.pixels.end(), band.pixels.begin(), band.pixels.end());
    p.height += band.height;
    const int n = m.next_row == m.proto.height ? p.height : p.height / group * group;
    if (n == 0)
        return;
    Image rest = like_for_writing(p, p.width, p.height - n);
    std::copy(p.pixels.begin() + std::ptrdiff_t(std::size_t(n) * row), p.pixels.end(),
              rest.pixels.begin());
    p.pixels.resize(std::size_t(n) * row);
    p.height = n;
    guarded(m.path, "write", [&] {
        Image tmp, in_range;
        m.exr->write_band(0, m.next_row - n - rest.height,
                          detail::storable(encoded(p, m.target_cs, tmp, m.opts), m.df, m.path,
                                           in_range));
        return 0;
    });
    std::copy(rest.pixels.begin(), rest.pixels.end(), p.pixels.begin());
    p.pixels.resize(rest.pixels.size());
    p.height = rest.height;
}

void ImageWriter::finish()
{
    Impl& m = *impl_;
    TEXKIT_CHECK(m.next_row == m.proto.height, "ImageWriter: finish before every row");
    if (!m.exr) {
        write_image(m.path, m.gathered, m.opts);
        m.gathered = Image();
        return;
    }
    guarded(m.path, "write", [&] {
        m.exr->finish({});
        m.exr.reset();
        m.file->commit();
        return 0;
    });
    // As write_any() ends.
    report(m.opts.progress, 1.0);
    if (m.opts.notes)
        note_written(m.opts.notes, m.path, m.proto.width, m.proto.height, m.proto, m.fmt, m.df,
                     1);
}

void write_text(const std::string& path, const std::string& text, const Notes& notes)
{
    guarded(path, "write", [&] {
        detail::OutputFile file(path);
        FILE* f = std::fopen(file.path().c_str(), "wb");
        if (!f)
            throw Error(path, "cannot write: " + errno_text());
        bool ok = std::fwrite(text.data(), 1, text.size(), f) == text.size();
        ok      = std::fclose(f) == 0 && ok;
        if (!ok)
            throw Error(path, "cannot write: " + errno_text());
        file.commit();
        return 0;
    });
    note(notes, "wrote " + path + ": " + std::to_string(text.size()) + " bytes of text");
}

void write_image(const std::string& path, const Image& img, const WriteOptions& opts)
{
    write_any(path, { &img }, opts);
}

// ---- Textures, level by level, band by band --------------------------------

struct TextureWriter::Impl {
    std::string path, fmt, target_cs;
    Image proto;
    WriteOptions opts;
    DataFormat df = DataFormat::float32;
    std::vector<std::pair<int, int>> sizes;
    // EXR: streamed.
    std::unique_ptr<detail::OutputFile> file;
    std::unique_ptr<detail::ExrWriter> exr;
    // KTX2, KTX 1 and DDS in a format asked for by name (but ASTC, which
    // astcenc encodes whole): streamed too.
    std::unique_ptr<detail::GpuTextureFile> gpu;
    // Other formats: collected, written by finish().
    std::vector<Image> levels;
    Sha1 hash; // with opts.content_hash: the description, then every band
};

bool texture_streams(const std::string& path, const WriteOptions& opts)
{
    return output_format_name(path, opts.format) == "openexr"
           || (is_gpu_container(path, opts.format) && !opts.gpu_format.empty()
               && gpu_format(opts.gpu_format).codec != GpuCodec::astc);
}

TextureWriter::TextureWriter(const std::string& path,
                             const std::vector<std::pair<int, int>>& sizes, const Image& proto,
                             const WriteOptions& asked)
    : impl_(std::make_unique<Impl>())
{
    // OIIO drops oiio:SHA-1 from files whose Software does not start with
    // "OpenImageIO" or "maketx" (check_texture_metadata_sanity: a texture
    // edited elsewhere would keep a stale hash), so a hashed texture says
    // it is maketx-compatible.
    WriteOptions opts = asked;
    if (opts.content_hash)
        opts.software = "maketx-compatible " + opts.software;
    Impl& m     = *impl_;
    m.path      = path;
    m.opts      = opts;
    m.sizes     = sizes;
    m.proto     = like(proto, 0, 0);
    m.fmt       = output_format_name(path, opts.format);
    m.df        = resolve_data_format(path, proto, opts);
    m.target_cs = stored_colorspace(opts, m.df);
    if (m.fmt != "openexr" && m.fmt != "tiff" && m.fmt != "ktx2" && m.fmt != "ktx"
        && m.fmt != "dds")
        throw usage_error("a MIP-mapped texture must be EXR, TIFF, KTX2, KTX or DDS; '" + path
                          + "' is " + m.fmt);
    check_compression(path, opts);
    if (opts.content_hash) {
        if (m.fmt != "openexr" && m.fmt != "tiff")
            throw usage_error("a content hash (oiio:SHA-1) is for EXR and TIFF textures, "
                              "which OIIO's TextureSystem reads; '"
                              + path + "' is " + m.fmt);
        // What the texels mean, then the texels: equal hashes, equal
        // textures.
        std::string what = std::string("texkit texture 1;") + name_of(data_format_names, m.df)
                           + ";" + (m.proto.colorspace == "data" ? "data" : m.target_cs) + ";"
                           + std::to_string(proto.channels) + ";"
                           + std::to_string(proto.alpha_channel) + ";"
                           + std::to_string(opts.premultiplied_alpha) + ";";
        for (const auto& n : proto.channel_names)
            what += n + ",";
        for (const auto& [w, h] : sizes)
            what += std::to_string(w) + "x" + std::to_string(h) + ",";
        for (const auto& [key, value] : proto.metadata.strings)
            what += ";" + key + "=" + value;
        m.hash.update(what.data(), what.size());
    }
    guarded(path, "write", [&] {
        if (m.fmt == "openexr") {
            m.file = std::make_unique<detail::OutputFile>(path);
            m.exr =
                std::make_unique<detail::ExrWriter>(path, m.file->path(), sizes, m.proto, m.df,
                                                    opts,
                                                    exr_attributes(m.proto, m.target_cs, opts),
                                                    true);
        } else if (texture_streams(path, opts)) {
            // The format is named: nothing in the texels chooses it.
            Image tmp;
            const Image top = encoded(m.proto, "linear", tmp, opts);
            m.gpu = std::make_unique<detail::GpuTextureFile>(path, std::vector { &top }, sizes,
                                                             opts);
        } else {
            for (auto& s : sizes)
                m.levels.push_back(like_for_writing(proto, s.first,
                                                    s.second)); // every row comes in write_band
        }
        return 0;
    });
}

TextureWriter::~TextureWriter() = default;

int TextureWriter::band_height() const
{
    if (impl_->gpu)
        return impl_->gpu->format().block_h;
    return impl_->exr ? std::max(1, impl_->exr->tile_height()) : 1;
}

int TextureWriter::band_rows(int level) const
{
    return impl_->exr ? impl_->exr->group_rows(level) : 64;
}

void TextureWriter::write_band(int level, int y0, const Image& band)
{
    Impl& m = *impl_;
    if (m.opts.content_hash) // bands come in order: level by level, top down
        m.hash.update(band.pixels.data(), band.pixels.size() * sizeof(float));
    guarded(m.path, "write", [&] {
        if (m.exr) {
            Image tmp, in_range;
            m.exr->write_band(level, y0,
                              detail::storable(encoded(band, m.target_cs, tmp, m.opts), m.df,
                                               m.path, in_range));
        } else if (m.gpu) { // as write_gpu_levels converts a level
            Image converted, in_range;
            m.gpu->write_band(level, 0, y0,
                              detail::storable(encoded(band, "linear", converted, m.opts),
                                               DataFormat::float32, m.path, in_range));
        } else { // converted by write_mipmap at the end
            Image& l = m.levels.at(std::size_t(level));
            std::copy(band.pixels.begin(), band.pixels.end(), l.row(y0));
        }
        return 0;
    });
}

void TextureWriter::finish(const std::vector<double>& average)
{
    Impl& m = *impl_;
    // The average in the stored encoding, as the pixels are.
    Image avg(1, 1, int(average.size()));
    avg.alpha_channel = m.proto.alpha_channel;
    avg.colorspace    = m.proto.colorspace;
    for (std::size_t c = 0; c < average.size(); ++c)
        avg.pixels[c] = float(average[c]);
    Image tmp;
    const Image& a = encoded(avg, m.target_cs, tmp, m.opts);
    std::vector<double> stored_avg(a.pixels.begin(), a.pixels.end());
    const std::string sha1 = m.opts.content_hash ? m.hash.hex_digest() : std::string();
    guarded(m.path, "write", [&] {
        if (m.exr) {
            m.exr->finish(stored_avg, sha1);
            m.exr.reset();
            m.file->commit();
            note_written(m.opts.notes, m.path, m.sizes[0].first, m.sizes[0].second, m.proto,
                         m.fmt, m.df, m.sizes.size());
            return 0;
        }
        if (m.gpu) {
            m.gpu->finish();
            m.gpu.reset();
            return 0;
        }
        std::string text = detail::average_color_text(stored_avg);
        for (Image& l : m.levels) {
            l.metadata.strings["oiio:AverageColor"] = text;
            // TIFF has no place for other attributes; OIIO reads this one
            // back from the description, as maketx writes it.
            l.metadata.strings["ImageDescription"] = "oiio:AverageColor=" + text;
            if (!sha1.empty()) { // first, where OIIO's reader looks for it
                l.metadata.strings["oiio:SHA-1"] = sha1;
                l.metadata.strings["ImageDescription"] =
                    "oiio:SHA-1=" + sha1 + " " + l.metadata.strings["ImageDescription"];
            }
        }
        WriteOptions o = m.opts;
        o.colorspace   = m.target_cs;
        write_mipmap(m.path, m.levels, o);
        return 0;
    });
}

} // namespace texkit
