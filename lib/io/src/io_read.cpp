// Reading: the format from the file's magic bytes, texkit's own readers
// (EXR, PNG, DDS, KTX2) or OpenImageIO's module, limits before any pixel.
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
#include "texkit/io/color.h"
#include "texkit/io/gpu.h"
#include "texkit/io/io.h"

#include "exr/exr_header.h"
#include "exr/exr_io.h"
#include "gpu/gpu_read.h"
#include "io_common.h"
#include "jpeg/jpeg_io.h"
#include "oiio/plugin.h"
#include "output_file.h"
#include "png/png_io.h"
#include "sniff.h"
#include "targa/tga_io.h"
#include "tiff/tiff_read.h"

namespace texkit {

using detail::errno_text;
using detail::guarded;
using detail::size_text;

int rows_within_budget(const Image& header, int wanted, const Limits& limits)
{
    const uint64_t row = uint64_t(header.width) * uint64_t(std::max(1, header.channels)) * 4u;
    const uint64_t fit =
        std::max<uint64_t>(1, limits.max_memory / 4 / std::max<uint64_t>(row, 1));
    return int(std::max<uint64_t>(1, std::min<uint64_t>({ uint64_t(std::max(wanted, 1)), fit,
                                                          uint64_t(header.height) })));
}

void check_memory_budget(const std::string& path, uint64_t width, uint64_t height, int channels,
                         const Limits& limits, const std::string& what)
{
    const uint64_t bytes = width * height * uint64_t(std::max(1, channels)) * 4u;
    if (bytes > limits.max_memory)
        throw Error(path, what + " is " + std::to_string(width) + "x" + std::to_string(height)
                              + "x" + std::to_string(channels) + " and needs "
                              + byte_size_text(bytes) + " as float, over the memory budget of "
                              + byte_size_text(limits.max_memory) + "; raise "
                              + option("max-memory"));
}

namespace {

// A Targa has no magic number: its name says (.tga in any case).
bool is_tga_name(const std::string& path)
{
    if (path.size() < 4)
        return false;
    std::string ext = path.substr(path.size() - 4);
    for (char& c : ext)
        c = char(std::tolower(static_cast<unsigned char>(c)));
    return ext == ".tga";
}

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

// The file at `path` whole (a pipe or FIFO read as a stream), bounded by
// the memory budget.
std::vector<unsigned char> read_path(const std::string& path, uint64_t max_bytes)
{
    int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0)
        throw Error(path, errno_text());
    try {
        std::vector<unsigned char> bytes = read_all(fd, path, max_bytes);
        ::close(fd);
        return bytes;
    } catch (...) {
        ::close(fd);
        throw;
    }
}

} // namespace

std::vector<unsigned char> read_file_bytes(const std::string& path, uint64_t max_bytes)
{
    if (path == "-")
        return read_all(0, path, max_bytes);
    note_input_file(path);
    struct stat st;
    if (stat(path.c_str(), &st) != 0)
        throw Error(path, errno_text());
    if (S_ISDIR(st.st_mode))
        throw Error(path, "is a folder, not a file");
    if (S_ISREG(st.st_mode) && uint64_t(st.st_size) > max_bytes)
        throw Error(path, "is larger than the memory budget (" + byte_size_text(max_bytes)
                              + "); raise " + option("max-memory"));
    return read_path(path, max_bytes);
}

