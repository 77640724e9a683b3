#include "tiff/tiff_read.h"

#include <algorithm>
#include <cstdarg>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <memory>

#include <tiffio.h>

#include "texkit/algo/gpu/gpu_format.h"
#include "texkit/core/error.h"
#include "texkit/core/parallel.h"

namespace texkit::detail {

namespace {

// libtiff's messages for one file: its first error kept (a damaged file
// repeats itself), warnings (unknown tags, ...) dropped, nothing printed.
struct Messages {
    std::string error;
};

extern "C" int tiff_error(TIFF*, void* user, const char*, const char* fmt, va_list ap)
{
    auto* m = static_cast<Messages*>(user);
    if (m->error.empty()) {
        char text[512];
        std::vsnprintf(text, sizeof text, fmt, ap);
        m->error = text;
    }
    return 1;
}

extern "C" int tiff_warning(TIFF*, void*, const char*, const char*, va_list)
{
    return 1;
}

// A whole file in memory (standard input) as libtiff's client procedures.
struct Memory {
    const std::vector<unsigned char>* bytes;
    uint64_t pos = 0;
};

extern "C" tmsize_t memory_read(thandle_t h, void* buf, tmsize_t n)
{
    auto* m          = static_cast<Memory*>(h);
    const uint64_t s = m->bytes->size();
    if (n <= 0 || m->pos >= s)
        return 0;
    const uint64_t k = std::min<uint64_t>(uint64_t(n), s - m->pos);
    std::memcpy(buf, m->bytes->data() + m->pos, std::size_t(k));
    m->pos += k;
    return tmsize_t(k);
}
extern "C" tmsize_t memory_write(thandle_t, void*, tmsize_t)
{
    return -1;
}
extern "C" toff_t memory_seek(thandle_t h, toff_t off, int whence)
{
    auto* m            = static_cast<Memory*>(h);
    const int64_t base = whence == SEEK_CUR   ? int64_t(m->pos)
                         : whence == SEEK_END ? int64_t(m->bytes->size())
                                              : 0;
    const int64_t to   = base + int64_t(off);
    if (to < 0)
        return toff_t(-1);
    m->pos = uint64_t(to);
    return toff_t(m->pos);
}
extern "C" int memory_close(thandle_t)
{
    return 0;
}
extern "C" toff_t memory_size(thandle_t h)
{
    return toff_t(static_cast<Memory*>(h)->bytes->size());
}
extern "C" int memory_map(thandle_t h, void** base, toff_t* size)
{
    auto* m = static_cast<Memory*>(h);
    *base   = const_cast<unsigned char*>(m->bytes->data());
    *size   = toff_t(m->bytes->size());
    return 1;
}
extern "C" void memory_unmap(thandle_t, void*, toff_t) {}

struct Options {
    TIFFOpenOptions* o = TIFFOpenOptionsAlloc();
    ~Options() { TIFFOpenOptionsFree(o); }
    Options(const Options&)            = delete;
    Options& operator=(const Options&) = delete;
    Options()                          = default;
};

// One libtiff handle on the file with its own messages: a handle is not
// shared between threads, so each decoding thread opens its own.
struct Handle {
    Messages messages;
    Memory memory {};
    TIFF* tif = nullptr;

    Handle(const std::string& path, const std::vector<unsigned char>* bytes,
           const Limits& limits)
    {
        Options opts;
        // libtiff sizes its strip and tile buffers from the file's claims.
        TIFFOpenOptionsSetMaxSingleMemAlloc(opts.o,
                                            tmsize_t(std::min<uint64_t>(limits.max_memory,
                                                                        uint64_t(INT64_MAX))));
        TIFFOpenOptionsSetErrorHandlerExtR(opts.o, tiff_error, &messages);
        TIFFOpenOptionsSetWarningHandlerExtR(opts.o, tiff_warning, &messages);
        if (bytes) {
            memory.bytes = bytes;
            tif =
                TIFFClientOpenExt("stdin", "r", &memory, memory_read, memory_write, memory_seek,
                                  memory_close, memory_size, memory_map, memory_unmap, opts.o);
        } else {
            tif = TIFFOpenExt(path.c_str(), "r", opts.o);
        }
        if (!tif)
            throw Error(path,
                        "not a readable TIFF: "
                            + (messages.error.empty() ? std::string("libtiff cannot open it")
                                                      : messages.error));
    }
    ~Handle()
    {
        if (tif)
            TIFFClose(tif);
    }
    Handle(const Handle&)            = delete;
    Handle& operator=(const Handle&) = delete;
};

class TiffReader : public codec::Reader {
public:
    TiffReader(const std::string& path, const std::vector<unsigned char>* memory,
               const Limits& limits)
        : path_(path), memory_(memory), limits_(limits),
          main_(std::make_unique<Handle>(path, memory, limits)), tif_(main_->tif),
          messages_(main_->messages)
    {}

