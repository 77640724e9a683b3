#include "texkit/io/io.h"

#include <atomic>
#include <cctype>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cmath>
#include <cstring>
#include <ctime>
#include <memory>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include "exr_header.h"
#include "exr_io.h"
#include "gpu_read.h"
#include "output_file.h"
#include "png_io.h"
#include "plugin.h"
#include "sniff.h"
#include "texkit/core/limits.h"
#include "texkit/core/error.h"
#include "texkit/io/color.h"
#include "texkit/io/gpu.h"

namespace texkit {

namespace {

std::string errno_text()
{
    return std::strerror(errno);
}

// ---- Reading --------------------------------------------------------------

// A whole stream (stdin, a pipe, a FIFO, a device) into memory, bounded by
// the memory budget.
std::vector<unsigned char> read_all(int fd, const std::string& name, uint64_t max_bytes)
{
    const char* what = name == "-" ? "standard input" : "the stream";
    std::vector<unsigned char> data;
    unsigned char buf[1 << 16];
    for (;;) {
        ssize_t n = ::read(fd, buf, sizeof buf);
        if (n < 0) {
            if (errno == EINTR)
                continue;
            throw Error(name, std::string("cannot read ") + what + ": " + errno_text());
        }
        if (n == 0)
            break;
        data.insert(data.end(), buf, buf + n);
        if (data.size() > max_bytes)
            throw Error(name, std::string(what) + " is larger than the memory budget ("
                                  + byte_size_text(max_bytes) + "); raise "
                                  + option("max-memory"));
    }
    return data;
}

// The formats whose readers would spend unbounded time on a hostile file:
// a JPEG of thousands of progressive scans, a TIFF of endless (or looping)
// directories. Counted here, before the reader opens the file.
void check_structure(const std::string& format, const std::string& path,
                     const std::vector<unsigned char>* memory, uint64_t size,
                     const Limits& limits)
{
    if (format != "jpeg" && format != "tiff")
        return;
    std::unique_ptr<FILE, int (*)(FILE*)> file(nullptr, &std::fclose);
    if (!memory) {
        file.reset(std::fopen(path.c_str(), "rb"));
        if (!file)
            throw Error(path, errno_text());
    }
    auto read = [&](uint64_t at, unsigned char* out, std::size_t n) {
        if (memory) {
            if (at + n > memory->size())
                return false;
            std::memcpy(out, memory->data() + at, n);
            return true;
        }
        return fseeko(file.get(), off_t(at), SEEK_SET) == 0
               && std::fread(out, 1, n, file.get()) == n;
    };
    if (format == "tiff") {
        int n = detail::tiff_directories(read, size);
        if (n < 0)
            throw Error(path, "its TIFF directories form a loop: the file is damaged");
        if (n > detail::max_tiff_directories)
            throw Error(path, "has more than " + std::to_string(detail::max_tiff_directories)
                                  + " TIFF directories; texkit reads at most that many");
        return;
    }
    std::vector<unsigned char> whole;
    if (!memory) {
        if (size > limits.max_memory)
            throw Error(path, "the JPEG file is larger than the memory budget; raise "
                                  + option("max-memory"));
        whole.resize(std::size_t(size));
        if (!read(0, whole.data(), whole.size()))
            throw Error(path, "cannot read: " + errno_text());
    }
    int scans = detail::jpeg_scans(memory ? *memory : whole);
    if (scans > detail::max_jpeg_scans)
        throw Error(path, "is a JPEG of more than " + std::to_string(detail::max_jpeg_scans)
                              + " scans (each costs a pass over the whole image); encoders "
                                "write about ten: the file is damaged or hostile");
}

void check_limits(const codec::Header& spec, const Limits& lim, const std::string& file)
{
    if (spec.width < 1 || spec.height < 1 || spec.channels < 1)
        throw Error(file, "invalid image size " + std::to_string(spec.width) + "x"
                              + std::to_string(spec.height) + " with "
                              + std::to_string(spec.channels) + " channels");
    if (spec.depth > 1)
        throw Error(file, "volume images (depth " + std::to_string(spec.depth)
                              + ") are not supported");
    if (spec.deep)
        throw Error(file, "deep images are not supported");
    if (spec.width > lim.max_dimension || spec.height > lim.max_dimension)
        throw Error(file, "image is " + std::to_string(spec.width) + "x"
                              + std::to_string(spec.height) + ", larger than the limit of "
                              + std::to_string(lim.max_dimension) + " texels per side");
    if (spec.channels > max_channels)
        throw Error(file, "image has " + std::to_string(spec.channels)
                              + " channels, more than the limit of "
                              + std::to_string(max_channels));
    uint64_t bytes =
        uint64_t(spec.width) * uint64_t(spec.height) * uint64_t(spec.channels) * 4u;
    if (bytes > lim.max_memory)
        throw Error(file,
                    "image is " + std::to_string(spec.width) + "x" + std::to_string(spec.height)
                        + "x" + std::to_string(spec.channels) + " and needs "
                        + byte_size_text(bytes) + " as float, over the memory budget of "
                        + byte_size_text(lim.max_memory) + "; raise " + option("max-memory"));
}

// No codec packs more than about 1000 texels into a byte of file (deflate's
// limit is 1032:1; even a 1-bit image at that ratio stays far below this
// bound): a header claiming more describes data that is not there, and
// allocating for it would only serve a damaged or hostile file.
void check_plausible(const codec::Header& spec, uint64_t file_size, const std::string& file)
{
    constexpr uint64_t max_ratio = 1u << 20; // float bytes per byte of file
    uint64_t bytes =
        uint64_t(spec.width) * uint64_t(spec.height) * uint64_t(spec.channels) * 4u;
    if (file_size > 0 && bytes / max_ratio > file_size)
        throw Error(file, "claims " + std::to_string(spec.width) + "x"
                              + std::to_string(spec.height) + "x"
                              + std::to_string(spec.channels) + " texels in a file of "
                              + std::to_string(file_size)
                              + " bytes, more than any compression holds: it is damaged");
}

bool builtin_name(const std::string& n)
{
    return n == "linear" || n == "Linear" || n == "sRGB" || n == "srgb" || n == "scene_linear";
}

} // namespace

bool same_file(const std::string& a, const std::string& b)
{
    struct stat sa, sb;
    if (a == "-" || b == "-")
        return false;
    if (stat(a.c_str(), &sa) != 0 || stat(b.c_str(), &sb) != 0)
        return false;
    return sa.st_dev == sb.st_dev && sa.st_ino == sb.st_ino;
}

// Runs f, turning library and system exceptions into an Error about `file`.
template <class F> auto guarded(const std::string& file, const char* doing, F f)
{
    try {
        return f();
    } catch (const Error&) {
        throw;
    } catch (const std::bad_alloc&) {
        throw Error(file, std::string("out of memory trying to ") + doing);
    } catch (const std::exception& e) {
        throw Error(file, std::string("cannot ") + doing + ": " + e.what());
    }
}

struct RowReader::Impl {
    std::string path;
    ReadOptions opts;
    std::vector<unsigned char> memory;      // all of stdin, or the bytes given
    bool in_memory = false;                 // read from `memory`, not `path`
    std::unique_ptr<detail::ExrReader> exr; // EXR, band by band
    std::unique_ptr<codec::Reader> foreign; // other formats, through OIIO
    Image header;
    Image whole; // read whole on first use (other formats; EXR for box3)
    std::map<std::string, std::vector<float>> texkit_floats;
    bool whole_read = false;
    int next_row    = 0;

