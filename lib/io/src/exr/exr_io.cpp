#include "exr/exr_io.h"

#include <algorithm>
#include <cctype>
#include <climits>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <functional>
#include <stdexcept>

#include <Imath/half.h>
#include <OpenEXR/Iex.h>
#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfEnvmapAttribute.h>
#include <OpenEXR/ImfFloatAttribute.h>
#include <OpenEXR/ImfFloatVectorAttribute.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfIO.h>
#include <OpenEXR/ImfInputFile.h>
#include <OpenEXR/ImfIntAttribute.h>
#include <OpenEXR/ImfOutputFile.h>
#include <OpenEXR/ImfStdIO.h>
#include <OpenEXR/ImfStringAttribute.h>
#include <OpenEXR/ImfTestFile.h>
#include <OpenEXR/ImfThreading.h>
#include <OpenEXR/ImfTiledInputFile.h>
#include <OpenEXR/ImfTiledOutputFile.h>
#include <openexr.h>

#include "texkit/core/check.h"
#include "texkit/core/error.h"
#include "texkit/core/parallel.h"

#include "exr/exr_chunk.h"
#include "exr/exr_header.h"

namespace texkit::detail {

namespace {

// Threads for OpenEXR's block (de)compression pool: twice the workers, so
// that while some wait on file reads and in-order writes the others keep
// (de)compressing (on 2 cores a 4K float zip EXR reads in 0.65 s with 4
// threads, 0.91 s with 2). Output bytes do not depend on it.
int io_threads()
{
    return 2 * threads();
}

class MemoryIStream : public Imf::IStream {
public:
    explicit MemoryIStream(const std::vector<unsigned char>& d)
        : Imf::IStream("stdin"), data_(d)
    {}
    bool read(char c[], int n) override
    {
        // pos_ may be anything a damaged offset table seeked to.
        if (n < 0 || pos_ > data_.size() || uint64_t(n) > data_.size() - pos_)
            throw Iex::InputExc("unexpected end of file");
        std::memcpy(c, data_.data() + pos_, std::size_t(n));
        pos_ += uint64_t(n);
        return pos_ < data_.size();
    }
    uint64_t tellg() override { return pos_; }
    void seekg(uint64_t pos) override { pos_ = pos; }

private:
    const std::vector<unsigned char>& data_;
    uint64_t pos_ = 0;
};

// "zip", "zip:6", "dwaa:45", ... -> header compression settings; true
// when the spec names a level.
bool set_compression(Imf::Header& h, const std::string& spec)
{
    std::string name = spec.empty() ? "zip" : spec;
    std::string level;
    auto colon = name.find(':');
    if (colon != std::string::npos) {
        level = name.substr(colon + 1);
        name  = name.substr(0, colon);
    }
    static const std::pair<const char*, Imf::Compression> table[] = {
        { "none", Imf::NO_COMPRESSION },   { "rle", Imf::RLE_COMPRESSION },
        { "zips", Imf::ZIPS_COMPRESSION }, { "zip", Imf::ZIP_COMPRESSION },
        { "piz", Imf::PIZ_COMPRESSION },   { "pxr24", Imf::PXR24_COMPRESSION },
        { "b44", Imf::B44_COMPRESSION },   { "b44a", Imf::B44A_COMPRESSION },
        { "dwaa", Imf::DWAA_COMPRESSION }, { "dwab", Imf::DWAB_COMPRESSION },
    };
    for (auto& t : table)
        if (name == t.first) {
            h.compression() = t.second;
            if (!level.empty()) {
                try {
                    if (name == "zip" || name == "zips")
                        h.zipCompressionLevel() = std::stoi(level);
                    else if (name == "dwaa" || name == "dwab")
                        h.dwaCompressionLevel() = std::stof(level);
                } catch (...) {
                    throw usage_error("bad compression level in '" + spec + "'");
                }
            }
            return !level.empty();
        }
    throw usage_error("unknown EXR compression '" + spec
                      + "' (use none, rle, zips, zip, piz, pxr24, b44, b44a, "
                        "dwaa or dwab)");
}

const int average_digits_width = 15; // "+1.23456789e-01"

} // namespace

std::string average_color_text(const std::vector<double>& v)
{
    std::string s;
    char buf[40];
    for (std::size_t i = 0; i < v.size(); ++i) {
        std::snprintf(buf, sizeof buf, "%+.8e", v[i]);
        std::string t = buf;
        if (t.size() != std::size_t(average_digits_width)) // nan, inf, e+100
            t = "+0.00000000e+00";
        s += (i ? "," : "") + t;
    }
    return s;
}

// ---- Reading --------------------------------------------------------------

ExrReader::ExrReader(const std::string& path, const std::vector<unsigned char>* memory)
{
    Imf::setGlobalThreadCount(io_threads());
    // The reader owns the stream, so that the levels below level 0 are read
    // from the same open file (lower_levels).
    if (memory)
        stream_ = std::make_unique<MemoryIStream>(*memory);
    else
        stream_ = std::make_unique<Imf::StdIFStream>(path.c_str());
    file_ = std::make_unique<Imf::InputFile>(*stream_, Imf::globalThreadCount());
}

ExrReader::~ExrReader() = default;

namespace {

// OIIO's channel order: by layer (unlayered first), then R, G, B, Y, A
// (any case; red/green/blue/alpha too), then by name.
std::vector<std::string> oiio_channel_order(std::vector<std::string> names)
{
    auto layer = [](const std::string& n) {
        auto dot = n.rfind('.');
        return dot == std::string::npos ? std::string() : n.substr(0, dot);
    };
    auto rank = [](const std::string& n) {
        std::string b = n.substr(n.rfind('.') == std::string::npos ? 0 : n.rfind('.') + 1);
        for (char& c : b)
            c = char(std::tolower(static_cast<unsigned char>(c)));
        if (b == "r" || b == "red")
            return 0;
        if (b == "g" || b == "green")
            return 1;
        if (b == "b" || b == "blue")
            return 2;
        if (b == "y")
            return 3;
        if (b == "a" || b == "alpha")
            return 4;
        return 5;
    };
    std::stable_sort(names.begin(), names.end(),
                     [&](const std::string& a, const std::string& b) {
                         std::string la = layer(a), lb = layer(b);
                         if (la != lb)
                             return la < lb;
                         int ra = rank(a), rb = rank(b);
                         if (ra != rb)
                             return ra < rb;
                         return a < b;
                     });
    return names;
}

} // namespace

codec::Header ExrReader::header_info() const
{
    const Imf::Header& h  = file_->header();
    const Imath::Box2i dw = h.dataWindow();
    codec::Header info;
    info.width       = int(std::min<int64_t>(INT32_MAX, int64_t(dw.max.x) - dw.min.x + 1));
    info.height      = int(std::min<int64_t>(INT32_MAX, int64_t(dw.max.y) - dw.min.y + 1));
    info.format_name = "openexr";
    std::vector<std::string> names;
    int type   = -1;
    bool mixed = false;
    for (auto it = h.channels().begin(); it != h.channels().end(); ++it) {
        names.push_back(it.name());
        if (type >= 0 && type != int(it.channel().type))
            mixed = true;
        type = int(it.channel().type);
    }
    info.channel_names = oiio_channel_order(names);
    info.channels      = int(names.size());
    for (int c = 0; c < info.channels; ++c) {
        const std::string& n = info.channel_names[std::size_t(c)];
        if (n == "A" || n == "a" || n == "Alpha" || n == "alpha") {
            info.alpha_channel = c;
            break;
        }
    }
    info.format = mixed || type < 0   ? DataFormat::float32
                  : type == Imf::HALF ? DataFormat::half
                  : type == Imf::UINT ? DataFormat::uint32
                                      : DataFormat::float32;
    if (auto* cs = h.findTypedAttribute<Imf::StringAttribute>("oiio:ColorSpace"))
        info.colorspace = cs->value();
    for (auto it = file_->header().begin(); it != file_->header().end(); ++it) {
        std::string name = it.name();
        if (name != "wrapmodes" && name.rfind("texkit:", 0) != 0)
            continue;
        if (auto* s = dynamic_cast<const Imf::StringAttribute*>(&it.attribute()))
            info.attributes[name] = s->value();
    }
    return info;
}

int ExrReader::envmap() const
{
    auto* a = file_->header().findTypedAttribute<Imf::EnvmapAttribute>("envmap");
    return a ? int(a->value()) : -1;
}

bool is_exr_file(const std::string& path)
{
    return Imf::isOpenExrFile(path.c_str());
}

std::vector<Image> ExrReader::lower_levels(const Image& level0, const std::string& path,
                                           const Limits& limits)
{
    std::vector<Image> levels;
    const Imf::Header& h = file_->header();
    if (!h.hasTileDescription() || h.tileDescription().mode != Imf::MIPMAP_LEVELS)
        return levels;
    try {
        // Level 0 is read: the stream passes from the scanline view to the
        // tiled one, which sees every level.
        file_.reset();
        stream_->seekg(0);
        Imf::TiledInputFile file(*stream_, Imf::globalThreadCount());
        if (file.numLevels() < 2)
            return levels;
        uint64_t bytes = 0;
        for (int l = 1; l < file.numLevels(); ++l)
            bytes += uint64_t(file.levelWidth(l)) * uint64_t(file.levelHeight(l))
                     * level0.channels * sizeof(float);
        if (bytes > limits.max_memory)
            throw Error(path, "its MIP levels are over the memory budget; raise "
                                  + option("max-memory"));
        for (int l = 1; l < file.numLevels(); ++l) {
            const Imath::Box2i dw = file.dataWindowForLevel(l, l);
            const int w = dw.max.x - dw.min.x + 1, h = dw.max.y - dw.min.y + 1;
            Image img            = like_for_writing(level0, w, h);
            const int C          = level0.channels;
            const std::size_t xs = std::size_t(C) * sizeof(float), ys = xs * w;
            char* origin = reinterpret_cast<char*>(img.pixels.data())
                           - std::ptrdiff_t(dw.min.x) * std::ptrdiff_t(xs)
                           - std::ptrdiff_t(dw.min.y) * std::ptrdiff_t(ys);
            Imf::FrameBuffer fb;
            for (int c = 0; c < C; ++c)
                fb.insert(level0.channel_names[c],
                          Imf::Slice(Imf::FLOAT, origin + c * sizeof(float), xs, ys));
            file.setFrameBuffer(fb);
            file.readTiles(0, file.numXTiles(l) - 1, 0, file.numYTiles(l) - 1, l, l);
            levels.push_back(std::move(img));
        }
    } catch (const Error&) {
        throw;
    } catch (const std::exception& e) {
        throw Error(path, std::string("cannot read its MIP levels: ") + e.what());
    }
    return levels;
}

std::map<std::string, std::vector<float>> ExrReader::texkit_floats() const
{
    std::map<std::string, std::vector<float>> out;
    const Imf::Header& h = file_->header();
    for (auto it = h.begin(); it != h.end(); ++it) {
        std::string name = it.name();
        if (name.rfind("texkit:", 0) != 0)
            continue;
        if (auto* f = dynamic_cast<const Imf::FloatAttribute*>(&it.attribute()))
            out[name] = { f->value() };
        else if (auto* v = dynamic_cast<const Imf::FloatVectorAttribute*>(&it.attribute()))
            out[name] = v->value();
    }
    return out;
}

bool ExrReader::usable(int width, int height, const std::vector<std::string>& names) const
{
    const Imf::Header& h  = file_->header();
    const Imath::Box2i dw = h.dataWindow();
    if (int64_t(dw.max.x) - dw.min.x + 1 != width || int64_t(dw.max.y) - dw.min.y + 1 != height)
        return false;
    for (const auto& n : names) {
        const Imf::Channel* ch = h.channels().findChannel(n);
        if (!ch || ch->xSampling != 1 || ch->ySampling != 1)
            return false;
    }
    return true;
}

void ExrReader::read_rows(int y0, int y1, const std::vector<std::string>& names, int width,
                          float* dst)
{
    read_rows_as(y0, y1, names, width, dst, int(Imf::FLOAT));
}

void ExrReader::read_rows(int y0, int y1, const std::vector<std::string>& names, int width,
                          uint32_t* dst)
{
    read_rows_as(y0, y1, names, width, dst, int(Imf::UINT));
}

void ExrReader::read_rows_as(int y0, int y1, const std::vector<std::string>& names, int width,
                             void* dst, int pixel_type)
{
    // float and uint32 are both 4 bytes.
    const Imath::Box2i dw = file_->header().dataWindow();
    const std::size_t xs  = names.size() * 4;
    const std::size_t ys  = xs * std::size_t(width);
    // Slices address pixel (x, y) at base + x*xs + y*ys in file coordinates.
    char* base = reinterpret_cast<char*>(dst) - std::ptrdiff_t(dw.min.x) * std::ptrdiff_t(xs)
                 - (std::ptrdiff_t(dw.min.y) + y0) * std::ptrdiff_t(ys);
    Imf::FrameBuffer fb;
    for (std::size_t c = 0; c < names.size(); ++c)
        fb.insert(names[c], Imf::Slice(Imf::PixelType(pixel_type), base + c * 4, xs, ys));
    file_->setFrameBuffer(fb);
    file_->readPixels(dw.min.y + y0, dw.min.y + y1 - 1);
}

// ---- Writing --------------------------------------------------------------

// A file with no or ZIP compression, written through OpenEXR's core library
// from chunks that texkit packs and compresses itself, many at once on its
// thread pool, then hands over in file order. The header is the one built
// for the C++ library, attribute by attribute.
struct ExrWriter::Direct {
    exr_context_t ctx = nullptr;
    std::string target, path, error; // target: the name errors give
    bool zip         = false;
    int zip_level    = -1;
    bool zip_sampled = false;   // ZIP at the default level: see emit
    int tile_w = 0, tile_h = 0; // 0: a scanline file
    int lines = 1;              // scanlines per chunk
    std::vector<std::pair<int, int>> levels;
    std::vector<int> order; // file channel k = interleaved channel order[k]
    std::vector<std::vector<unsigned char>> chunks; // one group's, encoded
    Progress progress;                              // texels written of all levels'
    double texels_done = 0, texels_total = 1;

