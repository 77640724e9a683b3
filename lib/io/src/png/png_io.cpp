#include "png/png_io.h"

#include <csetjmp>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include <png.h>

#include "texkit/core/error.h"

namespace texkit::detail {

namespace {

// Everything libpng touches is plain data: its errors longjmp back to the
// setjmp in the function that called it, past no C++ destructor (this one
// runs when the reader goes, also when its constructor throws).
struct PngState {
    png_structp png           = nullptr;
    png_infop info            = nullptr;
    std::FILE* file           = nullptr;
    const unsigned char* data = nullptr; // the file in memory, or null
    std::size_t size = 0, pos = 0;
    char error[256] = {};

    PngState()                           = default;
    PngState(const PngState&)            = delete;
    PngState& operator=(const PngState&) = delete;
    ~PngState()
    {
        if (png)
            png_destroy_read_struct(&png, info ? &info : nullptr, nullptr);
        if (file)
            std::fclose(file);
    }
};

extern "C" void png_failed(png_structp png, png_const_charp message)
{
    auto* s = static_cast<PngState*>(png_get_error_ptr(png));
    std::snprintf(s->error, sizeof s->error, "%s", message ? message : "unknown error");
    std::longjmp(png_jmpbuf(png), 1);
}

extern "C" void png_warned(png_structp, png_const_charp) {}

extern "C" void png_read_bytes(png_structp png, png_bytep out, png_size_t n)
{
    auto* s         = static_cast<PngState*>(png_get_io_ptr(png));
    std::size_t got = 0;
    if (s->data) {
        got = std::min(n, s->size - s->pos);
        std::memcpy(out, s->data + s->pos, got);
        s->pos += got;
    } else {
        got = std::fread(out, 1, n, s->file);
    }
    if (got != n)
        png_error(png, "the file ends early (truncated)");
}

// Every chunk's length against the bytes that follow it, before libpng
// sees the file: libpng allocates a chunk's claimed length before reading
// it (a 44-byte file claiming a 2 GB text chunk took 2 GB), whatever
// png_set_chunk_malloc_max says. False with `why` set if one lies.
bool chunks_fit(PngState* s, uint64_t file_size, std::string& why)
{
    uint64_t pos = 8; // after the signature
    unsigned char head[8];
    auto read_at = [&](uint64_t at, unsigned char* out, std::size_t n) {
        if (s->data) {
            if (at + n > s->size)
                return false;
            std::memcpy(out, s->data + at, n);
            return true;
        }
        return std::fseek(s->file, long(at), SEEK_SET) == 0
               && std::fread(out, 1, n, s->file) == n;
    };
    while (pos + 8 <= file_size && read_at(pos, head, 8)) {
        uint64_t length = uint64_t(head[0]) << 24 | uint64_t(head[1]) << 16
                          | uint64_t(head[2]) << 8 | head[3];
        std::string type(reinterpret_cast<char*>(head + 4), 4);
        if (pos + 12 + length > file_size) {
            why = "chunk " + type + " claims " + std::to_string(length)
                  + " bytes, more than the file has left";
            return false;
        }
        if (type == "IEND")
            break;
        pos += 12 + length;
    }
    if (s->file)
        std::rewind(s->file);
    return true;
}

// png_read_info with the transformations texkit wants: palettes and small
// grey depths expanded to 8 bits, tRNS to an alpha channel, interlacing
// undone. False with s->error set on failure.
bool read_header(PngState* s)
{
    if (setjmp(png_jmpbuf(s->png)))
        return false;
    png_set_read_fn(s->png, s, png_read_bytes);
    png_set_user_limits(s->png, 0x7fffffff, 0x7fffffff); // texkit's own limits apply
    png_set_chunk_malloc_max(s->png, 64u << 20);
    png_read_info(s->png, s->info);
    png_set_expand(s->png);
    png_set_interlace_handling(s->png);
    png_read_update_info(s->png, s->info);
    return true;
}

bool read_rows(PngState* s, png_bytep* rows)
{
    if (setjmp(png_jmpbuf(s->png)))
        return false;
    png_read_image(s->png, rows);
    png_read_end(s->png, nullptr);
    return true;
}

class PngReader : public codec::Reader {
public:
    PngReader(const std::string& path, const std::vector<unsigned char>* memory) : path_(path)
    {
        if (memory) {
            s_.data = memory->data();
            s_.size = memory->size();
        } else if (!(s_.file = std::fopen(path.c_str(), "rb"))) {
            throw Error(path, "cannot open it");
        }
        uint64_t file_size = s_.size;
        if (s_.file && std::fseek(s_.file, 0, SEEK_END) == 0) {
            file_size = uint64_t(std::ftell(s_.file));
            std::rewind(s_.file);
        }
        std::string why;
        if (!chunks_fit(&s_, file_size, why))
            throw Error(path, "not a readable PNG: " + why);
        s_.png = png_create_read_struct(PNG_LIBPNG_VER_STRING, &s_, png_failed, png_warned);
        if (s_.png)
            s_.info = png_create_info_struct(s_.png);
        if (!s_.png || !s_.info)
            throw Error(path, "out of memory starting libpng");
        if (!read_header(&s_))
            throw Error(path, std::string("not a readable PNG: ") + s_.error);
        png_uint_32 w = png_get_image_width(s_.png, s_.info);
        png_uint_32 h = png_get_image_height(s_.png, s_.info);
        int depth     = png_get_bit_depth(s_.png, s_.info);
        int channels  = png_get_channels(s_.png, s_.info);
        if (w > 0x7fffffffu || h > 0x7fffffffu || channels < 1 || channels > 4)
            throw Error(path, "not a readable PNG: unsupported size or channels");
        h_.width                       = int(w);
        h_.height                      = int(h);
        h_.channels                    = channels;
        h_.format                      = depth == 16 ? DataFormat::uint16 : DataFormat::uint8;
        static const char* names[4][4] = {
            { "Y" }, { "Y", "A" }, { "R", "G", "B" }, { "R", "G", "B", "A" }
        };
        for (int c = 0; c < channels; ++c)
            h_.channel_names.push_back(names[channels - 1][c]);
        h_.alpha_channel      = channels == 2 ? 1 : channels == 4 ? 3 : -1;
        png_fixed_point gamma = 0;
        if (png_get_valid(s_.png, s_.info, PNG_INFO_sRGB))
            h_.colorspace = "sRGB";
        else if (png_get_gAMA_fixed(s_.png, s_.info, &gamma) && gamma == PNG_FP_1)
            h_.colorspace = "linear";
        h_.format_name = "png";
    }
    ~PngReader() override = default; // s_ frees libpng's structs and the file
    const codec::Header& header() const override { return h_; }

