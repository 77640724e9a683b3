#include "tiff/tiff_io.h"

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <memory>

#include <libdeflate.h>

#include "texkit/core/parallel.h"

#include "bytes.h"
#include "io_common.h"

namespace texkit::detail {

namespace {

// TIFF 6.0's field types used here.
enum Type : uint16_t { ascii = 2, short_ = 3, long_ = 4, float_ = 11, ifd = 13 };

struct Entry {
    uint16_t tag, type;
    uint32_t count;
    Bytes value; // count values
};

Entry shorts(uint16_t tag, const std::vector<uint32_t>& v)
{
    Entry e { tag, short_, uint32_t(v.size()), {} };
    for (uint32_t x : v)
        e.value.u16(x);
    return e;
}
Entry longs(uint16_t tag, const std::vector<uint32_t>& v, Type type = long_)
{
    Entry e { tag, type, uint32_t(v.size()), {} };
    for (uint32_t x : v)
        e.value.u32(x);
    return e;
}
// A size: SHORT when it fits, as libtiff writes it.
Entry size_field(uint16_t tag, uint32_t v)
{
    return v <= 0xffff ? shorts(tag, { v }) : longs(tag, { v });
}
Entry text(uint16_t tag, const std::string& s)
{
    Entry e { tag, ascii, uint32_t(s.size() + 1), {} };
    e.value.v.assign(s.begin(), s.end());
    e.value.u8(0);
    return e;
}
Entry floats(uint16_t tag, const std::vector<float>& v)
{
    Entry e { tag, float_, uint32_t(v.size()), {} };
    for (float f : v) {
        uint32_t u;
        std::memcpy(&u, &f, 4);
        e.value.u32(u);
    }
    return e;
}

// The Pixar tags OpenImageIO's TextureSystem reads, by attribute name.
constexpr struct {
    const char* name;
    uint16_t tag;
} pixar_strings[] = { { "textureformat", 33302 }, { "wrapmodes", 33303 } };
constexpr struct {
    const char* name;
    uint16_t tag;
    std::size_t count;
} pixar_floats[] = { { "fovcot", 33304, 1 },
                     { "worldtoscreen", 33305, 16 },
                     { "worldtocamera", 33306, 16 } };

// Metadata this writer stores as OIIO's does (the averages and the hash
// are in the description, as maketx writes them; EXR's envmap, which a
// lat-long's textureformat says in TIFF, OIIO's writer leaves out too).
bool covered(const Metadata& md)
{
    for (const auto& kv : md.ints)
        if (kv.first != "envmap")
            return false;
    for (const auto& kv : md.strings) {
        const std::string& key = kv.first;
        if (key != "ImageDescription" && key != "oiio:AverageColor" && key != "oiio:SHA-1"
            && std::none_of(std::begin(pixar_strings), std::end(pixar_strings),
                            [&](const auto& p) { return key == p.name; }))
            return false;
    }
    for (const auto& kv : md.floats)
        if (std::none_of(std::begin(pixar_floats), std::end(pixar_floats), [&](const auto& p) {
                return kv.first == p.name && kv.second.size() == p.count;
            }))
            return false;
    return true;
}

// OpenImageIO's float to unsigned conversion: scaled, + 0.5, clamped.
template <class T> T to_unsigned(float v, float scale)
{
    const float s = v * scale + 0.5f;
    return static_cast<T>(s >= scale ? scale : s > 0 ? s : 0);
}

// One tile, samples little-endian, rows of tw pixels (zeros past the
// image), the predictor applied row by row as libtiff does.
void pack_tile(const Image& img, int x0, int y0, int tw, int th, int bytes, bool is_float,
               bool predict, std::vector<unsigned char>& out)
{
    const int nc              = img.channels;
    const std::size_t row_len = std::size_t(tw) * std::size_t(nc) * std::size_t(bytes);
    out.assign(row_len * std::size_t(th), 0);
    const int w = std::min(tw, img.width - x0), h = std::min(th, img.height - y0);
    std::vector<unsigned char> planes(predict && is_float ? row_len : 0);
    for (int y = 0; y < th; ++y) {
        unsigned char* row = out.data() + std::size_t(y) * row_len;
        if (y < h) {
            const float* src    = img.at(x0, y0 + y);
            const std::size_t n = std::size_t(w) * std::size_t(nc);
            for (std::size_t i = 0; i < n; ++i) {
                if (bytes == 1) {
                    row[i] = to_unsigned<uint8_t>(src[i], 255.0f);
                } else if (bytes == 2) {
                    const uint16_t v = to_unsigned<uint16_t>(src[i], 65535.0f);
                    row[2 * i]       = static_cast<unsigned char>(v);
                    row[2 * i + 1]   = static_cast<unsigned char>(v >> 8);
                } else {
                    std::memcpy(row + 4 * i, src + i, 4); // x86 and ARM: little-endian
                }
            }
        }
        if (!predict)
            continue;
        const std::size_t count = row_len / std::size_t(bytes), stride = std::size_t(nc);
        if (is_float) {
            // Adobe's floating-point predictor (TIFF Technical Note 3): the
            // row's bytes as planes, most significant first, then each byte
            // less the one a pixel before.
            for (std::size_t i = 0; i < count; ++i)
                for (int b = 0; b < bytes; ++b)
                    planes[std::size_t(bytes - 1 - b) * count + i] =
                        row[i * 4 + std::size_t(b)];
            for (std::size_t i = row_len - 1; i >= stride; --i)
                planes[i] = static_cast<unsigned char>(planes[i] - planes[i - stride]);
            std::copy(planes.begin(), planes.end(), row);
        } else if (bytes == 1) {
            for (std::size_t i = row_len - 1; i >= stride; --i)
                row[i] = static_cast<unsigned char>(row[i] - row[i - stride]);
        } else { // each sample less the one a pixel before, mod 2^16
            for (std::size_t i = count - 1; i >= stride; --i) {
                const uint16_t a = uint16_t(row[2 * i] | row[2 * i + 1] << 8);
                const uint16_t b =
                    uint16_t(row[2 * (i - stride)] | row[2 * (i - stride) + 1] << 8);
                const uint16_t d = uint16_t(a - b);
                row[2 * i]       = static_cast<unsigned char>(d);
                row[2 * i + 1]   = static_cast<unsigned char>(d >> 8);
            }
        }
    }
}

struct Deflater {
    libdeflate_compressor* c;
    explicit Deflater(int level) : c(libdeflate_alloc_compressor(level))
    {
        if (!c)
            throw std::bad_alloc();
    }
    ~Deflater() { libdeflate_free_compressor(c); }
    Deflater(const Deflater&)            = delete;
    Deflater& operator=(const Deflater&) = delete;
};

class File {
public:
    File(const std::string& target, const std::string& path)
        : target_(target), f_(std::fopen(path.c_str(), "wb"))
    {
        if (!f_)
            throw Error(target, "cannot write: " + errno_text());
    }
    ~File()
    {
        if (f_)
            std::fclose(f_);
    }
    File(const File&)            = delete;
    File& operator=(const File&) = delete;
    uint64_t offset() const { return offset_; }
    void write(const void* p, std::size_t n)
    {
        if (n && std::fwrite(p, 1, n, f_) != n)
            throw Error(target_, "cannot write: " + errno_text());
        offset_ += n;
    }
    void align() // TIFF's word boundary
    {
        if (offset_ % 2)
            write("", 1);
    }
    void patch32(uint64_t at, uint32_t v)
    {
        unsigned char b[4] = { static_cast<unsigned char>(v),
                               static_cast<unsigned char>(v >> 8),
                               static_cast<unsigned char>(v >> 16),
                               static_cast<unsigned char>(v >> 24) };
        if (std::fseek(f_, long(at), SEEK_SET) != 0 || std::fwrite(b, 1, 4, f_) != 4
            || std::fseek(f_, 0, SEEK_END) != 0)
            throw Error(target_, "cannot write: " + errno_text());
    }
    void close()
    {
        FILE* f = f_;
        f_      = nullptr;
        if (std::fclose(f) != 0)
            throw Error(target_, "cannot write: " + errno_text());
    }

private:
    std::string target_;
    FILE* f_;
    uint64_t offset_ = 0;
};

// Writes a directory (entries sorted by tag) and its out-of-line values;
// returns where it starts and where the next directory's offset goes.
struct Directory {
    uint64_t at, next;
};
Directory write_directory(File& f, std::vector<Entry> entries)
{
    std::sort(entries.begin(), entries.end(),
              [](const Entry& a, const Entry& b) { return a.tag < b.tag; });
    f.align();
    const uint64_t at = f.offset();
    uint64_t extra    = at + 2 + 12 * entries.size() + 4;
    Bytes dir, values;
    dir.u16(uint32_t(entries.size()));
    for (const Entry& e : entries) {
        dir.u16(e.tag);
        dir.u16(e.type);
        dir.u32(e.count);
        if (e.value.v.size() <= 4) {
            dir.v.insert(dir.v.end(), e.value.v.begin(), e.value.v.end());
            dir.v.resize(dir.v.size() + 4 - e.value.v.size(), 0);
        } else {
            dir.u32(uint32_t(extra + values.v.size()));
            values.v.insert(values.v.end(), e.value.v.begin(), e.value.v.end());
            values.pad_to(2);
        }
    }
    const uint64_t next = at + dir.v.size();
    dir.u32(0);
    f.write(dir.v.data(), dir.v.size());
    f.write(values.v.data(), values.v.size());
    return { at, next };
}

} // namespace

bool write_tiff_direct(const std::string& target, const std::string& file_path,
                       const std::vector<const Image*>& levels, DataFormat df,
                       const WriteOptions& opts, const std::string& colorspace,
                       const std::string& date)
{
    const std::string& comp = opts.compression;
    const bool zip          = comp.empty() || comp == "zip" || comp.rfind("zip:", 0) == 0;
    if (!zip && comp != "none")
        return false;
    if (df != DataFormat::uint8 && df != DataFormat::uint16 && df != DataFormat::half
        && df != DataFormat::float32)
        return false;
    if (opts.tile_width <= 0 || levels.empty() || levels[0]->channels < 1
        || (!colorspace.empty() && colorspace != "sRGB" && colorspace != "linear"))
        return false;
    const int tw = opts.tile_width,
              th = opts.tile_height > 0 ? opts.tile_height : opts.tile_width;
    const int nc = levels[0]->channels;
    // TIFF tiles are multiples of 16 texels; offsets are 32 bits.
    if (tw % 16 || th % 16 || tw > 65535 || th > 65535 || nc > 65535)
        return false;
    const int bytes     = df == DataFormat::uint8 ? 1 : df == DataFormat::uint16 ? 2 : 4;
    const bool is_float = bytes == 4;
    double raw          = 0;
    for (const Image* l : levels) {
        if (l->channels != nc || !covered(l->metadata))
            return false;
        raw += double((l->width + tw - 1) / tw) * tw * double((l->height + th - 1) / th) * th
               * nc * bytes;
    }
    if (raw > 3.5 * 1024 * 1024 * 1024) // deflate can grow a little
        return false;
    int level = 6; // zlib's default, as libtiff's
    if (comp.rfind("zip:", 0) == 0)
        level = std::clamp(std::atoi(comp.c_str() + 4), 0, 9);

    guarded(target, "write", [&] {
        File f(target, file_path);
        const unsigned char header[8] = { 'I', 'I', 42, 0, 0, 0, 0, 0 };
        f.write(header, 8);
        uint64_t link = 4; // where the next directory's offset goes
        for (std::size_t li = 0; li < levels.size(); ++li) {
            // half is stored as float (OIIO's TIFF writer does so, unrounded).
            const Image* img = levels[li];
            const int ntx = (img->width + tw - 1) / tw, nty = (img->height + th - 1) / th;
            const int64_t ntiles = int64_t(ntx) * nty;
            std::vector<std::vector<unsigned char>> tiles(static_cast<std::size_t>(ntiles));
            parallel_for(0, ntiles, [&](int64_t b, int64_t e) {
                std::vector<unsigned char> packed, deflated;
                std::unique_ptr<Deflater> d;
                if (zip)
                    d = std::make_unique<Deflater>(level);
                for (int64_t t = b; t < e; ++t) {
                    pack_tile(*img, int(t % ntx) * tw, int(t / ntx) * th, tw, th, bytes,
                              is_float, zip, packed);
                    auto& out = tiles[std::size_t(t)];
                    if (!zip) {
                        out.swap(packed);
                        continue;
                    }
                    deflated.resize(libdeflate_zlib_compress_bound(d->c, packed.size()));
                    const std::size_t n =
                        libdeflate_zlib_compress(d->c, packed.data(), packed.size(),
                                                 deflated.data(), deflated.size());
                    out.assign(deflated.begin(), deflated.begin() + std::ptrdiff_t(n));
                }
            });
            std::vector<uint32_t> offsets, counts;
            for (auto& t : tiles) {
                f.align();
                offsets.push_back(uint32_t(f.offset()));
                counts.push_back(uint32_t(t.size()));
                f.write(t.data(), t.size());
                std::vector<unsigned char>().swap(t);
            }
            const int base = nc >= 3 ? 3 : 1;
            std::vector<Entry> e;
            e.push_back(size_field(256, uint32_t(img->width)));
            e.push_back(size_field(257, uint32_t(img->height)));
            e.push_back(
                shorts(258, std::vector<uint32_t>(std::size_t(nc), uint32_t(8 * bytes))));
            e.push_back(shorts(259, { zip ? 8u : 1u }));
            e.push_back(shorts(262, { base == 3 ? 2u : 1u }));
            const Metadata& md = levels[li]->metadata;
            if (auto it = md.strings.find("ImageDescription"); it != md.strings.end())
                e.push_back(text(270, it->second));
            e.push_back(shorts(274, { 1 }));
            e.push_back(shorts(277, { uint32_t(nc) }));
            e.push_back(shorts(284, { 1 }));
            if (!opts.software.empty())
                e.push_back(text(305, opts.software));
            if (!date.empty())
                e.push_back(text(306, date));
            if (zip)
                e.push_back(shorts(317, { is_float ? 3u : 2u }));
            e.push_back(size_field(322, uint32_t(tw)));
            e.push_back(size_field(323, uint32_t(th)));
            e.push_back(longs(324, offsets));
            e.push_back(longs(325, counts));
            if (nc > base) {
                // Alpha: associated (1) for premultiplied colour and for data,
                // whose channels no reader may scale; unassociated (2) for
                // straight colour, which OIIO's reader premultiplies on read
                // (so its TextureSystem sees what maketx stores). OIIO's
                // writer said 1 for straight colour too.
                const uint32_t alpha = colorspace.empty() || opts.premultiplied_alpha ? 1 : 2;
                std::vector<uint32_t> extra;
                for (int c = base; c < nc; ++c)
                    extra.push_back(c == img->alpha_channel ? alpha : 0u);
                e.push_back(shorts(338, extra));
            }
            e.push_back(
                shorts(339, std::vector<uint32_t>(std::size_t(nc), is_float ? 3u : 1u)));
            for (const auto& p : pixar_strings)
                if (auto it = md.strings.find(p.name); it != md.strings.end())
                    e.push_back(text(p.tag, it->second));
            for (const auto& p : pixar_floats)
                if (auto it = md.floats.find(p.name); it != md.floats.end())
                    e.push_back(floats(p.tag, it->second));
            if (li == 0 && colorspace == "sRGB") { // EXIF ColorSpace 1, as OIIO
                const Directory exif = write_directory(f, { shorts(40961, { 1 }) });
                e.push_back(longs(34665, { uint32_t(exif.at) }, ifd));
            }
            const Directory dir = write_directory(f, e);
            f.patch32(link, uint32_t(dir.at));
            link = dir.next;
        }
        f.close();
        return 0;
    });
    return true;
}

} // namespace texkit::detail
