// libtexkit-oiio.so: every format but OpenEXR, and OpenColorIO, through
// OpenImageIO (see lib/io/src/plugin.h for why this is a separate module).
#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <mutex>

#include <OpenColorIO/OpenColorIO.h>
#include <OpenImageIO/color.h>
#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>

#include "texkit/core/error.h"

#include "oiio/plugin.h"

namespace OCIO = OCIO_NAMESPACE;

namespace texkit::plugin {

namespace {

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

// A reader's messages, one line each, repeats dropped, at most three (a
// damaged file can make a reader say the same thing for every row).
std::string squeeze(const std::string& text)
{
    std::vector<std::string> lines;
    std::size_t start = 0, more = 0;
    while (start < text.size()) {
        std::size_t nl   = text.find('\n', start);
        std::string line = text.substr(start, nl == std::string::npos ? nl : nl - start);
        start            = nl == std::string::npos ? text.size() : nl + 1;
        if (line.empty() || std::find(lines.begin(), lines.end(), line) != lines.end())
            continue;
        if (lines.size() < 3)
            lines.push_back(line);
        else
            ++more;
    }
    std::string out;
    for (const std::string& l : lines)
        out += (out.empty() ? "" : "; ") + l;
    if (more)
        out += "; (" + std::to_string(more) + " more messages)";
    return out;
}

std::string oiio_error(const std::string& fallback)
{
    std::string e = OIIO::geterror();
    return e.empty() ? fallback : e;
}

class OiioReader : public codec::Reader {
public:
    OiioReader(const std::string& path, const std::vector<unsigned char>* memory,
               const std::string& format)
        : path_(path)
    {
        OIIO::ImageSpec config;
        config.attribute("oiio:UnassociatedAlpha", 1);
        if (memory) {
            proxy_ =
                std::make_unique<OIIO::Filesystem::IOMemReader>(memory->data(), memory->size());
            void* ptr = proxy_.get();
            config.attribute("oiio:ioproxy", OIIO::TypeDesc::PTR, &ptr);
            in_ = OIIO::ImageInput::create(format, false, &config, proxy_.get());
            if (!in_ || !in_->supports("ioproxy"))
                throw Error(path, "cannot read " + format + " from standard input");
            OIIO::ImageSpec opened;
            if (!in_->open("stdin." + format, opened, config))
                throw Error(path, "not a readable " + format + " image: " + in_->geterror());
        } else if (!format.empty()) {
            in_ = OIIO::ImageInput::create(format, false, &config);
            OIIO::ImageSpec opened;
            if (!in_ || !in_->open(path, opened, config))
                throw Error(path, "not a readable " + format + " image ("
                                      + (in_ ? in_->geterror() : oiio_error("no reader"))
                                      + ")");
        } else {
            in_ = OIIO::ImageInput::open(path, &config);
            if (!in_)
                throw Error(path, "not an image file texkit can read ("
                                      + oiio_error("unknown format") + ")");
        }
        const OIIO::ImageSpec& spec = in_->spec();
        h_.width                    = spec.width;
        h_.height                   = spec.height;
        h_.depth                    = spec.depth;
        h_.deep                     = spec.deep;
        h_.channels                 = spec.nchannels;
        h_.channel_names            = spec.channelnames;
        h_.alpha_channel            = spec.alpha_channel;
        h_.format                   = from_typedesc(spec.format);
        h_.colorspace               = spec.get_string_attribute("oiio:ColorSpace");
        for (const auto& p : spec.extra_attribs) {
            std::string name = p.name().string();
            if ((name == "wrapmodes" || name.rfind("texkit:", 0) == 0)
                && p.type() == OIIO::TypeString)
                h_.attributes[name] = p.get_string();
        }
        h_.format_name = in_->format_name();
        // A TIFF's alpha without ExtraSamples' "unassociated" is associated:
        // premultiplied colour (as texkit's own TIFF reader says it).
        if (h_.format_name == "tiff" && h_.alpha_channel >= 0
            && !spec.get_int_attribute("tiff:UnassociatedAlpha"))
            h_.attributes["texkit:alpha"] = "premultiplied";
        // OpenImageIO hands a DDS cube map over as a vertical strip of its
        // six faces in the GPU's order and frame: texkit's gl vstrip.
        if (h_.format_name == "dds" && spec.find_attribute("dds:CubeMapSides"))
            h_.attributes["texkit:convention"] = "gl";
    }
    const codec::Header& header() const override { return h_; }
    void read(float* dst) override
    {
        // Some readers (TIFF, SGI, DDS, PSD) report a short or damaged file
        // only as an error message while returning success with zeros: any
        // message means texels are missing.
        OIIO::geterror(); // drop what the open left
        bool ok         = in_->read_image(0, 0, 0, h_.channels, OIIO::TypeFloat, dst);
        std::string err = in_->geterror();
        if (err.empty())
            err = OIIO::geterror();
        if (!ok || !err.empty())
            throw Error(path_,
                        "cannot read every texel: "
                            + (err.empty() ? std::string("the reader failed") : squeeze(err)));
        in_->close();
    }

private:
    std::string path_;
    std::unique_ptr<OIIO::Filesystem::IOMemReader> proxy_;
    std::unique_ptr<OIIO::ImageInput> in_;
    codec::Header h_;
};

// Writes a tiled image tile by tile, in order, each edge tile padded with
// zeros: OIIO's whole-image tiled write leaves the padding of edge tiles
// uninitialised, so the compressed bytes changed from run to run.
bool write_tiles_padded(OIIO::ImageOutput& out, const Image& img, const OIIO::ImageSpec& spec)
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

void add_metadata(OIIO::ImageSpec& spec, const Metadata& md)
{
    for (auto& kv : md.strings)
        spec.attribute(kv.first, kv.second);
    for (auto& kv : md.ints)
        spec.attribute(kv.first, kv.second);
    for (auto& kv : md.floats) {
        if (kv.second.size() == 1)
            spec.attribute(kv.first, kv.second[0]);
        else
            spec.attribute(kv.first,
                           OIIO::TypeDesc(OIIO::TypeDesc::FLOAT, int(kv.second.size())),
                           kv.second.data());
    }
}

class OiioBackend : public Backend {
public:
    void set_threads(int n) override { OIIO::attribute("threads", n); }