    // The caller has checked the size against the limits.
    void read(float* dst) override
    {
        const std::size_t row_bytes = png_get_rowbytes(s_.png, s_.info);
        const std::size_t values    = std::size_t(h_.width) * h_.channels;
        std::vector<unsigned char> bytes(row_bytes * h_.height);
        std::vector<png_bytep> rows(h_.height);
        for (int y = 0; y < h_.height; ++y)
            rows[y] = bytes.data() + row_bytes * y;
        if (!read_rows(&s_, rows.data()))
            throw Error(path_, std::string("not a readable PNG: ") + s_.error);
        const bool wide   = h_.format == DataFormat::uint16;
        const float scale = wide ? 1.0f / 65535.0f : 1.0f / 255.0f;
        for (int y = 0; y < h_.height; ++y) {
            const unsigned char* in = rows[y];
            float* out              = dst + values * y;
            if (wide)
                for (std::size_t i = 0; i < values; ++i)
                    out[i] = float(in[2 * i] << 8 | in[2 * i + 1]) * scale;
            else
                for (std::size_t i = 0; i < values; ++i)
                    out[i] = float(in[i]) * scale;
        }
    }

private:
    std::string path_;
    PngState s_;
    codec::Header h_;
};

} // namespace

std::unique_ptr<codec::Reader> open_png(const std::string& path,
                                        const std::vector<unsigned char>* memory)
{
    return std::make_unique<PngReader>(path, memory);
}

} // namespace texkit::detail