    // False when OIIO's reader should take the file.
    bool covered()
    {
        uint32_t w = 0, h = 0, depth = 1;
        uint16_t spp = 1, bits = 1, sample_format = SAMPLEFORMAT_UINT, photometric = 0;
        uint16_t planar = PLANARCONFIG_CONTIG, compression = COMPRESSION_NONE;
        uint16_t nextra = 0, *extra = nullptr;
        if (!TIFFGetField(tif_, TIFFTAG_IMAGEWIDTH, &w)
            || !TIFFGetField(tif_, TIFFTAG_IMAGELENGTH, &h)
            || !TIFFGetField(tif_, TIFFTAG_PHOTOMETRIC, &photometric))
            return false;
        TIFFGetFieldDefaulted(tif_, TIFFTAG_SAMPLESPERPIXEL, &spp);
        TIFFGetFieldDefaulted(tif_, TIFFTAG_BITSPERSAMPLE, &bits);
        TIFFGetFieldDefaulted(tif_, TIFFTAG_SAMPLEFORMAT, &sample_format);
        TIFFGetFieldDefaulted(tif_, TIFFTAG_PLANARCONFIG, &planar);
        TIFFGetFieldDefaulted(tif_, TIFFTAG_COMPRESSION, &compression);
        TIFFGetFieldDefaulted(tif_, TIFFTAG_EXTRASAMPLES, &nextra, &extra);
        TIFFGetField(tif_, TIFFTAG_IMAGEDEPTH, &depth);
        if (photometric != PHOTOMETRIC_MINISBLACK && photometric != PHOTOMETRIC_RGB)
            return false;
        const int base = photometric == PHOTOMETRIC_RGB ? 3 : 1;
        const bool alpha =
            spp == base + 1 && nextra == 1 && extra
            && (extra[0] == EXTRASAMPLE_ASSOCALPHA || extra[0] == EXTRASAMPLE_UNASSALPHA);
        if ((spp != base || nextra != 0) && !alpha)
            return false;
        if (planar != PLANARCONFIG_CONTIG && spp > 1)
            return false;
        if (sample_format == SAMPLEFORMAT_UINT && (bits == 8 || bits == 16))
            h_.format = bits == 8 ? DataFormat::uint8 : DataFormat::uint16;
        else if (sample_format == SAMPLEFORMAT_IEEEFP && (bits == 16 || bits == 32))
            h_.format = bits == 16 ? DataFormat::half : DataFormat::float32;
        else
            return false;
        if (depth != 1 || w == 0 || h == 0 || w > uint32_t(INT32_MAX)
            || h > uint32_t(INT32_MAX))
            return false;
        if (compression == COMPRESSION_OJPEG || !TIFFIsCODECConfigured(compression))
            return false;
        char* texture_format = nullptr;
        if (TIFFGetField(tif_, TIFFTAG_PIXAR_TEXTUREFORMAT, &texture_format) && texture_format
            && std::strcmp(texture_format, "Shadow") == 0)
            return false; // OIIO names a shadow map's channels z

        h_.width         = int(w);
        h_.height        = int(h);
        h_.channels      = spp;
        bytes_           = bits / 8;
        h_.format_name   = "tiff";
        h_.channel_names = base == 1 ? std::vector<std::string> { "Y" }
                                     : std::vector<std::string> { "R", "G", "B" };
        if (alpha) {
            h_.channel_names.push_back("A");
            h_.alpha_channel = base;
            if (extra[0] == EXTRASAMPLE_ASSOCALPHA)
                h_.attributes["texkit:alpha"] = "premultiplied";
        }
        char* wrap = nullptr;
        if (TIFFGetField(tif_, TIFFTAG_PIXAR_WRAPMODES, &wrap) && wrap)
            h_.attributes["wrapmodes"] = wrap;
        // OIIO's rule: an EXIF ColorSpace other than 0xffff (uncalibrated)
        // is sRGB.
        toff_t exif = 0;
        if (TIFFGetField(tif_, TIFFTAG_EXIFIFD, &exif) && TIFFReadEXIFDirectory(tif_, exif)) {
            uint16_t cs = 0;
            if (TIFFGetField(tif_, EXIFTAG_COLORSPACE, &cs) && cs != 0xffff)
                h_.colorspace = "sRGB";
            if (!TIFFSetDirectory(tif_, 0))
                throw Error(path_, "not a readable TIFF: " + message("its first directory"));
        }
        messages_.error.clear(); // a damaged EXIF directory is no reason to fail
        return true;
    }

    const codec::Header& header() const override { return h_; }

