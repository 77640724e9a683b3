#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>

#include "texkit/algo/filter/texfilter.h"
#include "texkit/core/error.h"
#include "texkit/core/limits.h"
#include "texkit/core/parallel.h"

namespace texkit::tf {

// ------------------------------------------------------------------ render

long filter_footprint(const Texture& tex, const RenderOptions& o, Footprint f, float* v)
{
    const Image& b         = tex.base();
    const bool area_filter = o.filter == FilterKind::box || o.filter == FilterKind::sat
                             || o.filter == FilterKind::exact;
    f = bound_footprint(f, b.width, b.height, tex.wrap(), area_filter);
    switch (o.filter) {
    case FilterKind::point: return tex.point(f, v);
    case FilterKind::bilinear: return tex.bilinear(f, v);
    case FilterKind::box: return tex.box(f, v);
    case FilterKind::mip_nearest: return tex.mip_nearest(f, o.lod, v);
    case FilterKind::trilinear: return tex.trilinear(f, o.lod, v);
    case FilterKind::sat: return tex.sat(f, v);
    case FilterKind::aniso: return tex.aniso(f, o.max_aniso, v);
    case FilterKind::ewa: return tex.ewa(f, o.max_aniso, v);
    case FilterKind::exact: return tex.exact(f, v);
    }
    return 0;
}

Image render(const Texture& tex, const Warp& warp, int width, int height,
             const RenderOptions& o, RenderStats* stats)
{
    const Image& b = tex.base();
    const int C    = b.channels;
    if (C + 1 > max_channels) // room for the coverage alpha
        throw Error("", "filters at most " + std::to_string(max_channels - 1) + " channels");
    const bool add_alpha  = b.alpha_channel < 0;
    Image out             = image_for_writing(width, height, C + (add_alpha ? 1 : 0));
    out.colorspace        = b.colorspace;
    out.source_colorspace = b.source_colorspace;
    out.source_format     = b.source_format;
    out.channel_names     = b.channel_names;
    if (add_alpha)
        out.channel_names.push_back("A");
    out.alpha_channel = add_alpha ? C : b.alpha_channel;
    // Work in runs of 16 pixels taken in a scattered order, so that the few
    // costly pixels by a horizon are shared among the threads (each pixel is
    // computed alone: the output does not depend on the order).
    const int run = 16, runs_per_row = (width + run - 1) / run;
    const int64_t units = int64_t(runs_per_row) * height;
    int64_t stride      = 7919;
    while (std::gcd(stride, units) != 1)
        stride += 2;
    std::vector<uint64_t> unit_reads(units, 0);
    auto t0 = std::chrono::steady_clock::now();
    parallel_for(
        0, units,
        [&](int64_t k0, int64_t k1) {
            float v[max_channels];
            for (int64_t k = k0; k < k1; ++k) {
                int64_t u = k * stride % units;
                int y = int(u / runs_per_row), x0 = int(u % runs_per_row) * run;
                float* row     = out.row(y);
                uint64_t reads = 0;
                for (int x = x0; x < std::min(width, x0 + run); ++x) {
                    float* px   = row + std::size_t(x) * out.channels;
                    Footprint f = warp.footprint(x, y);
                    if (!(f.coverage > 0)) {
                        std::fill(px, px + out.channels, 0.0f);
                        continue;
                    }
                    reads += filter_footprint(tex, o, f, v);
                    float cov = float(f.coverage);
                    for (int c = 0; c < C; ++c)
                        px[c] = v[c] * cov;
                    if (add_alpha)
                        px[C] = cov;
                }
                unit_reads[u] = reads;
            }
        },
        1, o.progress);
    auto t1 = std::chrono::steady_clock::now();
    if (stats) {
        uint64_t total = 0;
        for (uint64_t r : unit_reads)
            total += r;
        stats->seconds         = std::chrono::duration<double>(t1 - t0).count();
        stats->reads_per_pixel = double(total) / (double(width) * height);
    }
    return out;
}

Difference difference(const Image& a, const Image& b)
{
    if (a.width != b.width || a.height != b.height || a.channels != b.channels)
        throw Error("", "images of different sizes cannot be compared");
    double sum = 0;
    long n     = 0;
    for (std::size_t p = 0; p < a.pixel_count(); ++p)
        for (int c = 0; c < a.channels; ++c) {
            if (c == a.alpha_channel)
                continue;
            double d = double(a.pixels[p * a.channels + c]) - b.pixels[p * b.channels + c];
            sum += d * d;
            ++n;
        }
    Difference r;
    double mse = n ? sum / n : 0;
    r.rmse     = std::sqrt(mse);
    r.psnr     = mse > 0 ? 10 * std::log10(1 / mse) : std::numeric_limits<double>::infinity();
    return r;
}

Image comparison_sheet(const Image& result, const Image& reference)
{
    const int w = result.width, h = result.height;
    Image sheet(3 * w, h, 3);
    sheet.colorspace        = result.colorspace;
    sheet.source_colorspace = result.source_colorspace;
    sheet.source_format     = result.source_format;
    std::vector<int> colour;
    for (int c = 0; c < result.channels && colour.size() < 3; ++c)
        if (c != result.alpha_channel)
            colour.push_back(c);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const float* r = result.at(x, y);
            const float* e = reference.at(x, y);
            double err     = 0;
            for (int c : colour)
                err += std::fabs(double(r[c]) - e[c]);
            err /= std::max<std::size_t>(colour.size(), 1);
            for (int k = 0; k < 3; ++k) {
                int c                 = colour[std::min<std::size_t>(k, colour.size() - 1)];
                sheet.at(x, y)[k]     = r[c];
                sheet.at(x + w, y)[k] = e[c];
            }
            // Heat: black -> red -> yellow -> white as the error goes 0 -> 1/4.
            double t = std::min(err * 4, 1.0) * 3;
            float* p = sheet.at(x + 2 * w, y);
            p[0]     = float(std::min(t, 1.0));
            p[1]     = float(std::min(std::max(t - 1, 0.0), 1.0));
            p[2]     = float(std::min(std::max(t - 2, 0.0), 1.0));
        }
    return sheet;
}

} // namespace texkit::tf
