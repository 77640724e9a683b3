#include "texkit/io/color.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <memory>
#include <mutex>
#include <vector>

#include "texkit/core/error.h"
#include "texkit/core/parallel.h"

#include "oiio/plugin.h"

namespace texkit {

namespace {

std::string g_config_path;

// Names files and configs use for the two built-in encodings.
bool is_linear_name(const std::string& n)
{
    return n == "linear" || n == "Linear" || n == "scene_linear" || n == "lin_srgb"
           || n == "lin_rec709" || n == "Utility - Linear - sRGB"
           || n == "Linear Rec.709 (sRGB)";
}
bool is_srgb_name(const std::string& n)
{
    return n == "sRGB" || n == "srgb" || n == "srgb_texture" || n == "sRGB - Texture"
           || n == "Utility - sRGB - Texture" || n == "sRGB Encoded Rec.709 (sRGB)";
}
std::string canonical(const std::string& n)
{
    if (is_linear_name(n))
        return "linear";
    if (is_srgb_name(n))
        return "sRGB";
    return n;
}

// Applies fn to every colour (non-alpha) value.
template <class Fn> void for_colour_values(Image& img, Fn fn)
{
    int nc    = img.channels;
    int alpha = img.alpha_channel;
    parallel_for(
        0, img.height,
        [&](int64_t y0, int64_t y1) {
            for (int64_t y = y0; y < y1; ++y) {
                float* p = img.row(int(y));
                for (int x = 0; x < img.width; ++x, p += nc)
                    for (int c = 0; c < nc; ++c)
                        if (c != alpha)
                            p[c] = fn(p[c]);
            }
        },
        16);
}

// sRGB -> linear through a table when the values are exact 8/16-bit codes.
void decode_srgb(Image& img)
{
    int levels = img.source_format == DataFormat::uint8    ? 256
                 : img.source_format == DataFormat::uint16 ? 65536
                                                           : 0;
    if (levels == 0) {
        for_colour_values(img, srgb_to_linear);
        return;
    }
    std::vector<float> lut(levels);
    float maxcode = float(levels - 1);
    for (int i = 0; i < levels; ++i)
        lut[i] = srgb_to_linear(float(i) / maxcode);
    for_colour_values(img, [&](float v) {
        float code = std::nearbyint(v * maxcode);
        if (code >= 0.0f && code <= maxcode && code == v * maxcode)
            return lut[int(code)];
        return srgb_to_linear(v);
    });
}

} // namespace

void set_color_config(const std::string& path)
{
    g_config_path = path;
}

float srgb_to_linear(float v)
{
    if (!(v > 0.04045f))
        return v / 12.92f;
    return float(std::pow((double(v) + 0.055) / 1.055, 2.4));
}

float linear_to_srgb(float v)
{
    if (!(v > 0.0031308f))
        return v * 12.92f;
    return float(1.055 * std::pow(double(v), 1.0 / 2.4) - 0.055);
}

bool known_colorspace(const std::string& name)
{
    std::string c = canonical(name);
    if (c == "linear" || c == "sRGB" || c == "data")
        return true;
    if (is_data_colorspace(c))
        return true;
    return plugin::oiio("colour space " + c).has_colorspace(g_config_path, c);
}

bool same_colorspace(const std::string& a, const std::string& b)
{
    return canonical(a) == canonical(b);
}

namespace {

// Colour divided (`divide`) or multiplied by alpha where alpha is not 0.
void scale_by_alpha(Image& img, bool divide)
{
    const std::size_t nc = std::size_t(img.channels), a = std::size_t(img.alpha_channel);
    for (std::size_t i = 0; i < img.pixel_count(); ++i) {
        float* p          = &img.pixels[i * nc];
        const float alpha = p[a];
        if (alpha == 0.0f)
            continue;
        for (std::size_t c = 0; c < nc; ++c)
            if (c != a)
                p[c] = divide ? p[c] / alpha : p[c] * alpha;
    }
}

} // namespace

void convert_colorspace(Image& img, const std::string& to_name, bool premultiplied)
{
    std::string from = canonical(img.colorspace);
    std::string to   = canonical(to_name);
    if (from == to || from == "data" || to == "data" || to.empty())
        return;
    if (premultiplied && img.alpha_channel >= 0) {
        scale_by_alpha(img, true);
        convert_colorspace(img, to, false);
        scale_by_alpha(img, false);
        return;
    }
    if (from == "sRGB" && to == "linear") {
        decode_srgb(img);
    } else if (from == "linear" && to == "sRGB") {
        for_colour_values(img, linear_to_srgb);
    } else if (img.channels >= 3 && !(img.alpha_channel >= 0 && img.alpha_channel < 3)) {
        plugin::oiio("colour space " + from)
            .convert(g_config_path, from, to, img.pixels.data(), img.width, img.height,
                     img.channels, 3);
    } else {
        // Grey (with or without alpha): OCIO transforms take RGB, so each
        // row goes through as grey RGB and comes back as its luminance
        // (Rec. 709 weights; equal channels for a per-channel transform).
        const int nc = img.channels;
        auto& oiio   = plugin::oiio("colour space " + from);
        std::vector<float> rgb(std::size_t(img.width) * 3);
        for (int y = 0; y < img.height; ++y) {
            float* row = img.row(y);
            for (int x = 0; x < img.width; ++x)
                std::fill_n(&rgb[std::size_t(x) * 3], 3, row[std::size_t(x) * nc]);
            oiio.convert(g_config_path, from, to, rgb.data(), img.width, 1, 3, 3);
            for (int x = 0; x < img.width; ++x) {
                const float* c           = &rgb[std::size_t(x) * 3];
                row[std::size_t(x) * nc] = 0.2126f * c[0] + 0.7152f * c[1] + 0.0722f * c[2];
            }
        }
    }
    img.colorspace = to;
}

bool is_data_colorspace(const std::string& name)
{
    std::string n;
    for (char c : name)
        n += char(std::tolower(static_cast<unsigned char>(c)));
    if (n == "data" || n == "raw" || n == "non-color" || n == "noncolor" || n == "non_color"
        || n == "utility - raw")
        return true;
    if (canonical(name) == "linear" || canonical(name) == "sRGB" || name.empty())
        return false;
    return plugin::oiio("colour space " + name).is_data_colorspace(g_config_path, name);
}

std::size_t fix_nonfinite(Image& img, FixNan policy, const std::string& file, int first_row)
{
    // Count first (in a fixed order, so the "first at" position is stable).
    std::size_t bad   = 0;
    std::size_t first = 0;
    for (std::size_t i = 0; i < img.pixels.size(); ++i)
        if (!std::isfinite(img.pixels[i])) {
            if (bad == 0)
                first = i;
            ++bad;
        }
    if (bad == 0)
        return 0;
    int nc = img.channels;
    if (policy == FixNan::error) {
        std::size_t px = first / nc;
        throw Error(file, std::to_string(bad) + " NaN/Inf value" + (bad == 1 ? "" : "s")
                              + " in rows " + std::to_string(first_row) + "-"
                              + std::to_string(first_row + img.height - 1)
                              + ", the first at pixel (" + std::to_string(px % img.width) + ", "
                              + std::to_string(first_row + px / img.width) + ") channel "
                              + std::to_string(first % nc) + "; use " + option("fixnan")
                              + " black or " + option("fixnan") + " box3 to repair");
    }
    if (policy == FixNan::black) {
        for (float& v : img.pixels)
            if (!std::isfinite(v))
                v = 0.0f;
        return bad;
    }
    // box3: the mean of the finite values of the 3x3 block in the original.
    const PixelVector orig = img.pixels;
    for (std::size_t i = 0; i < orig.size(); ++i) {
        if (std::isfinite(orig[i]))
            continue;
        std::size_t px = i / nc;
        int c = int(i % nc), x = int(px % img.width), y = int(px / img.width);
        double sum = 0.0;
        int n      = 0;
        for (int dy = -1; dy <= 1; ++dy)
            for (int dx = -1; dx <= 1; ++dx) {
                int xx = x + dx, yy = y + dy;
                if (xx < 0 || yy < 0 || xx >= img.width || yy >= img.height)
                    continue;
                float v = orig[(std::size_t(yy) * img.width + xx) * nc + c];
                if (std::isfinite(v)) {
                    sum += v;
                    ++n;
                }
            }
        img.pixels[i] = n ? float(sum / n) : 0.0f;
    }
    return bad;
}

} // namespace texkit
