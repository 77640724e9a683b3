#include "texkit/io.h"

#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <memory>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>

#include "exr_io.h"
#include "texkit/error.h"

namespace texkit {

namespace {

// ---- Temporary outputs, removable from a signal handler -------------------

constexpr int max_temps = 64;
constexpr int max_path  = 4096;
char g_temp_paths[max_temps][max_path];
std::atomic<bool> g_temp_used[max_temps];

int register_temp(const std::string& path)
{
    if (path.size() >= max_path)
        return -1;
    for (int i = 0; i < max_temps; ++i) {
        bool expected = false;
        if (g_temp_used[i].compare_exchange_strong(expected, true)) {
            std::memcpy(g_temp_paths[i], path.c_str(), path.size() + 1);
            return i;
        }
    }
    return -1;
}

void unregister_temp(int slot)
{
    if (slot >= 0)
        g_temp_used[slot].store(false);
}

std::string errno_text() { return std::strerror(errno); }

std::string dirname_of(const std::string& path)
{
    auto slash = path.rfind('/');
    if (slash == std::string::npos)
        return ".";
    if (slash == 0)
        return "/";
    return path.substr(0, slash);
}

std::string basename_of(const std::string& path)
{
    auto slash = path.rfind('/');
    return slash == std::string::npos ? path : path.substr(slash + 1);
}

// A temporary file beside `final_path`, renamed onto it by commit() and
// removed by the destructor otherwise.
class AtomicFile {
public:
    explicit AtomicFile(const std::string& final_path) : final_(final_path)
    {
        std::string dir = dirname_of(final_path);
        struct stat st;
        if (stat(dir.c_str(), &st) != 0)
            throw Error(final_path, "cannot write: folder " + dir + ": "
                                        + errno_text());
        if (!S_ISDIR(st.st_mode))
            throw Error(final_path, "cannot write: " + dir + " is not a folder");
        std::string templ = dir + "/." + basename_of(final_path)
                            + ".texkit-XXXXXX";
        std::vector<char> buf(templ.begin(), templ.end());
        buf.push_back('\0');
        int fd = mkstemp(buf.data());
        if (fd < 0)
            throw Error(final_path, "cannot write in folder " + dir + ": "
                                        + errno_text());
        temp_ = buf.data();
        slot_ = register_temp(temp_);
        // mkstemp makes the file 0600; give it the usual 0666 & ~umask.
        mode_t mask = umask(0);
        umask(mask);
        fchmod(fd, 0666 & ~mask);
        close(fd);
    }
    AtomicFile(const AtomicFile&) = delete;
    AtomicFile& operator=(const AtomicFile&) = delete;
    ~AtomicFile()
    {
        if (!committed_)
            unlink(temp_.c_str());
        unregister_temp(slot_);
    }
    const std::string& path() const { return temp_; }
    void commit()
    {
        if (rename(temp_.c_str(), final_.c_str()) != 0)
            throw Error(final_, "cannot rename the finished output into place: "
                                    + errno_text());
        committed_ = true;
    }

private:
    std::string final_, temp_;
    int slot_       = -1;
    bool committed_ = false;
};

// ---- Reading --------------------------------------------------------------

std::vector<unsigned char> read_all_stdin(uint64_t max_bytes)
{
    std::vector<unsigned char> data;
    unsigned char buf[1 << 16];
    for (;;) {
        ssize_t n = ::read(0, buf, sizeof buf);
        if (n < 0) {
            if (errno == EINTR)
                continue;
            throw Error("-", "cannot read standard input: " + errno_text());
        }
        if (n == 0)
            break;
        data.insert(data.end(), buf, buf + n);
        if (data.size() > max_bytes)
            throw Error("-", "standard input is larger than the memory budget ("
                                 + std::to_string(max_bytes >> 20)
                                 + " MiB); raise --max-memory");
    }
    return data;
}

// The OIIO format of an in-memory file, from its magic bytes ("" if unknown).
std::string sniff_format(const std::vector<unsigned char>& d)
{
    auto starts = [&](const char* magic, std::size_t n) {
        return d.size() >= n && std::memcmp(d.data(), magic, n) == 0;
    };
    if (starts("\x76\x2f\x31\x01", 4))
        return "openexr";
    if (starts("\x89PNG", 4))
        return "png";
    if (starts("II*\0", 4) || starts("MM\0*", 4))
        return "tiff";
    if (starts("\xff\xd8\xff", 3))
        return "jpeg";
    if (starts("#?RADIANCE", 10) || starts("#?RGBE", 6))
        return "hdr";
    if (starts("SDPX", 4) || starts("XPDS", 4))
        return "dpx";
    if (starts("GIF8", 4))
        return "gif";
    if (starts("8BPS", 4))
        return "psd";
    if (starts("BM", 2))
        return "bmp";
    if (d.size() >= 2 && d[0] == 'P' && d[1] >= '1' && d[1] <= '6')
        return "pnm";
    return "";
}

DataFormat from_typedesc(OIIO::TypeDesc t)
{
    switch (t.basetype) {
    case OIIO::TypeDesc::UINT8: return DataFormat::uint8;
    case OIIO::TypeDesc::UINT16: return DataFormat::uint16;
    case OIIO::TypeDesc::UINT32: return DataFormat::uint32;
    case OIIO::TypeDesc::INT8: return DataFormat::int8;
    case OIIO::TypeDesc::INT16: return DataFormat::int16;
    case OIIO::TypeDesc::HALF: return DataFormat::half;
    case OIIO::TypeDesc::DOUBLE: return DataFormat::float64;
    default: return DataFormat::float32;
    }
}

OIIO::TypeDesc to_typedesc(DataFormat f)
{
    switch (f) {
    case DataFormat::uint8: return OIIO::TypeDesc::UINT8;
    case DataFormat::uint16: return OIIO::TypeDesc::UINT16;
    case DataFormat::uint32: return OIIO::TypeDesc::UINT32;
    case DataFormat::int8: return OIIO::TypeDesc::INT8;
    case DataFormat::int16: return OIIO::TypeDesc::INT16;
    case DataFormat::half: return OIIO::TypeDesc::HALF;
    case DataFormat::float64: return OIIO::TypeDesc::DOUBLE;
    default: return OIIO::TypeDesc::FLOAT;
    }
}

void check_limits(const OIIO::ImageSpec& spec, const Limits& lim,
                  const std::string& file)
{
    if (spec.width < 1 || spec.height < 1 || spec.nchannels < 1)
        throw Error(file, "invalid image size " + std::to_string(spec.width)
                              + "x" + std::to_string(spec.height) + " with "
                              + std::to_string(spec.nchannels) + " channels");
    if (spec.depth > 1)
        throw Error(file, "volume images (depth "
                              + std::to_string(spec.depth) + ") are not supported");
    if (spec.deep)
        throw Error(file, "deep images are not supported");
    if (spec.width > lim.max_dimension || spec.height > lim.max_dimension)
        throw Error(file, "image is " + std::to_string(spec.width) + "x"
                              + std::to_string(spec.height)
                              + ", larger than the limit of "
                              + std::to_string(lim.max_dimension)
                              + " texels per side");
    if (spec.nchannels > lim.max_channels)
        throw Error(file, "image has " + std::to_string(spec.nchannels)
                              + " channels, more than the limit of "
                              + std::to_string(lim.max_channels));
    uint64_t bytes = uint64_t(spec.width) * uint64_t(spec.height)
                     * uint64_t(spec.nchannels) * 4u;
    if (bytes > lim.max_memory)
        throw Error(file, "image is " + std::to_string(spec.width) + "x"
                              + std::to_string(spec.height) + "x"
                              + std::to_string(spec.nchannels) + " and needs "
                              + std::to_string(bytes >> 20)
                              + " MiB as float, over the memory budget of "
                              + std::to_string(lim.max_memory >> 20)
                              + " MiB; raise --max-memory");
}

std::string oiio_error(const std::string& fallback)
{
    std::string e = OIIO::geterror();
    return e.empty() ? fallback : e;
}

// $SOURCE_DATE_EPOCH as "YYYY:MM:DD HH:MM:SS" UTC, else "".
std::string source_date()
{
    const char* env = std::getenv("SOURCE_DATE_EPOCH");
    if (!env || !*env)
        return "";
    char* end = nullptr;
    long long t = std::strtoll(env, &end, 10);
    if (*end != '\0' || t < 0)
        return "";
    time_t tt = time_t(t);
    struct tm tmv;
    gmtime_r(&tt, &tmv);
    char buf[32];
    std::strftime(buf, sizeof buf, "%Y:%m:%d %H:%M:%S", &tmv);
    return buf;
}

bool builtin_name(const std::string& n)
{
    return n == "linear" || n == "Linear" || n == "sRGB" || n == "srgb"
           || n == "scene_linear";
}

}  // namespace

void remove_temporary_outputs() noexcept
{
    for (int i = 0; i < max_temps; ++i)
        if (g_temp_used[i].load())
            unlink(g_temp_paths[i]);
}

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
template<class F> auto guarded(const std::string& file, const char* doing, F f)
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
    std::vector<unsigned char> memory;  // all of stdin
    std::unique_ptr<OIIO::Filesystem::IOMemReader> proxy;
    std::unique_ptr<OIIO::ImageInput> in;
    std::unique_ptr<detail::ExrReader> exr;  // band-by-band EXR reading
    Image header;
    Image whole;  // the other formats: read whole on first use
    bool whole_read = false;
    int next_row    = 0;

