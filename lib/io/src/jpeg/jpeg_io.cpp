#include "jpeg/jpeg_io.h"

#include <csetjmp>
#include <cstdio>

#include <jpeglib.h>

#include "texkit/core/error.h"

namespace texkit::detail {

namespace {

// libjpeg's errors longjmp back to the setjmp of the function that called
// it, past no C++ destructor; its warnings (corrupt data, a file that ends
// early, which libjpeg would fill with grey) are errors here too.
struct JpegState {
    jpeg_decompress_struct cinfo {};
    jpeg_error_mgr err {};
    std::jmp_buf jump {};
    char error[JMSG_LENGTH_MAX] = {};
    bool warned                 = false;
    bool created                = false;
    std::FILE* file             = nullptr;

    JpegState()                            = default;
    JpegState(const JpegState&)            = delete;
    JpegState& operator=(const JpegState&) = delete;
    ~JpegState()
    {
        if (created)
            jpeg_destroy_decompress(&cinfo);
        if (file)
            std::fclose(file);
    }
};

JpegState* state_of(j_common_ptr c)
{
    return reinterpret_cast<JpegState*>(reinterpret_cast<char*>(c->err)
                                        - offsetof(JpegState, err));
}

extern "C" void jpeg_failed(j_common_ptr c)
{
    JpegState* s = state_of(c);
    (*c->err->format_message)(c, s->error);
    std::longjmp(s->jump, 1);
}

extern "C" void jpeg_message(j_common_ptr c, int level)
{
    if (level >= 0) // trace messages
        return;
    JpegState* s = state_of(c);
    if (!s->warned)
        (*c->err->format_message)(c, s->error);
    s->warned = true;
}

bool read_header(JpegState* s, const std::vector<unsigned char>* memory)
{
    if (setjmp(s->jump))
        return false;
    s->cinfo.err        = jpeg_std_error(&s->err);
    s->err.error_exit   = jpeg_failed;
    s->err.emit_message = jpeg_message;
    jpeg_create_decompress(&s->cinfo);
    s->created = true;
    if (memory)
        jpeg_mem_src(&s->cinfo, memory->data(), static_cast<unsigned long>(memory->size()));
    else
        jpeg_stdio_src(&s->cinfo, s->file);
    jpeg_read_header(&s->cinfo, TRUE);
    return !s->warned;
}

bool start(JpegState* s)
{
    if (setjmp(s->jump))
        return false;
    s->cinfo.out_color_space = s->cinfo.num_components == 1 ? JCS_GRAYSCALE : JCS_RGB;
    jpeg_start_decompress(&s->cinfo);
    return !s->warned;
}

bool read_rows(JpegState* s, unsigned char* bytes, std::size_t row_bytes)
{
    if (setjmp(s->jump))
        return false;
    while (s->cinfo.output_scanline < s->cinfo.output_height) {
        JSAMPROW row = bytes + row_bytes * s->cinfo.output_scanline;
        jpeg_read_scanlines(&s->cinfo, &row, 1);
    }
    jpeg_finish_decompress(&s->cinfo);
    return !s->warned;
}

class JpegReader : public codec::Reader {
public:
    JpegReader(const std::string& path, std::unique_ptr<JpegState> s)
        : path_(path), s_(std::move(s))
    {
        const int channels = s_->cinfo.num_components;
        h_.width           = int(s_->cinfo.image_width);
        h_.height          = int(s_->cinfo.image_height);
        h_.channels        = channels;
        h_.format          = DataFormat::uint8;
        h_.channel_names   = default_channel_names(channels); // Y, or R,G,B
        h_.colorspace      = "sRGB";
        h_.format_name     = "jpeg";
    }
    const codec::Header& header() const override { return h_; }

    // The caller has checked the size against the limits.
    void read(float* dst) override
    {
        if (!start(s_.get()))
            throw Error(path_, std::string("not a readable JPEG: ") + s_->error);
        const std::size_t row_bytes = std::size_t(h_.width) * std::size_t(h_.channels);
        std::vector<unsigned char> bytes(row_bytes * std::size_t(h_.height));
        if (!read_rows(s_.get(), bytes.data(), row_bytes))
            throw Error(path_, std::string("not a readable JPEG: ") + s_->error);
        for (std::size_t i = 0; i < bytes.size(); ++i)
            dst[i] = float(bytes[i]) * (1.0f / 255.0f);
    }

private:
    std::string path_;
    std::unique_ptr<JpegState> s_;
    codec::Header h_;
};

} // namespace

std::unique_ptr<codec::Reader> open_jpeg(const std::string& path,
                                         const std::vector<unsigned char>* memory)
{
    auto s = std::make_unique<JpegState>();
    if (!memory && !(s->file = std::fopen(path.c_str(), "rb")))
        throw Error(path, "cannot open it");
    if (!read_header(s.get(), memory))
        throw Error(path, std::string("not a readable JPEG: ") + s->error);
    const J_COLOR_SPACE cs = s->cinfo.jpeg_color_space;
    const bool plain       = (s->cinfo.num_components == 1 && cs == JCS_GRAYSCALE)
                       || (s->cinfo.num_components == 3 && (cs == JCS_YCbCr || cs == JCS_RGB));
    if (!plain || s->cinfo.data_precision != 8)
        return nullptr; // OIIO's conversion
    return std::make_unique<JpegReader>(path, std::move(s));
}

} // namespace texkit::detail