    ~Direct()
    {
        if (ctx)
            exr_finish(&ctx);
    }
    // OpenEXR's core library failing: a full disk, a lost file system.
    void check(exr_result_t r) const
    {
        if (r != EXR_ERR_SUCCESS)
            throw Error(target,
                        std::string("cannot write: ")
                            + (error.empty() ? exr_get_default_error_message(r) : error));
    }
    static void on_error(exr_const_context_t c, exr_result_t, const char* msg)
    {
        void* self = nullptr;
        if (exr_get_user_data(c, &self) == EXR_ERR_SUCCESS && self)
            static_cast<Direct*>(self)->error = msg ? msg : "";
    }
    void open(const Imf::Header& h, const std::vector<std::string>& names, Imf::PixelType pt);
    void write(int level, int y0, int width, int rows, int channels, int esize,
               const unsigned char* raw);

private:
    // Texels of one chunk: rows `stride` bytes apart.
    struct Rect {
        const unsigned char* src;
        std::size_t stride;
        int width, rows;
    };
    // Packs and encodes chunks [0, count) in parallel, then passes each to
    // `put` in order.
    void emit(
        int64_t count, int esize, const std::function<Rect(int64_t)>& rect,
        const std::function<exr_result_t(int64_t, const std::vector<unsigned char>&)>& put);
    void write_tiles(int level, int y0, int width, int rows, std::size_t pixel, int esize,
                     const unsigned char* raw);
    void write_scanlines(int y0, int width, int rows, std::size_t pixel, int esize,
                         const unsigned char* raw);
};

void ExrWriter::Direct::open(const Imf::Header& h, const std::vector<std::string>& names,
                             Imf::PixelType pt)
{
    exr_context_initializer_t init = EXR_DEFAULT_CONTEXT_INITIALIZER;
    init.error_handler_fn          = &on_error;
    init.user_data                 = this;
    check(exr_start_write(&ctx, path.c_str(), EXR_WRITE_FILE_DIRECTLY, &init));
    // Names over 31 bytes need OpenEXR 1.7's long-name flag; set it only then.
    bool long_names = std::any_of(names.begin(), names.end(),
                                  [](const std::string& n) { return n.size() > 31; });
    for (auto it = h.begin(); it != h.end(); ++it)
        long_names = long_names || std::strlen(it.name()) > 31
                     || std::strlen(it.attribute().typeName()) > 31;
    check(exr_set_longname_support(ctx, long_names ? 1 : 0));
    int part = 0;
    check(exr_add_part(ctx, nullptr, tile_w > 0 ? EXR_STORAGE_TILED : EXR_STORAGE_SCANLINE,
                       &part));
    const exr_compression_t comp = !zip ? EXR_COMPRESSION_NONE
                                   : h.compression() == Imf::ZIPS_COMPRESSION
                                       ? EXR_COMPRESSION_ZIPS
                                       : EXR_COMPRESSION_ZIP;
    lines                        = comp == EXR_COMPRESSION_ZIP ? 16 : 1;
    check(exr_initialize_required_attr_simple(ctx, part, levels[0].first, levels[0].second,
                                              comp));
    if (tile_w > 0)
        check(exr_set_tile_descriptor(ctx, part, uint32_t(tile_w), uint32_t(tile_h),
                                      levels.size() > 1 ? EXR_TILE_MIPMAP_LEVELS
                                                        : EXR_TILE_ONE_LEVEL,
                                      EXR_TILE_ROUND_DOWN));
    const exr_pixel_type_t ept = pt == Imf::HALF   ? EXR_PIXEL_HALF
                                 : pt == Imf::UINT ? EXR_PIXEL_UINT
                                                   : EXR_PIXEL_FLOAT;
    for (const auto& n : names)
        if (exr_add_channel(ctx, part, n.c_str(), ept, EXR_PERCEPTUALLY_LOGARITHMIC, 1, 1) < 0)
            check(EXR_ERR_INVALID_ARGUMENT);
    const exr_attr_chlist_t* list = nullptr;
    check(exr_get_channels(ctx, part, &list));
    for (int k = 0; k < list->num_channels; ++k) {
        std::string n(list->entries[k].name.str, std::size_t(list->entries[k].name.length));
        order.push_back(int(std::find(names.begin(), names.end(), n) - names.begin()));
    }
    // Every other attribute, as the C++ library would have written it.
    static const char* const built_in[] = {
        "channels",           "compression",       "dataWindow",
        "displayWindow",      "lineOrder",         "pixelAspectRatio",
        "screenWindowCenter", "screenWindowWidth", "tiles"
    };
    for (auto it = h.begin(); it != h.end(); ++it) {
        const char* n = it.name();
        if (std::any_of(std::begin(built_in), std::end(built_in),
                        [&](const char* b) { return std::strcmp(b, n) == 0; }))
            continue;
        const Imf::Attribute& a = it.attribute();
        if (auto* v = dynamic_cast<const Imf::StringAttribute*>(&a))
            check(exr_attr_set_string(ctx, part, n, v->value().c_str()));
        else if (auto* i = dynamic_cast<const Imf::IntAttribute*>(&a))
            check(exr_attr_set_int(ctx, part, n, i->value()));
        else if (auto* f = dynamic_cast<const Imf::FloatAttribute*>(&a))
            check(exr_attr_set_float(ctx, part, n, f->value()));
        else if (auto* fv = dynamic_cast<const Imf::FloatVectorAttribute*>(&a))
            check(exr_attr_set_float_vector(ctx, part, n, int32_t(fv->value().size()),
                                            fv->value().data()));
        else if (auto* e = dynamic_cast<const Imf::EnvmapAttribute*>(&a))
            check(exr_attr_set_envmap(ctx, part, n, exr_envmap_t(e->value())));
        else
            TEXKIT_CHECK(false, std::string("no core writer for attribute ") + n);
    }
    check(exr_write_header(ctx));
    if (tile_w > 0) {
        int nx = 0, ny = 0;
        check(exr_get_tile_levels(ctx, part, &nx, &ny));
        TEXKIT_CHECK(nx == int(levels.size()), std::to_string(levels.size())
                                                   + " levels given, the file needs "
                                                   + std::to_string(nx));
    }
}

// Groups of at least 64 chunks: enough to share among the threads, few
// enough that the encoded group stays small (a whole level or image at
// once would hold a second copy of it).
constexpr int64_t chunk_group = 64;
// The default level's sample of a group, and the saving that keeps ZIP.
constexpr int64_t zip_sample_step = 8;
constexpr double zip_min_saving   = 0.03;

void ExrWriter::Direct::emit(
    int64_t count, int esize, const std::function<Rect(int64_t)>& rect,
    const std::function<exr_result_t(int64_t, const std::vector<unsigned char>&)>& put)
{
    chunks.resize(std::size_t(count));
    // Chunks i with i % step == first, packed and (if `compress`) encoded.
    auto encode = [&](int64_t step, int64_t first, bool compress) {
        parallel_for(0, (count - first + step - 1) / step, [&](int64_t b, int64_t e) {
            // One compressor per thread, kept: libdeflate's tables are large.
            thread_local std::unique_ptr<ZipEncoder> encoder;
            thread_local std::vector<unsigned char> packed;
            if (compress
                && (!encoder || encoder->level() != ZipEncoder::effective_level(zip_level)))
                encoder = std::make_unique<ZipEncoder>(zip_level);
            for (int64_t j = b; j < e; ++j) {
                const int64_t i = first + j * step;
                const Rect r    = rect(i);
                auto& out       = chunks[std::size_t(i)];
                packed.resize(std::size_t(r.width) * std::size_t(r.rows) * order.size()
                              * std::size_t(esize));
                pack_chunk(r.src, r.stride, r.width, r.rows, esize, order, packed.data());
                if (compress)
                    encoder->encode(packed.data(), packed.size(), out);
                else
                    out = packed;
            }
        });
    };
    if (zip_sampled && count >= 2 * zip_sample_step) {
        // At the default level a group is compressed only where ZIP pays:
        // every 8th chunk is, and the others too only when those saved at
        // least 3%. Float texels whose low bits are grain save about 2%
        // (a 4K photo: 262.7 against 268.6 MB), at half of mkmip's time;
        // such chunks are stored as they are, as EXR allows any chunk.
        encode(zip_sample_step, 0, true);
        double raw = 0, kept = 0;
        for (int64_t i = 0; i < count; i += zip_sample_step) {
            const Rect r = rect(i);
            raw += double(r.width) * r.rows * double(order.size() * std::size_t(esize));
            kept += double(chunks[std::size_t(i)].size());
        }
        const bool pays = kept <= (1 - zip_min_saving) * raw;
        for (int64_t first = 1; first < zip_sample_step; ++first)
            encode(zip_sample_step, first, pays);
    } else {
        encode(1, 0, zip);
    }
    for (int64_t i = 0; i < count; ++i) {
        check(put(i, chunks[std::size_t(i)]));
        const Rect r = rect(i);
        texels_done += double(r.width) * r.rows;
    }
    report(progress, texels_done / texels_total);
}

void ExrWriter::Direct::write_tiles(int level, int y0, int width, int rows, std::size_t pixel,
                                    int esize, const unsigned char* raw)
{
    const int level_h        = levels[std::size_t(level)].second;
    const int ntx            = (width + tile_w - 1) / tile_w;
    const int ty_end         = (y0 + rows - 1) / tile_h + 1;
    const std::size_t stride = pixel * std::size_t(width);
    const int group          = int(std::max<int64_t>(1, (chunk_group + ntx - 1) / ntx));
    for (int ty0 = y0 / tile_h; ty0 < ty_end; ty0 += group) {
        auto rect = [&](int64_t i) {
            const int x0 = int(i % ntx) * tile_w, ya = (ty0 + int(i / ntx)) * tile_h;
            return Rect { raw + std::size_t(ya - y0) * stride + std::size_t(x0) * pixel, stride,
                          std::min(tile_w, width - x0), std::min(tile_h, level_h - ya) };
        };
        auto put = [&](int64_t i, const std::vector<unsigned char>& c) {
            return exr_write_tile_chunk(ctx, 0, int(i % ntx), ty0 + int(i / ntx), level, level,
                                        c.data(), c.size());
        };
        emit(int64_t(ntx) * std::min(group, ty_end - ty0), esize, rect, put);
    }
}

void ExrWriter::Direct::write_scanlines(int y0, int width, int rows, std::size_t pixel,
                                        int esize, const unsigned char* raw)
{
    const int height = levels[0].second;
    // Every caller writes whole images; bands would have to be whole chunks.
    TEXKIT_CHECK(y0 % lines == 0 && (rows % lines == 0 || y0 + rows == height),
                 "scanline bands must be whole chunks of " + std::to_string(lines) + " rows");
    const std::size_t stride = pixel * std::size_t(width);
    const int count          = (rows + lines - 1) / lines;
    for (int c0 = 0; c0 < count; c0 += int(chunk_group)) {
        const int y = y0 + c0 * lines;
        auto rect   = [&](int64_t i) {
            const int ya = y + int(i) * lines;
            return Rect { raw + std::size_t(ya - y0) * stride, stride, width,
                          std::min(lines, y0 + rows - ya) };
        };
        auto put = [&](int64_t i, const std::vector<unsigned char>& c) {
            return exr_write_scanline_chunk(ctx, 0, y + int(i) * lines, c.data(), c.size());
        };
        emit(std::min(int(chunk_group), count - c0), esize, rect, put);
    }
}

void ExrWriter::Direct::write(int level, int y0, int width, int rows, int channels, int esize,
                              const unsigned char* raw)
{
    const std::size_t pixel = std::size_t(channels) * std::size_t(esize);
    if (tile_w > 0)
        write_tiles(level, y0, width, rows, pixel, esize, raw);
    else
        write_scanlines(y0, width, rows, pixel, esize, raw);
}

ExrWriter::ExrWriter(const std::string& target, const std::string& path,
                     const std::vector<std::pair<int, int>>& levels, const Image& proto,
                     DataFormat df, const WriteOptions& opts,
                     const std::vector<std::pair<std::string, std::string>>& attributes,
                     bool reserve_average)
    : target_(target), path_(path), channels_(proto.channels), names_(proto.channel_names),
      reserve_average_(reserve_average)
{
    Imf::setGlobalThreadCount(io_threads());
    Imf::Header h(levels[0].first, levels[0].second);
    const bool zip_level_given = set_compression(h, opts.compression);
    Imf::PixelType pt          = df == DataFormat::half     ? Imf::HALF
                                 : df == DataFormat::uint32 ? Imf::UINT
                                                            : Imf::FLOAT;
    pixel_type_                = int(pt);
    for (const auto& n : names_)
        h.channels().insert(n, Imf::Channel(pt));
    for (auto& kv : attributes)
        h.insert(kv.first, Imf::StringAttribute(kv.second));
    for (auto& kv : proto.metadata.strings)
        h.insert(kv.first, Imf::StringAttribute(kv.second));
    for (auto& kv : proto.metadata.ints) {
        if (kv.first == "envmap") // OpenEXR's own type: 0 lat-long, 1 cube
            h.insert(kv.first, Imf::EnvmapAttribute(Imf::Envmap(kv.second)));
        else
            h.insert(kv.first, Imf::IntAttribute(kv.second));
    }
    for (auto& kv : proto.metadata.floats) {
        if (kv.second.size() == 1)
            h.insert(kv.first, Imf::FloatAttribute(kv.second[0]));
        else
            h.insert(kv.first, Imf::FloatVectorAttribute(kv.second));
    }
    if (reserve_average)
        h.insert("oiio:AverageColor",
                 Imf::StringAttribute(average_color_text(std::vector<double>(channels_, 0.0))));
    if (reserve_average && opts.content_hash)
        h.insert("oiio:SHA-1", Imf::StringAttribute(std::string(40, '0')));
    const bool direct = h.compression() == Imf::NO_COMPRESSION
                        || h.compression() == Imf::ZIP_COMPRESSION
                        || h.compression() == Imf::ZIPS_COMPRESSION;
    if (direct) {
        direct_               = std::make_unique<Direct>();
        direct_->target       = target;
        direct_->path         = path;
        direct_->zip          = h.compression() != Imf::NO_COMPRESSION;
        direct_->zip_level    = h.zipCompressionLevel();
        direct_->zip_sampled  = direct_->zip && !zip_level_given;
        direct_->tile_w       = std::max(0, opts.tile_width);
        direct_->tile_h       = opts.tile_height > 0 ? opts.tile_height : direct_->tile_w;
        direct_->levels       = levels;
        direct_->progress     = opts.progress;
        direct_->texels_total = 0;
        for (auto& l : levels)
            direct_->texels_total += double(l.first) * l.second;
        TEXKIT_CHECK(levels.size() == 1 || direct_->tile_w > 0, "MIP levels need a tiled file");
        direct_->open(h, names_, pt);
    } else if (opts.tile_width > 0) {
        int tw = opts.tile_width, th = opts.tile_height > 0 ? opts.tile_height : tw;
        h.setTileDescription(
            Imf::TileDescription(tw, th,
                                 levels.size() > 1 ? Imf::MIPMAP_LEVELS : Imf::ONE_LEVEL,
                                 Imf::ROUND_DOWN));
        tiled_ =
            std::make_unique<Imf::TiledOutputFile>(path.c_str(), h, Imf::globalThreadCount());
        TEXKIT_CHECK(tiled_->numLevels() == int(levels.size()),
                     std::to_string(levels.size()) + " levels given, the file needs "
                         + std::to_string(tiled_->numLevels()));
    } else {
        TEXKIT_CHECK(levels.size() == 1, "MIP levels need a tiled file");
        scan_ = std::make_unique<Imf::OutputFile>(path.c_str(), h, Imf::globalThreadCount());
    }
}

ExrWriter::~ExrWriter() = default;

int ExrWriter::tile_height() const
{
    if (direct_)
        return direct_->tile_h; // 0 for scanline files
    return tiled_ ? int(tiled_->tileYSize()) : 0;
}

int ExrWriter::group_rows(int level) const
{
    if (!direct_) // OpenEXR's writer: any whole tile rows
        return std::max(1, tile_height());
    if (direct_->tile_w == 0)
        return direct_->lines * int(chunk_group);
    const int64_t ntx =
        (direct_->levels[std::size_t(level)].first + direct_->tile_w - 1) / direct_->tile_w;
    return direct_->tile_h * int(std::max<int64_t>(1, (chunk_group + ntx - 1) / ntx));
}

void ExrWriter::write_band(int level, int y0, const Image& band)
{
    // OpenEXR writes only from buffers of the file's own pixel type.
    const std::size_t n = band.value_count();
    std::vector<half> h;
    std::vector<uint32_t> u;
    const char* data  = reinterpret_cast<const char*>(band.pixels.data());
    Imf::PixelType pt = Imf::PixelType(pixel_type_);
    if (pt == Imf::HALF) {
        h.resize(n);
        parallel_for(
            0, int64_t(n),
            [&](int64_t b, int64_t e) {
                for (int64_t i = b; i < e; ++i)
                    h[i] = half(band.pixels[i]);
            },
            65536);
        data = reinterpret_cast<const char*>(h.data());
    } else if (pt == Imf::UINT) {
        u.resize(n);
        for (std::size_t i = 0; i < n; ++i) {
            float v = band.pixels[i];
            u[i]    = !(v > 0.0f) ? 0u : v >= 4294967295.0f ? 4294967295u : uint32_t(v + 0.5f);
        }
        data = reinterpret_cast<const char*>(u.data());
    }
    write_raw_band(level, y0, band.width, band.height, data);
}

void ExrWriter::write_raw_band(int level, int y0, int width, int rows, const void* raw)
{
    Imf::PixelType pt = Imf::PixelType(pixel_type_);
    std::size_t esize = pt == Imf::HALF ? sizeof(half) : 4;
    const char* data  = static_cast<const char*>(raw);
    if (direct_) {
        direct_->write(level, y0, width, rows, channels_, int(esize),
                       static_cast<const unsigned char*>(raw));
        return;
    }
    const std::size_t xs = std::size_t(channels_) * esize;
    const std::size_t ys = xs * std::size_t(width);
    char* base           = const_cast<char*>(data) - std::ptrdiff_t(y0) * std::ptrdiff_t(ys);
    Imf::FrameBuffer fb;
    for (int c = 0; c < channels_; ++c)
        fb.insert(names_[c], Imf::Slice(pt, base + c * esize, xs, ys));
    if (tiled_) {
        tiled_->setFrameBuffer(fb);
        int th  = tiled_->tileYSize();
        int ty0 = y0 / th;
        int ty1 = (y0 + rows - 1) / th;
        // One call for the whole band: OpenEXR compresses its tiles in parallel.
        tiled_->writeTiles(0, tiled_->numXTiles(level) - 1, ty0, ty1, level);
    } else {
        scan_->setFrameBuffer(fb);
        scan_->writePixels(rows);
    }
}

void ExrWriter::finish(const std::vector<double>& average, const std::string& sha1)
{
    if (direct_ && direct_->ctx) {
        exr_result_t r = exr_finish(&direct_->ctx);
        direct_->ctx   = nullptr;
        direct_->check(r);
    }
    direct_.reset();
    tiled_.reset(); // closes the file, writing the offset tables
    scan_.reset();
    if (!reserve_average_)
        return;
    std::string text = average_color_text(average);
    std::vector<unsigned char> head(1 << 16);
    std::fstream f(path_, std::ios::in | std::ios::out | std::ios::binary);
    f.read(reinterpret_cast<char*>(head.data()), std::streamsize(head.size()));
    head.resize(std::size_t(f.gcount()));
    f.clear();
    auto patch = [&](const char* name, const std::string& value) {
        std::size_t at = 0, size = 0;
        if (!find_string_attribute(head, name, at, size) || size != value.size())
            TEXKIT_CHECK(false, std::string("reserved ") + name + " not found in the header");
        f.seekp(std::streamoff(at));
        f.write(value.data(), std::streamsize(size));
    };
    patch("oiio:AverageColor", text);
    if (!sha1.empty())
        patch("oiio:SHA-1", sha1);
    f.flush();
    if (!f)
        throw Error(target_, "cannot write the average colour into the header");
}

} // namespace texkit::detail