    void open();
    void read_whole();
    void read_exr(int y0, int y1, float* dst);
    void finish_band(Image& band, int first_row);
};

namespace {

// "W x H, C channels (R,G,B)": the size part of a note; `img` gives the
// channels.
std::string size_text(int width, int height, const Image& img)
{
    std::string t = std::to_string(width) + "x" + std::to_string(height) + ", "
                    + std::to_string(img.channels) + " channel"
                    + (img.channels == 1 ? "" : "s");
    if (!img.channel_names.empty()) {
        t += " (";
        for (std::size_t c = 0; c < img.channel_names.size(); ++c)
            t += (c ? "," : "") + img.channel_names[c];
        t += ")";
    }
    return t;
}

// "wrote PATH: W x H, C channels (R,G,B), FORMAT TYPE[, N MIP levels]":
// the note on each output.
void note_written(const Notes& notes, const std::string& path, int width, int height,
                  const Image& img, const std::string& fmt, DataFormat df, std::size_t levels,
                  const char* kind = "")
{
    if (!notes)
        return;
    std::string t = "wrote " + path + ": " + size_text(width, height, img) + ", " + fmt + " "
                    + name_of(data_format_names, df) + kind;
    if (levels > 1)
        t += ", " + std::to_string(levels) + " MIP levels";
    note(notes, t);
}

} // namespace

void RowReader::Impl::open()
{
    std::string format;
    std::vector<unsigned char> head; // the first 1 MiB: sniffing, and room for EXR part headers
    uint64_t file_size = 0;
    if (!in_memory && path != "-") {
        note_input_file(path);
        struct stat st;
        if (stat(path.c_str(), &st) != 0)
            throw Error(path, errno_text());
        if (S_ISDIR(st.st_mode))
            throw Error(path, "is a folder, not an image file");
        if (access(path.c_str(), R_OK) != 0)
            throw Error(path, errno_text());
        if (!S_ISREG(st.st_mode)) {
            // A pipe, FIFO or device (<(cmd), /dev/stdin): read as a stream,
            // exactly as "-" is.
            int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
            if (fd < 0)
                throw Error(path, errno_text());
            try {
                memory = read_all(fd, path, opts.limits.max_memory);
            } catch (...) {
                ::close(fd);
                throw;
            }
            ::close(fd);
            in_memory = true;
        } else if (st.st_size == 0) {
            throw Error(path, "file is empty");
        }
        file_size = uint64_t(st.st_size);
    }
    if (path == "-" && !in_memory) {
        memory    = read_all(0, path, opts.limits.max_memory);
        in_memory = true;
    }
    if (in_memory) {
        const char* what = path == "-" ? "standard input" : "the data";
        if (memory.empty())
            throw Error(path, std::string(what) + " is empty; expected an image");
        format = detail::sniff_format(memory);
        if (format.empty())
            throw Error(path, std::string(what)
                                  + " is not an image format "
                                    "texkit recognises (EXR, PNG, TIFF, JPEG, "
                                    "HDR, DPX, GIF, PSD, BMP, PNM, DDS, KTX2)");
        head.assign(memory.begin(),
                    memory.begin() + std::min<std::size_t>(memory.size(), 1 << 20));
        file_size = memory.size();
    } else {
        // The content decides the format, not the name (damaged files and
        // misnamed ones are common in the wild).
        head.resize(1 << 20);
        if (FILE* f = std::fopen(path.c_str(), "rb")) {
            head.resize(std::fread(head.data(), 1, head.size(), f));
            std::fclose(f);
        } else {
            head.clear();
        }
        format = detail::sniff_format(head);
    }
    const std::vector<unsigned char>* mem = in_memory ? &memory : nullptr;
    check_structure(format, path, mem, file_size, opts.limits);

    codec::Header info;
    if (format == "openexr") {
        // Sizes first, from texkit's own reading of the header: OpenEXR
        // sizes its tables and buffers from them before we could check.
        detail::exr_precheck(head, file_size, opts.limits, path);
        exr  = std::make_unique<detail::ExrReader>(path, mem);
        info = exr->header_info();
        check_limits(info, opts.limits, path);
        if (int envmap = exr->envmap(); envmap >= 0)
            header.metadata.ints["envmap"] = envmap;
        texkit_floats = exr->texkit_floats();
        if (!exr->usable(info.width, info.height, info.channel_names)) {
            exr.reset(); // subsampled channels: OIIO reads them
            foreign = plugin::oiio(path).open(path, mem, format);
        }
    } else {
        // PNG through libpng, DDS and KTX2 by texkit itself; the rest
        // through OpenImageIO's module.
        foreign = format == "png" ? detail::open_png(path, mem)
                  : format == "dds" || format == "ktx2"
                      ? detail::open_gpu_file(path, mem, format, opts.limits)
                      : plugin::oiio(path).open(path, mem, format);
        info    = foreign->header();
        if (info.format_name == "null")
            throw Error(path, "is not an image (OpenImageIO's 'null' reader took it "
                              "by its name); give a real image file");
        if (info.depth > 1)
            throw Error(path, "volume images (depth " + std::to_string(info.depth)
                                  + ") are not supported");
        if (info.deep)
            throw Error(path, "deep images are not supported");
        check_limits(info, opts.limits, path);
    }
    check_plausible(info, file_size, path);

    std::string colour_note = "data values (no colour conversion)";
    Image& h                = header;
    h.width                 = info.width;
    h.height                = info.height;
    h.channels              = info.channels;
    h.source_format         = info.format;
    h.channel_names.clear();
    for (int c = 0; c < info.channels; ++c) {
        std::string n =
            c < int(info.channel_names.size()) ? info.channel_names[c] : std::string();
        h.channel_names.push_back(n.empty() ? default_channel_names(info.channels)[c] : n);
    }
    h.alpha_channel     = info.alpha_channel;
    h.source_attributes = info.attributes;

    // Colour tag: the option, else the file's, else by storage type.
    if (opts.data) {
        h.colorspace = "data";
    } else {
        std::string tag    = opts.colorspace;
        const char* origin = "given";
        if (tag.empty()) {
            tag    = info.colorspace;
            origin = "from the file";
            if (!tag.empty() && !builtin_name(tag) && !known_colorspace(tag))
                tag.clear(); // e.g. "GammaCorrected2.2": use the default
        } else if (!known_colorspace(tag)) {
            throw usage_error("unknown colour space '" + tag + "'");
        }
        if (tag.empty()) {
            tag = is_integer(h.source_format) ? "sRGB" : "linear";
            origin =
                is_integer(h.source_format) ? "taken for integer data" : "taken for float data";
        }
        h.colorspace = tag;
        colour_note  = "colour space " + printable(tag) + " (" + origin + ")";
    }
    h.source_colorspace = h.colorspace;
    note(opts.notes, "reading " + path + ": " + size_text(h.width, h.height, h) + ", "
                         + info.format_name + " " + name_of(data_format_names, h.source_format)
                         + ", " + colour_note);
}

void RowReader::Impl::read_exr(int y0, int y1, float* dst)
{
    // In pieces only to report progress (each piece still spans many chunks
    // for OpenEXR's threads).
    const int piece       = opts.progress ? std::max(64, header.height / 32) : y1 - y0;
    const std::size_t row = std::size_t(header.width) * std::size_t(header.channels);
    for (int y = y0; y < y1; y += piece) {
        const int e = std::min(y1, y + piece);
        exr->read_rows(y, e, header.channel_names, header.width,
                       dst + std::size_t(y - y0) * row);
        report(opts.progress, double(e) / header.height);
    }
}

void RowReader::Impl::finish_band(Image& band, int first_row)
{
    fix_nonfinite(band, opts.fixnan, path, first_row);
    if (!opts.data)
        convert_colorspace(band, "linear");
}

void RowReader::Impl::read_whole()
{
    whole = like_for_writing(header, header.width, header.height);
    if (exr) {
        read_exr(0, header.height, whole.pixels.data());
    } else {
        foreign->read(whole.pixels.data());
        report(opts.progress, 1.0);
    }
    finish_band(whole, 0);
    whole_read = true;
}

RowReader::RowReader(const std::string& path, const ReadOptions& opts)
    : impl_(std::make_unique<Impl>())
{
    impl_->path = path;
    impl_->opts = opts;
    guarded(path, "read", [&] {
        impl_->open();
        return 0;
    });
}

RowReader::~RowReader() = default;

const Image& RowReader::header() const
{
    return impl_->header;
}

Image RowReader::read_band(int rows)
{
    Impl& m = *impl_;
    return guarded(m.path, "read", [&] {
        int y0 = m.next_row;
        rows   = std::max(0, std::min(rows, m.header.height - y0));
        m.next_row += rows;
        // box3 looks across band edges: it gets the whole image.
        if (m.exr && m.opts.fixnan != FixNan::box3) {
            Image band = like_for_writing(m.header, m.header.width, rows);
            m.read_exr(y0, y0 + rows, band.pixels.data());
            m.finish_band(band, y0);
            return band;
        }
        if (!m.whole_read)
            m.read_whole();
        if (y0 == 0 && rows == m.header.height)
            return std::move(m.whole);
        Image band = like_for_writing(m.whole, m.header.width, rows);
        std::copy(m.whole.row(y0), m.whole.row(y0) + band.value_count(), band.pixels.begin());
        return band;
    });
}

const std::map<std::string, std::vector<float>>& RowReader::texkit_floats() const
{
    return impl_->texkit_floats;
}

void RowReader::read_uint32(uint32_t* dst)
{
    Impl& m = *impl_;
    if (!m.exr)
        throw Error(m.path, "a uint32 table must be an EXR file to be read exactly "
                            "(mksat ... -o TABLE.exr)");
    guarded(m.path, "read", [&] {
        m.exr->read_rows(0, m.header.height, m.header.channel_names, m.header.width, dst);
        return 0;
    });
}

std::vector<Image> read_lower_levels(const std::string& path, const Image& level0,
                                     const Limits& limits)
{
    if (!detail::is_exr_file(path))
        return {};
    return guarded(path, "read",
                   [&] { return detail::read_exr_lower_levels(path, level0, limits); });
}

RowReader::RowReader(std::vector<unsigned char> bytes, const std::string& name,
                     const ReadOptions& opts)
    : impl_(std::make_unique<Impl>())
{
    impl_->path      = name;
    impl_->opts      = opts;
    impl_->memory    = std::move(bytes);
    impl_->in_memory = true;
    guarded(name, "read", [&] {
        impl_->open();
        return 0;
    });
}

Image read_image(const std::string& path, const ReadOptions& opts)
{
    RowReader r(path, opts);
    return r.read_band(r.header().height);
}

Image read_image_from_memory(std::vector<unsigned char> bytes, const std::string& name,
                             const ReadOptions& opts)
{
    RowReader r(std::move(bytes), name, opts);
    return r.read_band(r.header().height);
}

// ---- Writing --------------------------------------------------------------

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
    };
    for (auto& t : table)
        if (key == t.first)
            return t.second;
    throw usage_error("unknown output format '" + key
                      + "' (use exr, tif, tx, png, jpg, hdr, tga, bmp, ppm, dpx, ktx2 or dds)");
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
const Image& encoded(const Image& img, const std::string& cs, Image& tmp)
{
    if (img.colorspace == "data" || same_colorspace(img.colorspace, cs))
        return img;
    tmp = img;
    convert_colorspace(tmp, cs);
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
    detail::ExrWriter w(path, sizes, *levels[0], df, opts,
                        exr_attributes(*levels[0], target_cs, opts), false);
    for (std::size_t l = 0; l < levels.size(); ++l) {
        Image tmp;
        w.write_band(int(l), 0, encoded(*levels[l], target_cs, tmp));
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
    std::vector<Image> converted(levels.size());
    std::vector<const Image*> stored;
    for (std::size_t li = 0; li < levels.size(); ++li)
        stored.push_back(&encoded(*levels[li], target_cs, converted[li]));
    bool data = levels[0]->colorspace == "data";
    plugin::oiio(target).write(target, file_path, stored, fmt, df, opts,
                               data ? std::string() : target_cs, source_date());
}

// KTX2 and DDS (texkit/io/gpu.h): the levels in linear light (or data),
// encoded to the GPU format.
void write_gpu_levels(const std::string& path, const std::vector<const Image*>& levels,
                      const WriteOptions& opts)
{
    std::vector<Image> converted(levels.size()); // only where not linear already
    std::vector<std::vector<const Image*>> linear(levels.size());
    for (std::size_t l = 0; l < levels.size(); ++l)
        linear[l].push_back(&encoded(*levels[l], "linear", converted[l]));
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

void write_table(const std::string& path, const Image& proto, DataFormat type, const void* data,
                 const WriteOptions& opts)
{
    std::string fmt = output_format_name(path, opts.format);
    if (fmt != "openexr" && fmt != "tiff")
        throw usage_error("a table must be written as .exr or .tif; '" + path + "' is " + fmt);
    if (fmt == "openexr" && type == DataFormat::float64)
        throw usage_error("EXR has no double type; write a .tif for " + option("type")
                          + " double");
    check_compression(path, opts);
    Image meta  = like(proto, 0, 0);
    meta.width  = proto.width; // sizes only; no pixels
    meta.height = proto.height;
    guarded(path, "write", [&] {
        detail::OutputFile file(path);
        if (fmt == "openexr") {
            detail::ExrWriter w(file.path(), { { proto.width, proto.height } }, meta, type,
                                opts, exr_attributes(meta, "data", opts), false);
            w.write_raw_band(0, 0, proto.width, proto.height, data);
            w.finish({});
        } else {
            plugin::oiio(path).write_tiff_table(path, file.path(), proto, type, data, opts,
                                                source_date());
        }
        file.commit();
        return 0;
    });
    report(opts.progress, 1.0);
    note_written(opts.notes, path, proto.width, proto.height, proto, fmt, type, 1, " table");
}

void write_text(const std::string& path, const std::string& text)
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
    // Other formats: collected, written by finish().
    std::vector<Image> levels;
};

TextureWriter::TextureWriter(const std::string& path,
                             const std::vector<std::pair<int, int>>& sizes, const Image& proto,
                             const WriteOptions& opts)
    : impl_(std::make_unique<Impl>())
{
    Impl& m     = *impl_;
    m.path      = path;
    m.opts      = opts;
    m.sizes     = sizes;
    m.proto     = like(proto, 0, 0);
    m.fmt       = output_format_name(path, opts.format);
    m.df        = resolve_data_format(path, proto, opts);
    m.target_cs = stored_colorspace(opts, m.df);
    if (m.fmt != "openexr" && m.fmt != "tiff" && m.fmt != "ktx2" && m.fmt != "dds")
        throw usage_error("a MIP-mapped texture must be EXR, TIFF, KTX2 or DDS; '" + path
                          + "' is " + m.fmt);
    check_compression(path, opts);
    guarded(path, "write", [&] {
        if (m.fmt == "openexr") {
            m.file = std::make_unique<detail::OutputFile>(path);
            m.exr =
                std::make_unique<detail::ExrWriter>(m.file->path(), sizes, m.proto, m.df, opts,
                                                    exr_attributes(m.proto, m.target_cs, opts),
                                                    true);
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
    return impl_->exr ? std::max(1, impl_->exr->tile_height()) : 1;
}

void TextureWriter::write_band(int level, int y0, const Image& band)
{
    Impl& m = *impl_;
    guarded(m.path, "write", [&] {
        if (m.exr) {
            Image tmp;
            m.exr->write_band(level, y0, encoded(band, m.target_cs, tmp));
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
    const Image& a = encoded(avg, m.target_cs, tmp);
    std::vector<double> stored_avg(a.pixels.begin(), a.pixels.end());
    guarded(m.path, "write", [&] {
        if (m.exr) {
            m.exr->finish(stored_avg);
            m.exr.reset();
            m.file->commit();
            note_written(m.opts.notes, m.path, m.sizes[0].first, m.sizes[0].second, m.proto,
                         m.fmt, m.df, m.sizes.size());
            return 0;
        }
        std::string text = detail::average_color_text(stored_avg);
        for (Image& l : m.levels) {
            l.metadata.strings["oiio:AverageColor"] = text;
            // TIFF has no place for other attributes; OIIO reads this one
            // back from the description, as maketx writes it.
            l.metadata.strings["ImageDescription"] = "oiio:AverageColor=" + text;
        }
        WriteOptions o = m.opts;
        o.colorspace   = m.target_cs;
        write_mipmap(m.path, m.levels, o);
        return 0;
    });
}

} // namespace texkit