namespace {

// The formats whose readers would spend unbounded time on a hostile file:
// a JPEG of thousands of progressive scans, a TIFF of endless (or looping)
// directories. Counted here, before the reader opens the file.
void check_structure(const std::string& format, const std::string& path,
                     const std::vector<unsigned char>* memory, uint64_t size,
                     const Limits& limits)
{
    if (format != "jpeg" && format != "tiff" && format != "psd")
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
    if (format == "psd") {
        if (std::string problem = detail::psd_image_data_problem(read, size); !problem.empty())
            throw Error(path, problem);
        return;
    }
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

// The band of `rows` rows a read is about to allocate, when the caller
// streams (the whole image was checked at the header otherwise).
void check_band(const Image& header, int rows, const ReadOptions& opts, const std::string& path)
{
    if (!opts.in_bands)
        return;
    check_memory_budget(path, uint64_t(header.width), uint64_t(rows), header.channels,
                        opts.limits,
                        rows == header.height
                            ? "image"
                            : "a band of " + std::to_string(rows) + " rows of the image");
}

void check_limits(const codec::Header& spec, const Limits& lim, const std::string& file,
                  bool in_bands)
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
    if (!in_bands)
        check_memory_budget(file, uint64_t(spec.width), uint64_t(spec.height), spec.channels,
                            lim);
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
            memory    = read_path(path, opts.limits.max_memory);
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
        check_limits(info, opts.limits, path, opts.in_bands);
        if (int envmap = exr->envmap(); envmap >= 0)
            header.metadata.ints["envmap"] = envmap;
        texkit_floats = exr->texkit_floats();
        if (!exr->usable(info.width, info.height, info.channel_names)) {
            exr.reset(); // subsampled channels: OIIO reads them
            foreign = plugin::oiio(path).open(path, mem, format);
        }
    } else {
        // PNG through libpng, JPEG through libjpeg, TIFF through libtiff,
        // Targa, DDS and KTX2 by texkit itself; the rest through
        // OpenImageIO's module.
        if (format == "ktx")
            throw Error(path, "is KTX 1, which texkit writes for Filament's loaders but does "
                              "not read; give the image it was made from, or a .ktx2");
        if (format == "jpeg")
            foreign = detail::open_jpeg(path, mem); // null: OIIO's (CMYK, 12-bit)
        if (format == "tiff")
            foreign = detail::open_tiff(path, mem, opts.limits); // null: OIIO's
        if (format.empty() && !mem && is_tga_name(path) && file_size <= opts.limits.max_memory)
            foreign =
                detail::open_tga(path, read_path(path, opts.limits.max_memory)); // null: OIIO's
        if (!foreign)
            foreign = format == "png" ? detail::open_png(path, mem)
                      : format == "dds" || format == "ktx2"
                          ? detail::open_gpu_file(path, mem, format, opts.limits)
                          : plugin::oiio(path).open(path, mem, format);
        info = foreign->header();
        if (info.format_name == "null")
            throw Error(path, "is not an image (OpenImageIO's 'null' reader took it "
                              "by its name); give a real image file");
        if (info.depth > 1)
            throw Error(path, "volume images (depth " + std::to_string(info.depth)
                                  + ") are not supported");
        if (info.deep)
            throw Error(path, "deep images are not supported");
        check_limits(info, opts.limits, path, opts.in_bands);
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
    // OpenEXR's colour is premultiplied by its alpha (the format's rule);
    // PNG, TGA, GPU files and what OIIO reads unassociated are straight.
    if (format == "openexr" && h.alpha_channel >= 0)
        h.source_attributes["texkit:alpha"] = "premultiplied";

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
        const bool untagged = tag.empty();
        if (untagged) {
            tag = is_integer(h.source_format) ? "sRGB" : "linear";
            origin =
                is_integer(h.source_format) ? "taken for integer data" : "taken for float data";
        }
        if (is_data_colorspace(tag)) {
            h.colorspace = "data";
            colour_note  = "data values (colour space " + printable(tag) + ", " + origin
                          + "; no colour conversion)";
        } else if (untagged && is_integer(h.source_format) && h.channels == 1) {
            // A roughness, height or mask map: what one integer channel
            // with no colour tag almost always is.
            h.colorspace = "data";
            colour_note  = "data values (one channel, no colour tag: no colour conversion; "
                          + option("colorspace") + " sRGB reads it as colour)";
        } else {
            h.colorspace = tag;
            colour_note  = "colour space " + printable(tag) + " (" + origin + ")";
        }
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
    if (header.colorspace == "data")
        return;
    convert_colorspace(band, "linear", header.source_attributes.count("texkit:alpha") > 0);
    if (opts.clamp_negative || opts.clamp_max > 0) {
        const float lo = opts.clamp_negative ? 0.0f : -std::numeric_limits<float>::max();
        const float hi =
            opts.clamp_max > 0 ? float(opts.clamp_max) : std::numeric_limits<float>::max();
        const int nc = band.channels;
        for (std::size_t i = 0; i < band.pixels.size(); ++i)
            if (int(i % std::size_t(nc)) != band.alpha_channel)
                band.pixels[i] = std::clamp(band.pixels[i], lo, hi);
    }
}

void RowReader::Impl::read_whole()
{
    check_band(header, header.height, opts, path);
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
            check_band(m.header, rows, m.opts, m.path);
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

Image RowReader::read_rows(int y0, int rows)
{
    Impl& m = *impl_;
    TEXKIT_CHECK(y0 >= 0 && rows >= 0 && rows <= m.header.height - y0,
                 "RowReader::read_rows outside the image");
    return guarded(m.path, "read", [&] {
        check_band(m.header, rows, m.opts, m.path);
        Image band = like_for_writing(m.header, m.header.width, rows);
        if (m.exr && m.opts.fixnan != FixNan::box3) {
            m.exr->read_rows(y0, y0 + rows, m.header.channel_names, m.header.width,
                             band.pixels.data());
            m.finish_band(band, y0);
            return band;
        }
        if (!m.whole_read)
            m.read_whole();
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

std::vector<Image> RowReader::read_lower_levels(const Image& level0)
{
    Impl& m = *impl_;
    TEXKIT_CHECK(m.next_row == m.header.height, "read_lower_levels before all of level 0");
    if (!m.exr)
        return {};
    return guarded(m.path, "read", [&] {
        auto levels = m.exr->lower_levels(level0, m.path, m.opts.limits);
        m.exr.reset(); // it reads nothing more
        return levels;
    });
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

} // namespace texkit
