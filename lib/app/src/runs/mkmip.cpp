#include "texkit/app/mkmip.h"

#include <algorithm>
#include <cctype>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <exception>
#include <mutex>
#include <optional>
#include <thread>

#include <sys/stat.h>

#include "texkit/app/env_files.h"
#include "texkit/core/error.h"
#include "texkit/io/color.h"
#include "texkit/io/gpu.h"

namespace texkit {

std::string level_file_name(const std::string& pattern, int level)
{
    std::string out;
    for (char c : pattern) {
        if (c == '#')
            out += std::to_string(level);
        else
            out += c;
    }
    return out;
}

namespace {

bool gpu_output(const MipTextureOptions& opts, const std::string& output)
{
    return is_gpu_container(output, opts.write.format);
}

// The input file's normal encoding: asked, else by its data type.
NormalEncoding normal_encoding(const MipTextureOptions& opts, DataFormat source)
{
    if (opts.normal_encoding == "unorm")
        return NormalEncoding::unorm;
    if (opts.normal_encoding == "snorm")
        return NormalEncoding::snorm;
    return is_integer(source) ? NormalEncoding::unorm : NormalEncoding::snorm;
}

// The levels' encoding: the input's, but GPU formats hold normals as
// unsigned values (BC5, RG8: x * 0.5 + 0.5).
NormalEncoding output_normal_encoding(NormalEncoding in, bool gpu)
{
    return gpu ? NormalEncoding::unorm : in;
}

void check_options(const std::string& output, const MipTextureOptions& opts)
{
    if (!opts.levels_pattern.empty() && opts.levels_pattern.find('#') == std::string::npos)
        throw usage_error("--levels pattern '" + opts.levels_pattern
                          + "' has no '#' for the level number");
    std::string fmt = output_format_name(output, opts.write.format);
    const bool gpu  = is_gpu_container(output, opts.write.format);
    if (!opts.williams && fmt != "openexr" && fmt != "tiff" && !gpu)
        throw usage_error("a MIP-mapped texture must be .exr, .tx, .tif, .ktx2 or .dds "
                          "(or --format exr|tif|ktx2|dds); '"
                          + output + "' is " + fmt + " (--layout williams writes any format)");
    if (opts.williams && gpu)
        throw usage_error("--layout williams writes a picture, not a GPU texture; '" + output
                          + "' is " + fmt);
    if (opts.normal_encoding != "" && opts.normal_encoding != "unorm"
        && opts.normal_encoding != "snorm")
        throw usage_error("unknown --normal-encoding '" + opts.normal_encoding
                          + "' (use unorm or snorm)");
    if (!opts.levels_pattern.empty())
        output_format_name(level_file_name(opts.levels_pattern, 0), "");
    if (opts.write.content_hash && (opts.williams || (fmt != "openexr" && fmt != "tiff")))
        throw usage_error(option("hash")
                          + " (oiio:SHA-1) is for .exr and .tx/.tif MIP "
                            "textures, which OIIO's TextureSystem reads; '"
                          + output + "' is "
                          + (opts.williams ? std::string("--layout williams") : fmt));
    if (const std::string& out = opts.output_colorspace; !out.empty()) {
        if (opts.linear || opts.normal_map || opts.read.data)
            throw usage_error(option("colorconvert") + " converts colour; it takes no "
                              + option(opts.linear       ? "linear"
                                       : opts.normal_map ? "normal-map"
                                                         : "data"));
        if (is_data_colorspace(out))
            throw usage_error(option("colorconvert") + ": '" + printable(out)
                              + "' is a data space (" + option("data")
                              + " stores values unconverted)");
        if (!known_colorspace(out))
            throw usage_error(option("colorconvert") + ": unknown colour space '"
                              + printable(out) + "' (sRGB, linear, or a name in "
                              + option("colorconfig") + "'s config)");
        if (gpu && !same_colorspace(out, "sRGB") && !same_colorspace(out, "linear"))
            throw usage_error("a GPU texture holds sRGB or linear colour, not '"
                              + printable(out) + "': " + option("colorconvert")
                              + " IN sRGB|linear, or write .exr or .tx for " + printable(out));
    }
    if (opts.nomipmap && (opts.williams || !opts.levels_pattern.empty()))
        throw usage_error("--nomipmap writes level 0 alone; it takes no --layout williams or "
                          "--levels");
}

// What OIIO's TextureSystem and renderers look for in a texture file.
void set_texture_metadata(Image& proto, const MipTextureOptions& opts)
{
    proto.metadata.strings["textureformat"] =
        opts.envlatl ? "LatLong Environment" : "Plain Texture";
    proto.metadata.strings["wrapmodes"] = std::string(name_of(wrap_names, opts.pyramid.wrap.s))
                                          + "," + name_of(wrap_names, opts.pyramid.wrap.t);
}

// --resize: pow2 (each side up to a power of two), mult4 (up to a multiple
// of 4, as block formats and KHR_texture_basisu want) or WxH.
std::pair<int, int> resize_target(const std::string& spec, int w, int h)
{
    auto up_pow2 = [](int n) {
        int p = 1;
        while (p < n)
            p *= 2;
        return p;
    };
    if (spec == "pow2")
        return { up_pow2(w), up_pow2(h) };
    if (spec == "mult4")
        return { (w + 3) / 4 * 4, (h + 3) / 4 * 4 };
    int rw = 0, rh = 0;
    char x = 0, extra = 0;
    if (std::sscanf(spec.c_str(), "%d%c%d%c", &rw, &x, &rh, &extra) == 3 && x == 'x' && rw >= 1
        && rh >= 1 && rw <= 65536 && rh <= 65536)
        return { rw, rh };
    throw usage_error("--resize '" + printable(spec)
                      + "': pow2, mult4 or WxH (1 to 65536 each), e.g. 1024x1024");
}

// What a level becomes on its way out: lower levels' alpha scaled to
// level 0's coverage (`coverage0`), colour premultiplied if asked.
// Returns `level` itself when nothing changes, else a copy in `tmp`.
const Image& output_level(const Image& level, int index, const MipTextureOptions& opts,
                          double coverage0, Image& tmp)
{
    const bool cover = opts.alpha_coverage > 0 && index > 0 && level.alpha_channel >= 0;
    const bool pre   = opts.premultiplied && level.alpha_channel >= 0;
    const bool unpre = opts.unpremult && level.alpha_channel >= 0;
    if (!cover && !pre && !unpre)
        return level;
    tmp = level;
    if (unpre) // first: coverage scales the alpha of straight colour
        unpremultiply_alpha(tmp);
    if (cover)
        keep_alpha_coverage(tmp, opts.alpha_coverage, coverage0);
    if (pre)
        premultiply_alpha(tmp);
    return tmp;
}

// Where an output channel comes from: an input channel (>= 0), or the
// constant 0 (zero) or 1 (one).
constexpr int zero = -1, one = -2;

// The image of the channels `from`, in that order; a channel taken from
// the input's alpha stays alpha, and so does a fourth one. `pixels`: false
// for a header (no texels).
Image select_channels(const Image& img, const std::vector<int>& from, bool pixels = true)
{
    Image out         = like(img, 0, 0); // the header; texels below
    out.width         = img.width;
    out.height        = img.height;
    out.channels      = int(from.size());
    out.alpha_channel = -1;
    out.channel_names.clear();
    const auto names = default_channel_names(out.channels);
    for (std::size_t k = 0; k < from.size(); ++k) {
        const bool alpha =
            (from[k] >= 0 && from[k] == img.alpha_channel) || (k == 3 && from.size() == 4);
        if (alpha && out.alpha_channel < 0)
            out.alpha_channel = int(k);
        out.channel_names.push_back(from[k] >= 0 && from.size() == std::size_t(img.channels)
                                            && from[k] == int(k)
                                        ? img.channel_names[k]
                                    : alpha ? std::string("A")
                                            : names[k]);
    }
    if (!pixels)
        return out;
    const std::size_t nc = std::size_t(img.channels), n = from.size();
    out.pixels.resize(img.pixel_count() * n);
    for (std::size_t i = 0; i < img.pixel_count(); ++i)
        for (std::size_t k = 0; k < n; ++k)
            out.pixels[i * n + k] = from[k] >= 0     ? img.pixels[i * nc + std::size_t(from[k])]
                                    : from[k] == one ? 1.0f
                                                     : 0.0f;
    return out;
}

bool file_exists(const std::string& path)
{
    struct stat st;
    return ::stat(path.c_str(), &st) == 0;
}

// --swizzle SPEC: one letter per output channel, r g b a (or x y z w) for
// the input's first to fourth channel, 0 or 1 for a constant.
std::vector<int> parse_swizzle(const std::string& spec, const Image& hdr,
                               const std::string& input)
{
    if (spec.empty() || spec.size() > 4)
        throw usage_error(option("swizzle") + " '" + printable(spec)
                          + "': 1 to 4 letters of r, g, b, a (or x, y, z, w), 0 and 1, "
                            "e.g. rgb1, rrr1, gggr");
    std::vector<int> from;
    for (char c : spec) {
        const char* letters = "rgbaxyzw";
        const char* at      = std::strchr(letters, std::tolower(static_cast<unsigned char>(c)));
        if (c == '0' || c == '1') {
            from.push_back(c == '0' ? zero : one);
        } else if (c != 0 && at) {
            const int ch = int(at - letters) % 4;
            if (ch >= hdr.channels)
                throw Error(input, "has " + std::to_string(hdr.channels) + " channel"
                                       + (hdr.channels == 1 ? "" : "s") + "; "
                                       + option("swizzle") + " " + spec + " asks for its "
                                       + "rgba"[ch] + " channel");
            from.push_back(ch);
        } else {
            throw usage_error(option("swizzle") + " '" + printable(spec) + "': '"
                              + printable(std::string(1, c))
                              + "' is not one of r, g, b, a, x, y, z, w, 0, 1");
        }
    }
    return from;
}

// --pack: one channel from each file (its first, or FILE:r|g|b|a), or a
// constant for a number, into R, G, B (and A): an ORM from three maps.
// Read as data: the values as stored.
Image pack_channels(const std::vector<std::string>& sources, ReadOptions ro,
                    const MipTextureOptions& opts)
{
    if (sources.size() < 2 || sources.size() > 4)
        throw usage_error(option("pack") + " takes 2 to 4 sources, one per channel");
    ro.data = true;
    struct Source {
        Image img;
        int channel   = 0;
        float value   = 0;
        bool constant = false;
        std::string name;
    };
    std::vector<Source> in(sources.size());
    const Image* first = nullptr;
    for (std::size_t k = 0; k < sources.size(); ++k) {
        Source& src     = in[k];
        std::string arg = sources[k];
        char* end       = nullptr;
        const double v  = std::strtod(arg.c_str(), &end);
        if (!arg.empty() && *end == 0 && v >= -65504 && v <= 65504 && !file_exists(arg)) {
            src.constant = true, src.value = float(v);
            continue;
        }
        const auto colon = arg.rfind(':');
        if (colon != std::string::npos && colon + 2 == arg.size() && !file_exists(arg)) {
            const char* at = std::strchr("rgba", arg[colon + 1]);
            if (!at || arg[colon + 1] == 0)
                throw usage_error(option("pack") + " '" + printable(arg)
                                  + "': the channel after ':' is r, g, b or a");
            src.channel = int(at - "rgba");
            arg.resize(colon);
        }
        src.name = arg;
        src.img  = read_image(arg, ro);
        if (src.channel >= src.img.channels)
            throw Error(arg, "has " + std::to_string(src.img.channels) + " channel"
                                 + (src.img.channels == 1 ? "" : "s") + "; " + option("pack")
                                 + " asks for its " + "rgba"[src.channel] + " channel");
        if (first && (src.img.width != first->width || src.img.height != first->height))
            throw Error(arg, "is " + std::to_string(src.img.width) + "x"
                                 + std::to_string(src.img.height) + ", "
                                 + in[std::size_t(first - &in[0].img)].name + " "
                                 + std::to_string(first->width) + "x"
                                 + std::to_string(first->height)
                                 + ": packed channels must be the same size");
        if (!first)
            first = &src.img;
    }
    if (!first)
        throw usage_error(option("pack") + " needs at least one file");
    Image out(first->width, first->height, int(in.size()));
    if (out.channels == 2) { // two data channels (roughness, metalness), no alpha
        out.alpha_channel = -1;
        out.channel_names = { "R", "G" };
    }
    out.colorspace = out.source_colorspace = "data";
    out.source_format                      = first->source_format;
    out.source_attributes                  = first->source_attributes;
    out.source_attributes.erase("texkit:alpha");
    const std::size_t n = in.size();
    for (std::size_t k = 0; k < n; ++k) {
        const Source& src = in[k];
        if (!src.constant && src.img.source_format != out.source_format)
            out.source_format = DataFormat::float32; // mixed: keep every value
        const std::size_t nc = std::size_t(src.img.channels);
        for (std::size_t i = 0; i < out.pixel_count(); ++i)
            out.pixels[i * n + k] =
                src.constant ? src.value : src.img.pixels[i * nc + std::size_t(src.channel)];
    }
    note(opts.notes, option("pack") + ": " + std::to_string(n) + " channels, "
                         + std::to_string(out.width) + "x" + std::to_string(out.height)
                         + ", as data");
    return out;
}

// maketx's detections: an alpha that is 1 everywhere is dropped
// (--opaque-detect), R = G = B everywhere keeps one channel
// (--monochrome-detect), one colour everywhere becomes a texture of one
// tile (--constant-color-detect).
void apply_detections(Image& src, const MipTextureOptions& opts, const WriteOptions& wo)
{
    const std::size_t n = src.pixel_count(), nc = std::size_t(src.channels);
    if (opts.opaque_detect && src.alpha_channel >= 0) {
        bool opaque = true;
        for (std::size_t i = 0; i < n && opaque; ++i)
            opaque = src.pixels[i * nc + std::size_t(src.alpha_channel)] == 1.0f;
        if (opaque) {
            std::vector<int> keep;
            for (int c = 0; c < src.channels; ++c)
                if (c != src.alpha_channel)
                    keep.push_back(c);
            src = select_channels(src, keep);
            note(opts.notes, "--opaque-detect: alpha is 1 everywhere; stored without it");
        }
    }
    const std::size_t nc2 = std::size_t(src.channels);
    if (opts.monochrome_detect && src.channels >= 3 && src.alpha_channel != 0
        && src.alpha_channel != 1 && src.alpha_channel != 2) {
        bool grey = true;
        for (std::size_t i = 0; i < n && grey; ++i) {
            const float* p = &src.pixels[i * nc2];
            grey           = p[0] == p[1] && p[1] == p[2];
        }
        if (grey) {
            std::vector<int> keep { 0 };
            for (int c = 3; c < src.channels; ++c)
                keep.push_back(c);
            src = select_channels(src, keep);
            if (src.channel_names[0] == "R")
                src.channel_names[0] = "Y";
            note(opts.notes,
                 "--monochrome-detect: R = G = B everywhere; stored as one channel");
        }
    }
    if (opts.constant_color_detect && n > 0) {
        const std::size_t nc3 = std::size_t(src.channels);
        bool constant         = true;
        for (std::size_t i = 1; i < n && constant; ++i)
            constant = std::equal(&src.pixels[i * nc3], &src.pixels[i * nc3] + nc3,
                                  src.pixels.begin());
        const int w = std::min(src.width, std::max(1, wo.tile_width)),
                  h = std::min(src.height, std::max(1, wo.tile_height));
        if (constant && (w < src.width || h < src.height)) {
            Image small = like(src, w, h);
            for (std::size_t i = 0; i < small.pixel_count(); ++i)
                std::copy_n(src.pixels.begin(), nc3, &small.pixels[i * nc3]);
            note(opts.notes, "--constant-color-detect: one colour everywhere; stored as "
                                 + std::to_string(w) + "x" + std::to_string(h));
            src = std::move(small);
        }
    }
}

// All levels in memory: for --levels, --layout williams, --resize and the
// detections, which need them.
void make_in_memory(Image src, const std::string& output, const MipTextureOptions& opts,
                    WriteOptions wo)
{
    if (!opts.swizzle_from.empty())
        src = select_channels(src, opts.swizzle_from);
    if (!opts.normal_map)
        apply_detections(src, opts, wo);
    if (opts.resize_width > 0
        && (opts.resize_width != src.width || opts.resize_height != src.height)) {
        // Level 0 resampled with the MIP filter (alpha-weighted as the
        // levels are); normals are renormalised with every level.
        const bool weighted = opts.pyramid.alpha_weighted && src.alpha_channel >= 0;
        if (weighted)
            weight_by_alpha(src);
        src = resample(src, opts.resize_width, opts.resize_height, opts.pyramid.filter,
                       opts.pyramid.wrap);
        if (weighted)
            unweight_by_alpha(src);
    }
    std::vector<Image> levels;
    if (opts.normal_map) {
        NormalEncoding enc = normal_encoding(opts, src.source_format);
        levels             = build_normal_pyramid(std::move(src), enc,
                                                  output_normal_encoding(enc, gpu_output(opts, output)),
                                                  opts.variance_alpha, opts.pyramid);
    } else {
        levels                 = build_pyramid(std::move(src), opts.pyramid);
        const double coverage0 = alpha_coverage(levels[0], opts.alpha_coverage);
        for (std::size_t l = 0; l < levels.size(); ++l) {
            Image tmp;
            const Image& out = output_level(levels[l], int(l), opts, coverage0, tmp);
            if (&out == &tmp)
                levels[l] = std::move(tmp);
        }
    }
    OutputGroup outputs; // the level files and the texture: all or none
    if (!opts.levels_pattern.empty()) {
        WriteOptions lo = wo;
        lo.format.clear();
        lo.tile_width = lo.tile_height = 0;
        for (std::size_t l = 0; l < levels.size(); ++l)
            write_image(level_file_name(opts.levels_pattern, int(l)), levels[l], lo);
    }
    if (opts.williams) { // a plain picture: scanlines, any format
        wo.tile_width = wo.tile_height = 0;
        write_image(output, williams_layout(levels), wo);
        outputs.publish();
        return;
    }
    Image proto = like(levels[0], 0, 0);
    set_texture_metadata(proto, opts);
    TextureWriter writer(output, mip_sizes(levels[0].width, levels[0].height), proto, wo);
    std::vector<double> mean = channel_means(levels[0]);
    for (std::size_t l = 0; l < levels.size(); ++l)
        writer.write_band(int(l), 0, levels[l]);
    writer.finish(mean);
    outputs.publish();
}

// Reads bands on a thread of its own, a few ahead of the consumer, so that
// decompressing the input (on OpenEXR's pool) overlaps compressing the
// output (on texkit's); together they keep every core busy. Bands come
// out in order, so the result does not depend on timing.
class BandPrefetcher {
public:
    BandPrefetcher(RowReader& reader, int band, int height)
        : reader_(reader), band_(band), height_(height), thread_([this] { run(); })
    {}
    ~BandPrefetcher()
    {
        {
            std::lock_guard<std::mutex> lock(mutex_);
            stop_ = true;
        }
        changed_.notify_all();
        thread_.join();
    }
    // The next band; rethrows a read error on the consumer's thread.
    Image next()
    {
        std::unique_lock<std::mutex> lock(mutex_);
        changed_.wait(lock, [&] { return !queue_.empty() || error_; });
        if (queue_.empty())
            std::rethrow_exception(error_);
        Image b = std::move(queue_.front());
        queue_.pop_front();
        changed_.notify_all();
        return b;
    }

private:
    static constexpr std::size_t depth = 2;
    void run()
    {
        try {
            for (int y0 = 0; y0 < height_; y0 += band_) {
                Image b = reader_.read_band(band_);
                std::unique_lock<std::mutex> lock(mutex_);
                changed_.wait(lock, [&] { return queue_.size() < depth || stop_; });
                if (stop_)
                    return;
                queue_.push_back(std::move(b));
                changed_.notify_all();
            }
        } catch (...) {
            std::lock_guard<std::mutex> lock(mutex_);
            error_ = std::current_exception();
            changed_.notify_all();
        }
    }
    RowReader& reader_;
    int band_, height_;
    std::mutex mutex_;
    std::condition_variable changed_;
    std::deque<Image> queue_;
    std::exception_ptr error_;
    bool stop_ = false;
    std::thread thread_; // last: starts once the rest is ready
};

// make_mip_texture's body; `bytes`, when given, is the input file's
// contents (named `input` in messages).
void make_texture(const std::string& input, std::vector<unsigned char>* bytes,
                  const std::string& output, const MipTextureOptions& asked)
{
    check_options(output, asked);
    ReadOptions ro = asked.read;
    ro.data        = ro.data || asked.normal_map;
    // Level 0 streams through unless a step below holds it: those read it
    // whole, which checks the budget then; the streaming path checks what
    // it keeps.
    ro.in_bands = true;
    // An 8-bit GPU format without -srgb stores the input's values as they
    // are, as data (nvcompress's and texconv's rule; README, "Colour and
    // data"): read, filtered and stored unconverted.
    if (!ro.data && !asked.write.gpu_format.empty()
        && is_gpu_container(output, asked.write.format)) {
        const GpuFormat& f = gpu_format(asked.write.gpu_format);
        if (!f.hdr && !f.srgb) {
            ro.data = true;
            note(asked.notes, option("gpu-format") + " " + f.name
                                  + " has no sRGB curve: the input's values are stored as "
                                    "they are, as data (the -srgb formats store sRGB colour)");
        }
    }
    // The input: a file read in bands, or --pack's channels; `hdr` is what
    // it holds (after --swizzle), without texels.
    std::optional<RowReader> reader;
    Image packed, hdr;
    if (!asked.pack.empty()) {
        packed     = pack_channels(asked.pack, ro, asked);
        hdr        = like(packed, 0, 0); // the header: no texels
        hdr.width  = packed.width;
        hdr.height = packed.height;
    } else {
        if (bytes)
            reader.emplace(std::move(*bytes), input, ro);
        else
            reader.emplace(input, ro);
        hdr = reader->header();
    }
    std::vector<int> swizzle_from;
    if (!asked.swizzle.empty()) {
        swizzle_from = parse_swizzle(asked.swizzle, hdr, input);
        hdr          = select_channels(hdr, swizzle_from, false);
    }
    if (is_gpu_container(output, asked.write.format) && (hdr.channels < 1 || hdr.channels > 4))
        throw Error(input, "has " + std::to_string(hdr.channels)
                               + " channels; a GPU format holds 1 to 4 (write .exr or .tif, "
                                 "or select channels first)");
    // A lat-long map (OpenEXR's envmap attribute) becomes an environment
    // texture, as maketx --envlatl makes one.
    MipTextureOptions opts = asked;
    opts.swizzle_from      = swizzle_from;
    // The input's own wrap (bump2normal --wrap periodic writes it) is the
    // default when none is asked for.
    auto wm = hdr.source_attributes.find("wrapmodes");
    if (!opts.wrap_given && wm != hdr.source_attributes.end()) {
        auto comma = wm->second.find(',');
        try {
            Wrap s = parse_named(wrap_names, wm->second.substr(0, comma), "wrap mode");
            Wrap t = comma == std::string::npos
                         ? s
                         : parse_named(wrap_names, wm->second.substr(comma + 1), "wrap mode");
            opts.pyramid.wrap = { s, t };
            opts.wrap_given   = true;
        } catch (const Error&) {
            // a wrap texkit does not know ("default", ...): keep its own
        }
    }
    auto envmap = hdr.metadata.ints.find("envmap");
    if (envmap != hdr.metadata.ints.end() && envmap->second == 0 && !opts.normal_map)
        opts.envlatl = true;
    if (opts.envlatl && opts.normal_map)
        throw usage_error("--envlatl is for environment maps, not --normal-map");
    // Straight alpha (every format but EXR): colour filtered weighted by
    // alpha, so transparent texels do not darken partly covered ones.
    const bool colour_alpha =
        hdr.alpha_channel >= 0 && !opts.normal_map && hdr.colorspace != "data";
    auto assoc                  = hdr.source_attributes.find("texkit:alpha");
    const bool straight         = assoc == hdr.source_attributes.end();
    opts.pyramid.alpha_weighted = colour_alpha && straight;
    if ((opts.alpha_coverage > 0 || opts.premultiplied) && hdr.alpha_channel < 0)
        throw Error(input,
                    "has no alpha channel for "
                        + option(opts.premultiplied ? "premultiplied" : "alpha-coverage"));
    if (opts.premultiplied && !straight)
        opts.premultiplied = false; // EXR colour is premultiplied already
    // EXR's colour is premultiplied by the format's rule (OpenEXR, OIIO and
    // texkit itself read it so): straight colour going to an EXR is stored
    // premultiplied, as maketx stores it. (TIFF says which it holds.)
    if (colour_alpha && straight && !opts.premultiplied
        && output_format_name(output, opts.write.format) == "openexr")
        opts.premultiplied = true; // -v: "stored premultiplied"
    if (opts.unpremult && hdr.alpha_channel < 0)
        throw Error(input, "has no alpha channel for " + option("unpremult"));
    if (opts.unpremult && straight) {
        note(opts.notes, option("unpremult") + ": " + input
                             + "'s colour is straight already (only EXR's is premultiplied)");
        opts.unpremult = false;
    }
    if (opts.envlatl && !opts.wrap_given)
        opts.pyramid.wrap = { Wrap::periodic, Wrap::clamp };
    if (opts.variance_alpha && gpu_output(opts, output) && !opts.write.gpu_format.empty()
        && gpu_format(opts.write.gpu_format).components < 4)
        throw usage_error("--gpu-format " + opts.write.gpu_format
                          + " has no alpha for --variance-alpha's variance; use bc7, bc3 or "
                            "rgba8");
    if (opts.normal_map && hdr.channels < 2)
        throw Error(input, "a normal map needs x and y (2 channels, z rebuilt) or x, y, z; "
                           "this image has 1");

    WriteOptions wo = opts.write;
    wo.premultiplied_alpha =
        opts.premultiplied || (hdr.alpha_channel >= 0 && !straight && !opts.unpremult);
    wo.colorspace  = !opts.output_colorspace.empty() ? opts.output_colorspace
                     : opts.linear                   ? "linear"
                                                     : hdr.source_colorspace;
    wo.normal_map  = opts.normal_map;
    const bool gpu = gpu_output(opts, output);
    if (wo.data_format == DataFormat::unknown) {
        wo.data_format = hdr.source_format;
        // Linear light in 8 bits bands the darks (distinct codes 188 -> 123,
        // a sixth of the texels under 8/255): --linear from 8-bit colour
        // keeps half floats unless -d says otherwise.
        const std::string fmt = output_format_name(output, wo.format);
        if (opts.linear && hdr.colorspace != "data" && hdr.source_format == DataFormat::uint8
            && (fmt == "openexr" || fmt == "tiff")) {
            wo.data_format = DataFormat::half;
            note(opts.notes, "--linear: half floats (8-bit linear light bands the darks; "
                             "-d uint8 stores it anyway)");
        }
        // Another encoding than the input's: half holds any of them.
        if (!opts.output_colorspace.empty() && is_integer(hdr.source_format)
            && !same_colorspace(opts.output_colorspace, "sRGB")
            && (fmt == "openexr" || fmt == "tiff")) {
            wo.data_format = DataFormat::half;
            note(opts.notes, option("colorconvert") + " to " + opts.output_colorspace
                                 + ": half floats (-d uint8 or uint16 stores the integers)");
        }
    }
    if (wo.tile_width <= 0) {
        wo.tile_width  = 64;
        wo.tile_height = 64;
    }
    if (opts.notes) {
        const auto n  = opts.nomipmap ? 1 : mip_sizes(hdr.width, hdr.height).size();
        std::string t = std::to_string(n) + (n == 1 ? " level, " : " levels, ")
                        + name_of(filter_names, opts.pyramid.filter) + " filter, wrap "
                        + name_of(wrap_names, opts.pyramid.wrap.s) + ","
                        + name_of(wrap_names, opts.pyramid.wrap.t);
        if (opts.williams)
            t += ", packed in Williams' layout";
        else if (gpu)
            t += ", for a GPU texture";
        else
            t += ", " + std::to_string(wo.tile_width) + "x" + std::to_string(wo.tile_height)
                 + " tiles";
        if (opts.envlatl)
            t += ", a LatLong Environment texture";
        if (opts.pyramid.alpha_weighted)
            t += ", colour weighted by alpha";
        if (opts.alpha_coverage > 0)
            t += ", alpha-test coverage at " + std::to_string(opts.alpha_coverage).substr(0, 5)
                 + " kept";
        if (opts.premultiplied)
            t += ", stored premultiplied";
        if (opts.unpremult)
            t += ", stored straight (un-premultiplied)";
        if (!opts.output_colorspace.empty())
            t += ", colour " + hdr.source_colorspace + " to " + opts.output_colorspace;
        if (opts.normal_map)
            t += std::string(", unit normals (")
                 + (output_normal_encoding(normal_encoding(opts, hdr.source_format), gpu)
                            == NormalEncoding::unorm
                        ? "unorm"
                        : "snorm")
                 + ")" + (opts.variance_alpha ? ", Toksvig variance in alpha" : "");
        note(opts.notes, "making " + t);
    }
    if (!opts.resize.empty()) {
        const auto [w, h]  = resize_target(opts.resize, hdr.width, hdr.height);
        opts.resize_width  = w;
        opts.resize_height = h;
        env::check_output_budget(uint64_t(w) * uint64_t(h), hdr.channels, ro.limits);
        if (w != hdr.width || h != hdr.height)
            note(opts.notes, "resizing " + std::to_string(hdr.width) + "x"
                                 + std::to_string(hdr.height) + " to " + std::to_string(w) + "x"
                                 + std::to_string(h) + " (" + opts.resize + ")");
    }
    if (opts.williams || !opts.levels_pattern.empty() || opts.resize_width > 0
        || opts.opaque_detect || opts.monochrome_detect || opts.constant_color_detect
        || !opts.pack.empty() || !opts.swizzle.empty()) {
        make_in_memory(reader ? reader->read_band(hdr.height) : std::move(packed), output, opts,
                       wo);
        return;
    }

    // Streaming: level 0 passes through in bands (read, written, fed to the
    // level-1 resampler) and is never held whole; level 1 and below are
    // small enough to keep.
    const NormalEncoding in_enc = normal_encoding(opts, hdr.source_format);
    const NormalEncoding enc    = output_normal_encoding(in_enc, gpu);
    Image proto                 = opts.normal_map ? normal_proto(hdr) : like(hdr, 0, 0);
    if (hdr.colorspace != "data")
        proto.colorspace = "linear"; // what read_band delivers
    Image out_proto = opts.normal_map
                          ? normal_level(like(proto, 1, 1), enc, opts.variance_alpha)
                          : like(proto, 1, 1);
    set_texture_metadata(out_proto, opts);

    auto sizes = mip_sizes(hdr.width, hdr.height);
    if (opts.nomipmap)
        sizes.resize(1);
    // Held: every level when the writer collects them (TIFF, a GPU format
    // chosen from the texels), else level 1 while level 0 streams.
    if (!texture_streams(output, wo))
        check_memory_budget(input, uint64_t(hdr.width), uint64_t(hdr.height), hdr.channels,
                            ro.limits);
    else if (sizes.size() > 1)
        check_memory_budget(input, uint64_t(sizes[1].first), uint64_t(sizes[1].second),
                            hdr.channels, ro.limits,
                            "its level 1 (held while level 0 streams)");
    TextureWriter writer(output, sizes, out_proto, wo);
    const int bh = writer.band_height();
    // Bands of 64 rows (whole tile rows): measured, 64 to 256 rows run
    // alike on 2 cores; 64 keeps the buffers small.
    const int band = std::max(bh, 64 / bh * bh);
    std::unique_ptr<RowResampler> next;
    if (sizes.size() > 1)
        next = std::make_unique<RowResampler>(proto, hdr.width, hdr.height, sizes[1].first,
                                              sizes[1].second, opts.pyramid.filter,
                                              opts.pyramid.wrap);
    std::vector<double> sums(out_proto.channels, 0.0);
    double covered = 0; // level 0's texels above --alpha-coverage
    // Writes a band of raw level data (normal maps: renormalised first).
    auto write = [&](int level, int y0, const Image& raw) {
        if (opts.normal_map) {
            Image out = normal_level(raw, enc, opts.variance_alpha);
            if (level == 0)
                add_channel_sums(out, sums);
            writer.write_band(level, y0, out);
        } else {
            if (level == 0 && opts.alpha_coverage > 0)
                covered += alpha_coverage(raw, opts.alpha_coverage) * double(raw.pixel_count());
            Image tmp;
            const Image& out =
                output_level(raw, level, opts, covered / double(hdr.pixel_count()), tmp);
            if (level == 0)
                add_channel_sums(out, sums);
            writer.write_band(level, y0, out);
        }
    };
    BandPrefetcher bands(*reader, band, hdr.height);
    for (int y0 = 0; y0 < hdr.height; y0 += band) {
        Image raw = bands.next();
        if (opts.normal_map)
            decode_normals(raw, in_enc);
        write(0, y0, raw);
        if (next) {
            if (opts.pyramid.alpha_weighted)
                weight_by_alpha(raw);
            next->add_rows(y0, raw);
        }
        report(opts.pyramid.progress, 0.75 * (y0 + raw.height) / hdr.height);
    }
    // Level 1 and below the same way: each level, held whole only because
    // it can be written once the level above is, passes in bands to the
    // writer and to the next level's resampler (the same texels as
    // build_pyramid's). At most two levels are held: for a 32768^2 RGB
    // float input 3.2 GB (level 1) and 0.8 GB (level 2).
    Image level = next ? next->finish() : Image();
    next.reset();
    if (opts.pyramid.alpha_weighted)
        unweight_by_alpha(level);
    for (std::size_t l = 1; l < sizes.size(); ++l) {
        std::unique_ptr<RowResampler> below;
        if (l + 1 < sizes.size())
            below = std::make_unique<RowResampler>(proto, level.width, level.height,
                                                   sizes[l + 1].first, sizes[l + 1].second,
                                                   opts.pyramid.filter, opts.pyramid.wrap);
        // --alpha-coverage scales a level's alpha by the whole level: it is
        // written whole.
        const bool whole = opts.alpha_coverage > 0;
        if (whole)
            write(int(l), 0, level);
        const int rows = writer.band_rows(int(l));
        for (int y0 = 0; y0 < level.height; y0 += rows) {
            Image raw = like(level, level.width, std::min(rows, level.height - y0));
            std::copy(level.row(y0), level.row(y0) + raw.value_count(), raw.pixels.begin());
            if (!whole)
                write(int(l), y0, raw);
            if (below) {
                if (opts.pyramid.alpha_weighted)
                    weight_by_alpha(raw);
                below->add_rows(y0, raw);
            }
        }
        level = below ? below->finish() : Image();
        if (below && opts.pyramid.alpha_weighted)
            unweight_by_alpha(level);
    }
    for (double& s : sums)
        s /= double(hdr.pixel_count());
    writer.finish(sums);
    report(opts.pyramid.progress, 1.0);
}

} // namespace

void make_mip_texture(const std::string& input, const std::string& output,
                      const MipTextureOptions& opts)
{
    make_texture(input, nullptr, output, opts);
}

void make_mip_texture_from_memory(std::vector<unsigned char> bytes, const std::string& name,
                                  const std::string& output, const MipTextureOptions& opts)
{
    make_texture(name, &bytes, output, opts);
}

} // namespace texkit
