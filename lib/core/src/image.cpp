#include "texkit/core/image.h"

#include <algorithm>

#include "texkit/core/error.h"
#include "texkit/core/parallel.h"

namespace texkit {

bool is_integer(DataFormat f)
{
    return f == DataFormat::uint8 || f == DataFormat::uint16 || f == DataFormat::uint32
           || f == DataFormat::int8 || f == DataFormat::int16;
}

std::vector<std::string> default_channel_names(int channels)
{
    static const char* rgba[] = { "R", "G", "B", "A" };
    std::vector<std::string> names;
    if (channels == 1)
        return { "Y" };
    if (channels == 2)
        return { "Y", "A" };
    for (int c = 0; c < channels; ++c)
        names.push_back(c < 4 ? rgba[c] : "c" + std::to_string(c));
    return names;
}

Image::Image(int w, int h, int c)
    : width(w), height(h), channels(c),
      pixels(std::size_t(w) * std::size_t(h) * std::size_t(c), 0.0f),
      channel_names(default_channel_names(c)), alpha_channel(c == 2   ? 1
                                                             : c == 4 ? 3
                                                                      : -1)
{}

Image image_for_writing(int width, int height, int channels)
{
    Image img;
    img.width         = width;
    img.height        = height;
    img.channels      = channels;
    img.channel_names = default_channel_names(channels);
    img.alpha_channel = channels == 2 ? 1 : channels == 4 ? 3 : -1;
    img.pixels.resize(img.value_count());
    return img;
}

Image like_for_writing(const Image& proto, int width, int height)
{
    Image img;
    img.width             = width;
    img.height            = height;
    img.channels          = proto.channels;
    img.channel_names     = proto.channel_names;
    img.alpha_channel     = proto.alpha_channel;
    img.colorspace        = proto.colorspace;
    img.source_colorspace = proto.source_colorspace;
    img.source_format     = proto.source_format;
    img.metadata          = proto.metadata;
    img.source_attributes = proto.source_attributes;
    img.pixels.resize(img.value_count());
    return img;
}

Image like(const Image& proto, int width, int height)
{
    Image img             = like_for_writing(proto, width, height);
    float* p              = img.pixels.data();
    const std::size_t row = std::size_t(width) * proto.channels;
    parallel_for(
        0, height, [&](int64_t y0, int64_t y1) { std::fill(p + y0 * row, p + y1 * row, 0.0f); },
        16);
    return img;
}

} // namespace texkit
