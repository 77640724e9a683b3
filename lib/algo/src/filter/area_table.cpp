#include "texkit/algo/filter/area_table.h"

#include <algorithm>
#include <cmath>

#include "texkit/core/error.h"
#include "texkit/core/limits.h"
#include "texkit/core/parallel.h"

namespace texkit::tf {

// ------------------------------------------------------------------ tables

void prefix_row(const float* in, int width, int C, double* out)
{
    for (int c = 0; c < C; ++c)
        out[c] = 0;
    for (int x = 0; x < width; ++x)
        for (int c = 0; c < C; ++c)
            out[(x + 1) * C + c] = out[x * C + c] + in[x * C + c];
}

namespace {

AreaTable zero_table(int width, int height, int channels)
{
    AreaTable t;
    t.width    = width;
    t.height   = height;
    t.channels = channels;
    t.sums.assign(std::size_t(width + 1) * (height + 1) * channels, 0.0);
    return t;
}

} // namespace

AreaTable area_table(const Image& img)
{
    AreaTable t = zero_table(img.width, img.height, img.channels);
    const int W = img.width + 1, C = img.channels;
    // Row prefix sums in parallel, then the columns, in a fixed order.
    parallel_for(
        0, img.height,
        [&](int64_t y0, int64_t y1) {
            for (int64_t y = y0; y < y1; ++y)
                prefix_row(img.row(int(y)), img.width, C, &t.sums[std::size_t(y + 1) * W * C]);
        },
        16);
    parallel_for(
        0, int64_t(W) * C,
        [&](int64_t i0, int64_t i1) {
            for (int y = 1; y <= img.height; ++y) {
                double* row         = &t.sums[std::size_t(y) * W * C];
                const double* above = row - std::size_t(W) * C;
                for (int64_t i = i0; i < i1; ++i)
                    row[i] += above[i];
            }
        },
        256);
    return t;
}

namespace {

// The table must sum this texture's values (not, say, sRGB codes of a
// texture filtered in linear light): box means on a 4 x 4 grid.
void check_table(const AreaTable& t, const Image& tex, const std::string& name)
{
    const int W = tex.width + 1, C = tex.channels;
    // The texture's own sums over the 4 x 4 boxes below, in double: box k
    // of an axis of n texels is [k n / 4, (k + 1) n / 4).
    auto boxes = [](int n) {
        std::vector<int> box(n);
        for (int k = 0; k < 4; ++k)
            for (int i = k * n / 4; i < (k + 1) * n / 4; ++i)
                box[i] = k;
        return box;
    };
    const std::vector<int> bxs = boxes(tex.width), bys = boxes(tex.height);
    std::vector<double> want(16 * std::size_t(C), 0.0);
    for (int y = 0; y < tex.height; ++y)
        for (int x = 0; x < tex.width; ++x)
            for (int c = 0; c < C; ++c)
                want[(bys[y] * 4 + bxs[x]) * C + c] += tex.at(x, y)[c];
    for (int by = 0; by < 4; ++by)
        for (int bx = 0; bx < 4; ++bx) {
            int x0 = bx * tex.width / 4, x1 = (bx + 1) * tex.width / 4;
            int y0 = by * tex.height / 4, y1 = (by + 1) * tex.height / 4;
            if (x1 <= x0 || y1 <= y0)
                continue;
            double area = double(x1 - x0) * (y1 - y0);
            for (int c = 0; c < C; ++c) {
                auto at = [&](int x, int y) {
                    return t.sums[(std::size_t(y) * W + x) * C + c];
                };
                double got  = (at(x1, y1) - at(x0, y1) - at(x1, y0) + at(x0, y0)) / area;
                double mean = want[(by * 4 + bx) * C + c] / area;
                if (!(std::fabs(mean - got) <= 1e-3 * std::max(1.0, std::fabs(mean))))
                    throw Error(name, "does not sum this texture's values (a box mean is "
                                          + std::to_string(got) + ", the texture's "
                                          + std::to_string(mean)
                                          + "); make it with mksat from this texture, and "
                                            "for an 8-bit or 16-bit texture give "
                                          + option("colorspace")
                                          + " linear (mksat sums the stored values)");
            }
        }
}

void check_table_size(int w, int h, int channels, const Image& tex, const std::string& name)
{
    if (w != tex.width || h != tex.height || channels < tex.channels)
        throw Error(name, "is a " + std::to_string(w) + "x" + std::to_string(h) + " table of "
                              + std::to_string(channels) + " channels; the texture is "
                              + std::to_string(tex.width) + "x" + std::to_string(tex.height)
                              + " with " + std::to_string(tex.channels) + " channels");
}

} // namespace

AreaTable area_table_from_sat(const Image& sat, const Image& tex, const std::string& name)
{
    check_table_size(sat.width, sat.height, sat.channels, tex, name);
    std::vector<float> offset(sat.channels, 0.0f);
    auto it = sat.metadata.floats.find("texkit:sat_offset");
    if (it != sat.metadata.floats.end())
        for (int c = 0; c < sat.channels && c < int(it->second.size()); ++c)
            offset[c] = it->second[c];
    AreaTable t = zero_table(tex.width, tex.height, tex.channels);
    const int W = tex.width + 1, C = tex.channels;
    for (int y = 0; y < tex.height; ++y) {
        const float* in = sat.row(y);
        double* out     = &t.sums[(std::size_t(y + 1) * W + 1) * C];
        for (int x = 0; x < tex.width; ++x)
            for (int c = 0; c < C; ++c)
                out[x * C + c] = double(in[x * sat.channels + c])
                                 + double(x + 1) * double(y + 1) * offset[c];
    }
    check_table(t, tex, name);
    return t;
}

AreaTable area_table_from_uint32(const std::vector<uint32_t>& table, int w, int h, int channels,
                                 double code_max, const Image& tex, const std::string& name)
{
    check_table_size(w, h, channels, tex, name);
    AreaTable t = zero_table(w, h, tex.channels);
    const int W = w + 1, C = tex.channels;
    auto S = [&](int x, int y, int c) -> uint32_t {
        return x < 0 || y < 0 ? 0u : table[(std::size_t(y) * w + x) * channels + c];
    };
    for (int y = 0; y < h; ++y) {
        double* row         = &t.sums[std::size_t(y + 1) * W * C];
        const double* above = row - std::size_t(W) * C;
        for (int c = 0; c < C; ++c) {
            double run = 0;
            for (int x = 0; x < w; ++x) {
                // Wrap-around arithmetic: the code comes out exact.
                uint32_t code =
                    S(x, y, c) - S(x - 1, y, c) - S(x, y - 1, c) + S(x - 1, y - 1, c);
                run += code / code_max;
                row[(x + 1) * C + c] = above[(x + 1) * C + c] + run;
            }
        }
    }
    check_table(t, tex, name);
    return t;
}

} // namespace texkit::tf