    std::unique_ptr<codec::Reader> open(const std::string& path,
                                        const std::vector<unsigned char>* memory,
                                        const std::string& format) override
    {
        return std::make_unique<OiioReader>(path, memory, format);
    }

    void write(const std::string& name, const std::string& file_path,
               const std::vector<const Image*>& levels, const std::string& fmt, DataFormat df,
               const WriteOptions& opts, const std::string& colorspace,
               const std::string& date) override
    {
        auto out = OIIO::ImageOutput::create(fmt);
        if (!out)
            throw Error(name, "no writer for format " + fmt);
        bool mip = levels.size() > 1;
        if (mip && !out->supports("mipmap") && !out->supports("multiimage"))
            throw Error(name, "format " + fmt + " cannot store MIP levels; use .exr or .tx");
        if (opts.tile_width > 0 && !out->supports("tiles"))
            throw Error(name, "format " + fmt + " cannot store tiles");
        const std::string& path = file_path;
        for (std::size_t li = 0; li < levels.size(); ++li) {
            const Image& img = *levels[li];
            OIIO::ImageSpec spec(img.width, img.height, img.channels, to_typedesc(df));
            spec.channelnames  = img.channel_names;
            spec.alpha_channel = img.alpha_channel;
            if (opts.tile_width > 0) {
                spec.tile_width  = opts.tile_width;
                spec.tile_height = opts.tile_height > 0 ? opts.tile_height : opts.tile_width;
                spec.tile_depth  = 1;
            }
            if (!opts.compression.empty())
                spec.attribute("compression", opts.compression);
            else if (fmt == "tiff")
                spec.attribute("compression", "zip");
            if (!colorspace.empty())
                spec.attribute("oiio:ColorSpace", colorspace);
            else if (fmt == "png" || fmt == "targa")
                // Data (normals, heights) is stored as it is: these writers
                // would divide it by its "alpha" (a two-channel map's y is
                // PNG's alpha, Toksvig's variance a normal map's) to make
                // the unassociated alpha their formats hold.
                spec.attribute("oiio:UnassociatedAlpha", 1);
            if (!opts.software.empty())
                spec.attribute("Software", opts.software);
            // OIIO stamps the wall clock unless told a date: an empty one
            // writes none, so rebuilds give the same bytes.
            spec.attribute("DateTime", date);
            add_metadata(spec, img.metadata);
            auto mode = li == 0                   ? OIIO::ImageOutput::Create
                        : out->supports("mipmap") ? OIIO::ImageOutput::AppendMIPLevel
                                                  : OIIO::ImageOutput::AppendSubimage;
            if (!out->open(path, spec, mode))
                throw Error(name, "cannot write: " + out->geterror());
            bool ok = spec.tile_width > 0
                          ? write_tiles_padded(*out, img, spec)
                          : out->write_image(OIIO::TypeFloat, img.pixels.data());
            if (!ok)
                throw Error(name, "cannot write pixels: " + out->geterror());
        }
        if (!out->close())
            throw Error(name, "cannot finish writing: " + out->geterror());
    }