    void open();
    void read_whole();
    void finish_band(Image& band, int first_row);
};

void RowReader::Impl::open()
{
    OIIO::ImageSpec config;
    config.attribute("oiio:UnassociatedAlpha", 1);
    if (path == "-") {
        memory = read_all_stdin(opts.limits.max_memory);
        if (memory.empty())
            throw Error(path, "standard input is empty; expected an image");
        std::string format = sniff_format(memory);
        if (format.empty())
            throw Error(path, "standard input is not an image format "
                              "texkit recognises (EXR, PNG, TIFF, JPEG, "
                              "HDR, DPX, GIF, PSD, BMP, PNM)");
        proxy = std::make_unique<OIIO::Filesystem::IOMemReader>(memory.data(),
                                                                memory.size());
        void* ptr = proxy.get();
        config.attribute("oiio:ioproxy", OIIO::TypeDesc::PTR, &ptr);
        in = OIIO::ImageInput::create(format, false, &config, proxy.get());
        if (!in || !in->supports("ioproxy"))
            throw Error(path, "cannot read " + format + " from standard input");
        OIIO::ImageSpec opened;
        if (!in->open("stdin." + format, opened, config))
            throw Error(path, "not a readable " + format + " image: "
                                  + in->geterror());
    } else {
        struct stat st;
        if (stat(path.c_str(), &st) != 0)
            throw Error(path, errno_text());
        if (S_ISDIR(st.st_mode))
            throw Error(path, "is a folder, not an image file");
        if (st.st_size == 0)
            throw Error(path, "file is empty");
        if (access(path.c_str(), R_OK) != 0)
            throw Error(path, errno_text());
        // The content decides the format, not the name (damaged files and
        // misnamed ones are common in the wild).
        std::vector<unsigned char> magic(16, 0);
        if (FILE* f = std::fopen(path.c_str(), "rb")) {
            magic.resize(std::fread(magic.data(), 1, magic.size(), f));
            std::fclose(f);
        }
        std::string format = sniff_format(magic);
        if (!format.empty()) {
            in = OIIO::ImageInput::create(format, false, &config);
            OIIO::ImageSpec opened;
            if (!in || !in->open(path, opened, config))
                throw Error(path, "not a readable " + format + " image ("
                                      + (in ? in->geterror() : oiio_error("no reader"))
                                      + ")");
        } else {
            in = OIIO::ImageInput::open(path, &config);
            if (!in)
                throw Error(path, "not an image file texkit can read ("
                                      + oiio_error("unknown format") + ")");
        }
    }

    const OIIO::ImageSpec spec = in->spec();
    check_limits(spec, opts.limits, path);
    Image& h        = header;
    h.width         = spec.width;
    h.height        = spec.height;
    h.channels      = spec.nchannels;
    h.source_format = from_typedesc(spec.format);
    h.channel_names.clear();
    for (int c = 0; c < spec.nchannels; ++c) {
        std::string n = c < int(spec.channelnames.size()) ? spec.channelnames[c]
                                                          : std::string();
        h.channel_names.push_back(n.empty() ? default_channel_names(spec.nchannels)[c]
                                            : n);
    }
    h.alpha_channel = spec.alpha_channel;

    // Colour tag: the option, else the file's, else by storage type.
    if (opts.data) {
        h.colorspace = "data";
    } else {
        std::string tag = opts.colorspace;
        if (tag.empty()) {
            tag = spec.get_string_attribute("oiio:ColorSpace");
            if (!tag.empty() && !builtin_name(tag) && !known_colorspace(tag))
                tag.clear();  // e.g. "GammaCorrected2.2": use the default
        } else if (!known_colorspace(tag)) {
            throw usage_error("unknown colour space '" + tag + "'");
        }
        if (tag.empty())
            tag = is_integer(h.source_format) ? "sRGB" : "linear";
        h.colorspace = tag;
    }
    h.source_colorspace = h.colorspace;

    // box3 looks across band edges: it gets the whole image.
    if (std::strcmp(in->format_name(), "openexr") == 0
        && opts.fixnan != FixNan::box3) {
        auto r = std::make_unique<detail::ExrReader>(path, path == "-" ? &memory : nullptr);
        if (r->usable(h.width, h.height, h.channel_names))
            exr = std::move(r);
    }
    if (std::strcmp(in->format_name(), "openexr") == 0) {
        int envmap = exr ? exr->envmap()
                         : detail::ExrReader(path, path == "-" ? &memory : nullptr).envmap();
        if (envmap >= 0)
            h.metadata.ints["envmap"] = envmap;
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
    if (!in->read_image(0, 0, 0, header.channels, OIIO::TypeFloat,
                        whole.pixels.data()))
        throw Error(path, "cannot read pixels: " + oiio_error(in->geterror()));
    in->close();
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

const Image& RowReader::header() const { return impl_->header; }

Image RowReader::read_band(int rows)
{
    Impl& m = *impl_;
    return guarded(m.path, "read", [&] {
        int y0 = m.next_row;
        rows   = std::max(0, std::min(rows, m.header.height - y0));
        m.next_row += rows;
        if (m.exr) {
            Image band = like_for_writing(m.header, m.header.width, rows);
            m.exr->read_rows(y0, y0 + rows, m.header.channel_names,
                             m.header.width, band.pixels.data());
            m.finish_band(band, y0);
            return band;
        }
        if (!m.whole_read)
            m.read_whole();
        if (y0 == 0 && rows == m.header.height)
            return std::move(m.whole);
        Image band = like_for_writing(m.whole, m.header.width, rows);
        std::copy(m.whole.row(y0), m.whole.row(y0) + band.value_count(),
                  band.pixels.begin());
        return band;
    });
}

Image read_image(const std::string& path, const ReadOptions& opts)
{
    RowReader r(path, opts);
    return r.read_band(r.header().height);
}

// ---- Writing --------------------------------------------------------------

std::string output_format_name(const std::string& path,
                               const std::string& format)
{
    std::string key = format;
    if (key.empty()) {
        if (path == "-")
            return "openexr";
        auto dot = path.rfind('.');
        auto slash = path.rfind('/');
        if (dot == std::string::npos
            || (slash != std::string::npos && dot < slash))
            throw usage_error("cannot tell the output format of '" + path
                              + "' without an extension; add one or use --format");
        key = OIIO::Strutil::lower(path.substr(dot + 1));
    }
    static const std::pair<const char*, const char*> table[] = {
        { "exr", "openexr" }, { "openexr", "openexr" }, { "tif", "tiff" },
        { "tiff", "tiff" },   { "tx", "tiff" },         { "tex", "tiff" },
        { "png", "png" },     { "jpg", "jpeg" },        { "jpeg", "jpeg" },
        { "hdr", "hdr" },     { "rgbe", "hdr" },        { "tga", "targa" },
        { "targa", "targa" }, { "bmp", "bmp" },         { "ppm", "pnm" },
        { "pgm", "pnm" },     { "pnm", "pnm" },         { "dpx", "dpx" },
    };
    for (auto& t : table)
        if (key == t.first)
            return t.second;
    throw usage_error("unknown output format '" + key
                      + "' (use exr, tif, tx, png, jpg, hdr, tga, bmp, ppm or dpx)");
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
        if (want == DataFormat::uint8 || want == DataFormat::uint16
            || want == DataFormat::int8 || want == DataFormat::int16)
            return DataFormat::half;
        if (want == DataFormat::float64)
            return DataFormat::float32;
        return want;
    }
    if (fmt == "tiff")
        return want;
    if (fmt == "png" || fmt == "pnm")
        return want == DataFormat::uint16 ? DataFormat::uint16
                                          : DataFormat::uint8;
    if (fmt == "hdr")
        return DataFormat::float32;
    if (fmt == "dpx")
        return want == DataFormat::uint8 ? DataFormat::uint8
                                         : DataFormat::uint16;
    return DataFormat::uint8;  // jpeg, targa, bmp
}

namespace {

// The header strings of an EXR that texkit writes.
std::vector<std::pair<std::string, std::string>>
exr_attributes(const Image& proto, const std::string& target_cs,
               const WriteOptions& opts)
{
    std::vector<std::pair<std::string, std::string>> attrs;
    if (proto.colorspace != "data")
        attrs.emplace_back("oiio:ColorSpace", target_cs);
    if (!opts.software.empty())
        attrs.emplace_back("Software", opts.software);
    if (!source_date().empty())
        attrs.emplace_back("capDate", source_date());  // OIIO's "DateTime"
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

void refuse_terminal(const std::string& path)
{
    if (path == "-" && isatty(1))
        throw usage_error("refusing to write an image to a terminal; "
                          "redirect standard output or use -o FILE");
}

// Writes a tiled image tile by tile, in order, each edge tile padded with
// zeros: OIIO's whole-image tiled write leaves the padding of edge tiles
// uninitialised, so the compressed bytes changed from run to run.
bool write_tiles_padded(OIIO::ImageOutput& out, const Image& img,
                        const OIIO::ImageSpec& spec)
{
    const int tw = spec.tile_width, th = spec.tile_height, nc = img.channels;
    std::vector<float> tile(std::size_t(tw) * th * nc);
    for (int ty = 0; ty < img.height; ty += th)
        for (int tx = 0; tx < img.width; tx += tw) {
            std::fill(tile.begin(), tile.end(), 0.0f);
            int w = std::min(tw, img.width - tx), h = std::min(th, img.height - ty);
            for (int y = 0; y < h; ++y)
                std::copy(img.at(tx, ty + y), img.at(tx, ty + y) + std::size_t(w) * nc,
                          tile.begin() + std::size_t(y) * tw * nc);
            if (!out.write_tile(tx, ty, 0, OIIO::TypeFloat, tile.data()))
                return false;
        }
    return true;
}

// EXR goes through OpenEXR directly (exr_io.h), each level in one band.
void write_exr(const std::string& target, const std::string& path,
               const std::vector<const Image*>& levels, const WriteOptions& opts,
               std::vector<unsigned char>* memory_out)
{
    DataFormat df = resolve_data_format(target, *levels[0], opts);
    std::string target_cs = stored_colorspace(opts, df);
    std::vector<std::pair<int, int>> sizes;
    for (const Image* img : levels)
        sizes.emplace_back(img->width, img->height);
    detail::ExrWriter w(path, memory_out, sizes, *levels[0], df, opts,
                        exr_attributes(*levels[0], target_cs, opts), false);
    for (std::size_t l = 0; l < levels.size(); ++l) {
        Image tmp;
        w.write_band(int(l), 0, encoded(*levels[l], target_cs, tmp));
    }
    w.finish({});
}

// Writes every level through one ImageOutput (to a file or a memory proxy).
void write_levels(const std::string& target, const std::string& oiio_path,
                  const std::vector<const Image*>& levels,
                  const WriteOptions& opts,
                  OIIO::Filesystem::IOProxy* proxy,
                  std::vector<unsigned char>* memory_out)
{
    std::string fmt = output_format_name(target, opts.format);
    if (fmt == "openexr") {
        write_exr(target, oiio_path, levels, opts, memory_out);
        return;
    }
    auto out        = OIIO::ImageOutput::create(fmt);
    if (!out)
        throw Error(target, "no writer for format " + fmt);
    if (proxy && !out->supports("ioproxy"))
        throw Error(target, "format " + fmt + " cannot be written to standard output");
    if (proxy)
        out->set_ioproxy(proxy);
    bool mip = levels.size() > 1;
    if (mip && !out->supports("mipmap") && !out->supports("multiimage"))
        throw Error(target, "format " + fmt
                                + " cannot store MIP levels; use .exr or .tx");
    if ((opts.tile_width > 0) && !out->supports("tiles"))
        throw Error(target, "format " + fmt + " cannot store tiles");

    DataFormat df = resolve_data_format(target, *levels[0], opts);
    std::string target_cs = stored_colorspace(opts, df);

    for (std::size_t li = 0; li < levels.size(); ++li) {
        Image converted;
        const Image* img = &encoded(*levels[li], target_cs, converted);
        bool data        = img->colorspace == "data";
        OIIO::ImageSpec spec(img->width, img->height, img->channels,
                             to_typedesc(df));
        spec.channelnames  = img->channel_names;
        spec.alpha_channel = img->alpha_channel;
        if (opts.tile_width > 0) {
            spec.tile_width  = opts.tile_width;
            spec.tile_height = opts.tile_height > 0 ? opts.tile_height
                                                    : opts.tile_width;
            spec.tile_depth  = 1;
        }
        if (!opts.compression.empty())
            spec.attribute("compression", opts.compression);
        else if (fmt == "tiff")
            spec.attribute("compression", "zip");
        if (!data)
            spec.attribute("oiio:ColorSpace", target_cs);
        if (!opts.software.empty())
            spec.attribute("Software", opts.software);
        // OIIO stamps the wall clock unless told a date: an empty one writes
        // none, so rebuilds give the same bytes.
        spec.attribute("DateTime", source_date());
        for (auto& kv : img->metadata.strings)
            spec.attribute(kv.first, kv.second);
        for (auto& kv : img->metadata.ints)
            spec.attribute(kv.first, kv.second);
        for (auto& kv : img->metadata.floats) {
            if (kv.second.size() == 1)
                spec.attribute(kv.first, kv.second[0]);
            else
                spec.attribute(kv.first,
                               OIIO::TypeDesc(OIIO::TypeDesc::FLOAT,
                                              int(kv.second.size())),
                               kv.second.data());
        }
        auto mode = li == 0 ? OIIO::ImageOutput::Create
                    : out->supports("mipmap") ? OIIO::ImageOutput::AppendMIPLevel
                                              : OIIO::ImageOutput::AppendSubimage;
        if (!out->open(oiio_path, spec, mode))
            throw Error(target, "cannot write: " + out->geterror());
        bool ok = spec.tile_width > 0 ? write_tiles_padded(*out, *img, spec)
                                      : out->write_image(OIIO::TypeFloat, img->pixels.data());
        if (!ok)
            throw Error(target, "cannot write pixels: " + out->geterror());
    }
    if (!out->close())
        throw Error(target, "cannot finish writing: " + out->geterror());
}

void write_stdout(const std::vector<unsigned char>& bytes)
{
    std::size_t done = 0;
    while (done < bytes.size()) {
        ssize_t n = ::write(1, bytes.data() + done, bytes.size() - done);
        if (n < 0) {
            if (errno == EINTR)
                continue;
            throw Error("-", "cannot write standard output: " + errno_text());
        }
        done += std::size_t(n);
    }
}

// Writes the levels atomically to a file, or fully encoded to stdout.
void write_any(const std::string& path, const std::vector<const Image*>& levels,
               const WriteOptions& opts)
{
    refuse_terminal(path);
    guarded(path, "write", [&] {
        if (path == "-") {
            std::vector<unsigned char> bytes;
            OIIO::Filesystem::IOVecOutput proxy(bytes);
            std::string fmt = output_format_name(path, opts.format);
            write_levels(path, "stdout." + fmt, levels, opts, &proxy, &bytes);
            write_stdout(bytes);
            return 0;
        }
        AtomicFile file(path);
        write_levels(path, file.path(), levels, opts, nullptr, nullptr);
        file.commit();
        return 0;
    });
}

}  // namespace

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

void write_table(const std::string& path, const Image& proto, DataFormat type,
                 const void* data, const WriteOptions& opts)
{
    std::string fmt = output_format_name(path, opts.format);
    if (fmt != "openexr" && fmt != "tiff")
        throw usage_error("a table must be written as .exr or .tif; '" + path
                          + "' is " + fmt);
    if (fmt == "openexr" && type == DataFormat::float64)
        throw usage_error("EXR has no double type; write a .tif for --type double");
    refuse_terminal(path);
    Image meta = like(proto, 0, 0);
    meta.width = proto.width;  // sizes only; no pixels
    meta.height = proto.height;
    guarded(path, "write", [&] {
        std::vector<unsigned char> memory;
        std::unique_ptr<AtomicFile> file;
        if (path != "-")
            file = std::make_unique<AtomicFile>(path);
        std::string target = file ? file->path() : "stdout." + fmt;
        if (fmt == "openexr") {
            detail::ExrWriter w(target, file ? nullptr : &memory,
                                { { proto.width, proto.height } }, meta, type, opts,
                                exr_attributes(meta, "data", opts), false);
            w.write_raw_band(0, 0, proto.width, proto.height, data);
            w.finish({});
        } else {
            auto out = OIIO::ImageOutput::create("tiff");
            OIIO::Filesystem::IOVecOutput proxy(memory);
            if (!file)
                out->set_ioproxy(&proxy);
            OIIO::ImageSpec spec(proto.width, proto.height, proto.channels,
                                 to_typedesc(type));
            spec.channelnames = proto.channel_names;
            spec.attribute("compression", opts.compression.empty() ? "zip"
                                                                   : opts.compression);
            if (!opts.software.empty())
                spec.attribute("Software", opts.software);
            spec.attribute("DateTime", source_date());
            for (auto& kv : proto.metadata.strings)
                spec.attribute(kv.first, kv.second);
            if (!out->open(target, spec) || !out->write_image(to_typedesc(type), data)
                || !out->close())
                throw Error(path, "cannot write: " + out->geterror());
        }
        if (file)
            file->commit();
        else
            write_stdout(memory);
        return 0;
    });
}

void write_image(const std::string& path, const Image& img,
                 const WriteOptions& opts)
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
    std::unique_ptr<AtomicFile> file;
    std::vector<unsigned char> memory;  // for stdout
    std::unique_ptr<detail::ExrWriter> exr;
    // Other formats: collected, written by finish().
    std::vector<Image> levels;

};

TextureWriter::TextureWriter(const std::string& path,
                             const std::vector<std::pair<int, int>>& sizes,
                             const Image& proto, const WriteOptions& opts)
    : impl_(std::make_unique<Impl>())
{
    Impl& m    = *impl_;
    m.path     = path;
    m.opts     = opts;
    m.sizes    = sizes;
    m.proto    = like(proto, 0, 0);
    m.fmt      = output_format_name(path, opts.format);
    m.df       = resolve_data_format(path, proto, opts);
    m.target_cs = stored_colorspace(opts, m.df);
    if (m.fmt != "openexr" && m.fmt != "tiff")
        throw usage_error("a MIP-mapped texture must be EXR or TIFF; '" + path
                          + "' is " + m.fmt);
    refuse_terminal(path);
    guarded(path, "write", [&] {
        if (m.fmt == "openexr") {
            if (path != "-")
                m.file = std::make_unique<AtomicFile>(path);
            m.exr = std::make_unique<detail::ExrWriter>(
                m.file ? m.file->path() : path, m.file ? nullptr : &m.memory, sizes,
                m.proto, m.df, opts, exr_attributes(m.proto, m.target_cs, opts), true);
        } else {
            for (auto& s : sizes)
                m.levels.push_back(like(proto, s.first, s.second));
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
        } else {  // converted by write_mipmap at the end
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
            if (m.file)
                m.file->commit();
            else
                write_stdout(m.memory);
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

}  // namespace texkit