    // The caller has checked the size against the limits. Rows of tiles
    // (or strips) are decoded on texkit's threads, each with its own
    // handle; the first damaged one (in file order) is the error.
    void read(float* dst) override
    {
        const std::size_t pixel = std::size_t(h_.channels) * std::size_t(bytes_);
        const std::size_t width = std::size_t(h_.width);
        const bool tiled        = TIFFIsTiled(tif_);
        uint32_t tw = uint32_t(h_.width), th = uint32_t(h_.height);
        if (tiled) {
            TIFFGetField(tif_, TIFFTAG_TILEWIDTH, &tw);
            TIFFGetField(tif_, TIFFTAG_TILELENGTH, &th);
            const uint64_t tile = TIFFTileSize64(tif_);
            if (tw == 0 || th == 0 || tile != uint64_t(tw) * th * pixel
                || tile > limits_.max_memory)
                throw Error(path_, "not a readable TIFF: tiles of " + std::to_string(tw) + "x"
                                       + std::to_string(th) + " texels");
        } else {
            TIFFGetFieldDefaulted(tif_, TIFFTAG_ROWSPERSTRIP, &th);
            th = std::clamp<uint32_t>(th, 1, uint32_t(h_.height));
            if (TIFFScanlineSize64(tif_) != width * pixel
                || uint64_t(th) * width * pixel > limits_.max_memory)
                throw Error(path_,
                            "not a readable TIFF: strips of " + std::to_string(th) + " rows");
        }
        const int64_t bands = (int64_t(h_.height) + th - 1) / th;
        std::vector<std::string> failed(static_cast<std::size_t>(bands));
        parallel_for(
            0, bands,
            [&](int64_t b, int64_t e) {
                Handle own(path_, memory_, limits_);
                std::vector<unsigned char> buf(std::size_t(tw) * th * pixel);
                for (int64_t band = b; band < e; ++band) {
                    const uint32_t y0 = uint32_t(band) * th;
                    const uint32_t h  = std::min(th, uint32_t(h_.height) - y0);
                    bool ok           = true;
                    for (uint32_t x0 = 0; ok && x0 < uint32_t(h_.width); x0 += tw) {
                        const uint32_t w = std::min(tw, uint32_t(h_.width) - x0);
                        if (tiled) {
                            const tmsize_t want = tmsize_t(buf.size());
                            ok                  = TIFFReadEncodedTile(own.tif,
                                                                      TIFFComputeTile(own.tif, x0, y0, 0, 0),
                                                                      buf.data(), want)
                                 == want;
                        } else {
                            const tmsize_t want = tmsize_t(uint64_t(h) * width * pixel);
                            ok = TIFFReadEncodedStrip(own.tif, TIFFComputeStrip(own.tif, y0, 0),
                                                      buf.data(), want)
                                 == want;
                        }
                        ok = ok && own.messages.error.empty();
                        for (uint32_t y = 0; ok && y < h; ++y)
                            convert(buf.data() + std::size_t(y) * (tiled ? tw : width) * pixel,
                                    std::size_t(w),
                                    dst + ((y0 + y) * width + x0) * std::size_t(h_.channels));
                    }
                    if (!ok) {
                        failed[std::size_t(band)] = own.messages.error.empty()
                                                        ? std::string("the file ends early")
                                                        : own.messages.error;
                        return;
                    }
                }
            },
            std::max<int64_t>(1, (bands + threads() - 1) / threads()));
        for (const std::string& f : failed)
            if (!f.empty())
                throw Error(path_, "cannot read every texel: " + f);
    }

private:
    std::string message(const char* fallback) const
    {
        return messages_.error.empty() ? std::string(fallback) : messages_.error;
    }

    // `n` pixels of native-order samples (libtiff swaps a big-endian
    // file's) to floats, as OIIO converts them.
    void convert(const unsigned char* src, std::size_t n, float* out) const
    {
        const std::size_t count = n * std::size_t(h_.channels);
        switch (h_.format) {
        case DataFormat::uint8:
            for (std::size_t i = 0; i < count; ++i)
                out[i] = float(src[i]) * (1.0f / 255.0f);
            break;
        case DataFormat::uint16:
            for (std::size_t i = 0; i < count; ++i) {
                uint16_t v;
                std::memcpy(&v, src + 2 * i, 2);
                out[i] = float(v) * (1.0f / 65535.0f);
            }
            break;
        case DataFormat::half:
            for (std::size_t i = 0; i < count; ++i) {
                uint16_t v;
                std::memcpy(&v, src + 2 * i, 2);
                out[i] = half_to_float(v);
            }
            break;
        default: std::memcpy(out, src, count * 4); break;
        }
    }

    std::string path_;
    const std::vector<unsigned char>* memory_;
    Limits limits_;
    std::unique_ptr<Handle> main_; // the header's
    TIFF* tif_;
    Messages& messages_;
    int bytes_ = 1;
    codec::Header h_;
};

} // namespace

std::unique_ptr<codec::Reader> open_tiff(const std::string& path,
                                         const std::vector<unsigned char>* memory,
                                         const Limits& limits)
{
    auto r = std::make_unique<TiffReader>(path, memory, limits);
    if (!r->covered())
        return nullptr;
    return r;
}

} // namespace texkit::detail