    void write_tiff_table(const std::string& name, const std::string& file_path,
                          const Image& proto, DataFormat type, const void* data,
                          const WriteOptions& opts, const std::string& date) override
    {
        auto out = OIIO::ImageOutput::create("tiff");
        OIIO::ImageSpec spec(proto.width, proto.height, proto.channels, to_typedesc(type));
        spec.channelnames = proto.channel_names;
        spec.attribute("compression", opts.compression.empty() ? "zip" : opts.compression);
        if (!opts.software.empty())
            spec.attribute("Software", opts.software);
        spec.attribute("DateTime", date);
        for (auto& kv : proto.metadata.strings)
            spec.attribute(kv.first, kv.second);
        if (!out->open(file_path, spec) || !out->write_image(to_typedesc(type), data)
            || !out->close())
            throw Error(name, "cannot write: " + out->geterror());
    }

    bool has_colorspace(const std::string& config, const std::string& name) override
    {
        auto& cfg = colour_config(config);
        for (const auto& n : cfg.getColorSpaceNames())
            if (n == name)
                return true;
        return cfg.getColorSpaceNameByRole(name) != nullptr;
    }

    bool is_data_colorspace(const std::string& config, const std::string& name) override
    {
        // OIIO's ColorConfig does not say; OpenColorIO's own config does.
        std::call_once(ocio_once_, [&] {
            try {
                const char* env = std::getenv("OCIO");
                if (!config.empty())
                    ocio_ = OCIO::Config::CreateFromFile(config.c_str());
                else if (env && *env)
                    ocio_ = OCIO::Config::CreateFromEnv();
            } catch (const OCIO::Exception&) {
                ocio_.reset(); // has_colorspace reports the config's problem
            }
        });
        if (!ocio_)
            return false;
        try {
            OCIO::ConstColorSpaceRcPtr cs = ocio_->getColorSpace(name.c_str());
            return cs && cs->isData();
        } catch (const OCIO::Exception&) {
            return false;
        }
    }

    void convert(const std::string& config, const std::string& from, const std::string& to,
                 float* pixels, int width, int height, int channels, int ncolour) override
    {
        auto& cfg = colour_config(config);
        auto proc = cfg.createColorProcessor(from, to);
        if (!proc)
            throw usage_error("cannot convert colour space '" + from + "' to '" + to
                              + "': " + cfg.geterror());
        proc->apply(pixels, width, height, ncolour, sizeof(float), channels * sizeof(float),
                    std::size_t(width) * channels * sizeof(float));
    }

private:
    std::unique_ptr<OIIO::ColorConfig> config_;
    std::once_flag once_;
    OCIO::ConstConfigRcPtr ocio_;
    std::once_flag ocio_once_;

    OIIO::ColorConfig& colour_config(const std::string& path)
    {
        std::call_once(once_, [&] { config_ = std::make_unique<OIIO::ColorConfig>(path); });
        return *config_;
    }
};

} // namespace

} // namespace texkit::plugin

extern "C" texkit::plugin::Backend* texkit_oiio_backend()
{
    static texkit::plugin::OiioBackend backend;
    return &backend;
}
