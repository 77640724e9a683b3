#include "texkit/algo/mip/pyramid.h"

#include <algorithm>
#include <cmath>
#include <functional>

#include "texkit/core/error.h"
#include "texkit/core/math.h"
#include "texkit/core/parallel.h"

namespace texkit {

namespace {

double sinc(double x)
{
    if (std::abs(x) < 1e-12)
        return 1.0;
    double px = pi * x;
    return std::sin(px) / px;
}

// Modified Bessel function of the first kind, order 0 (power series).
double bessel_i0(double x)
{
    double sum = 1.0, term = 1.0, q = x * x / 4.0;
    for (int k = 1; k < 50; ++k) {
        term *= q / (double(k) * double(k));
        sum += term;
        if (term < sum * 1e-17)
            break;
    }
    return sum;
}

// Mitchell-Netravali family, |x| < 2.
double bc_cubic(double x, double B, double C)
{
    x = std::abs(x);
    if (x < 1.0)
        return ((12 - 9 * B - 6 * C) * x * x * x + (-18 + 12 * B + 6 * C) * x * x + (6 - 2 * B))
               / 6.0;
    if (x < 2.0)
        return ((-B - 6 * C) * x * x * x + (6 * B + 30 * C) * x * x + (-12 * B - 48 * C) * x
                + (8 * B + 24 * C))
               / 6.0;
    return 0.0;
}

struct FilterInfo {
    Filter filter;
    double radius;
};
const FilterInfo filters[] = {
    { Filter::box, 0.5 },    { Filter::triangle, 1.0 }, { Filter::lanczos3, 3.0 },
    { Filter::kaiser, 3.0 }, { Filter::mitchell, 2.0 }, { Filter::catmull_rom, 2.0 },
};

// One horizontal pass over a single row.
void filter_row(const float* in, float* out, const Resample1D& r, int nc, double* acc)
{
    for (int i = 0; i < r.out_size; ++i) {
        for (int c = 0; c < nc; ++c)
            acc[c] = 0.0;
        int o = r.offset[i];
        for (int k = 0; k < r.count[i]; ++k) {
            double w       = r.weight[o + k];
            const float* p = in + std::size_t(r.index[o + k]) * nc;
            for (int c = 0; c < nc; ++c)
                acc[c] += w * p[c];
        }
        for (int c = 0; c < nc; ++c)
            out[std::size_t(i) * nc + c] = float(acc[c]);
    }
}

// Both passes fused, in blocks of output rows: each block filters the input
// rows it needs horizontally into a small buffer, then combines them
// vertically. Memory is a few rows per thread instead of a whole
// intermediate image; the horizontal work repeated where neighbouring
// blocks share input rows is small (blocks are tall, filters short).
Image resample_separable(const Image& src, const Resample1D& rx, const Resample1D& ry)
{
    Image dst            = like_for_writing(src, rx.out_size, ry.out_size);
    const int nc         = src.channels;
    const std::size_t rn = std::size_t(rx.out_size) * nc;
    const bool same_x    = rx.in_size == rx.out_size;
    parallel_for(
        0, ry.out_size,
        [&](int64_t y0, int64_t y1) {
            // Input rows this block touches.
            int lo = src.height, hi = -1;
            for (int64_t y = y0; y < y1; ++y)
                for (int k = 0; k < ry.count[y]; ++k) {
                    lo = std::min(lo, ry.index[ry.offset[y] + k]);
                    hi = std::max(hi, ry.index[ry.offset[y] + k]);
                }
            std::vector<float> rows(same_x ? 0 : std::size_t(hi - lo + 1) * rn);
            std::vector<double> acc(std::max<std::size_t>(rn, nc));
            if (!same_x)
                for (int j = lo; j <= hi; ++j)
                    filter_row(src.row(j), rows.data() + std::size_t(j - lo) * rn, rx, nc,
                               acc.data());
            for (int64_t y = y0; y < y1; ++y) {
                std::fill(acc.begin(), acc.begin() + rn, 0.0);
                int o = ry.offset[y];
                for (int k = 0; k < ry.count[y]; ++k) {
                    double w = ry.weight[o + k];
                    int j    = ry.index[o + k];
                    const float* in =
                        same_x ? src.row(j) : rows.data() + std::size_t(j - lo) * rn;
                    for (std::size_t v = 0; v < rn; ++v)
                        acc[v] += w * in[v];
                }
                float* out = dst.row(int(y));
                for (std::size_t v = 0; v < rn; ++v)
                    out[v] = float(acc[v]);
            }
        },
        8);
    return dst;
}

// The identity resampling of n texels (each output is its input).
Resample1D identity(int n)
{
    Resample1D r;
    r.in_size = r.out_size = n;
    for (int i = 0; i < n; ++i) {
        r.offset.push_back(i);
        r.count.push_back(1);
        r.index.push_back(i);
        r.weight.push_back(1.0);
    }
    return r;
}

} // namespace

double filter_radius(Filter f)
{
    for (const auto& i : filters)
        if (i.filter == f)
            return i.radius;
    return 0.5;
}

double filter_eval(Filter f, double x)
{
    double ax = std::abs(x);
    switch (f) {
    case Filter::box: return ax <= 0.5 ? 1.0 : 0.0;
    case Filter::triangle: return ax < 1.0 ? 1.0 - ax : 0.0;
    case Filter::lanczos3: return ax < 3.0 ? sinc(x) * sinc(x / 3.0) : 0.0;
    case Filter::kaiser: {
        if (ax >= 3.0)
            return 0.0;
        const double alpha = 4.0;
        double t           = ax / 3.0;
        return sinc(x) * bessel_i0(alpha * std::sqrt(1.0 - t * t)) / bessel_i0(alpha);
    }
    case Filter::mitchell: return bc_cubic(x, 1.0 / 3.0, 1.0 / 3.0);
    case Filter::catmull_rom: return bc_cubic(x, 0.0, 0.5);
    }
    return 0.0;
}

Resample1D make_resample(int n, int m, Filter f, Wrap wrap)
{
    Resample1D r;
    r.in_size  = n;
    r.out_size = m;
    r.offset.resize(m);
    r.count.resize(m);
    if (f == Filter::box) {
        // Exact area weights in integer units of 1/m input texels: output i
        // covers [i*n, (i+1)*n), input j covers [j*m, (j+1)*m).
        for (int i = 0; i < m; ++i) {
            r.offset[i] = int(r.index.size());
            int64_t lo = int64_t(i) * n, hi = int64_t(i + 1) * n;
            int64_t jlo = lo / m, jhi = (hi - 1) / m;
            for (int64_t j = jlo; j <= jhi; ++j) {
                int64_t overlap = std::min(hi, (j + 1) * m) - std::max(lo, j * m);
                if (overlap <= 0)
                    continue;
                r.index.push_back(int(j));
                r.weight.push_back(double(overlap) / double(n));
            }
            r.count[i] = int(r.index.size()) - r.offset[i];
        }
        return r;
    }
    double ratio  = double(n) / double(m);
    double scale  = std::max(1.0, ratio); // widen the kernel when shrinking
    double radius = filter_radius(f) * scale;
    for (int i = 0; i < m; ++i) {
        r.offset[i]       = int(r.index.size());
        double centre     = (i + 0.5) * ratio; // in input texel units
        int jlo           = int(std::ceil(centre - radius - 0.5));
        int jhi           = int(std::floor(centre + radius - 0.5));
        double total      = 0.0;
        std::size_t first = r.weight.size();
        for (int j = jlo; j <= jhi; ++j) {
            double w = filter_eval(f, (j + 0.5 - centre) / scale);
            if (w == 0.0)
                continue;
            total += w; // black taps count here, so the border darkens
            int idx = wrap_index(j, n, wrap);
            if (idx < 0)
                continue;
            r.index.push_back(idx);
            r.weight.push_back(w);
        }
        for (std::size_t k = first; k < r.weight.size(); ++k)
            r.weight[k] /= total;
        r.count[i] = int(r.index.size()) - r.offset[i];
    }
    return r;
}

Image resample(const Image& img, int width, int height, Filter f, Wrap2D wrap)
{
    if (width == img.width && height == img.height)
        return img;
    // An axis whose size does not change is copied exactly, never filtered.
    Resample1D rx =
        width == img.width ? identity(width) : make_resample(img.width, width, f, wrap.s);
    Resample1D ry =
        height == img.height ? identity(height) : make_resample(img.height, height, f, wrap.t);
    return resample_separable(img, rx, ry);
}

std::vector<std::pair<int, int>> mip_sizes(int width, int height)
{
    std::vector<std::pair<int, int>> sizes;
    sizes.emplace_back(width, height);
    while (width > 1 || height > 1) {
        width  = std::max(1, width / 2);
        height = std::max(1, height / 2);
        sizes.emplace_back(width, height);
    }
    return sizes;
}

std::vector<Image> build_pyramid(Image level0, const PyramidOptions& opts)
{
    auto sizes = mip_sizes(level0.width, level0.height);
    std::vector<Image> levels;
    levels.reserve(sizes.size());
    levels.push_back(std::move(level0));
    // Work is about 1/4 per level; report by the area done.
    double total = 0, done = 0;
    for (auto& s : sizes)
        total += double(s.first) * s.second;
    const bool weighted = opts.alpha_weighted && levels[0].alpha_channel >= 0;
    for (std::size_t l = 1; l < sizes.size(); ++l) {
        if (weighted) {
            Image w = levels[l - 1];
            weight_by_alpha(w);
            levels.push_back(
                resample(w, sizes[l].first, sizes[l].second, opts.filter, opts.wrap));
            unweight_by_alpha(levels.back());
        } else {
            levels.push_back(resample(levels[l - 1], sizes[l].first, sizes[l].second,
                                      opts.filter, opts.wrap));
        }
        done += double(sizes[l - 1].first) * sizes[l - 1].second;
        report(opts.progress, done / total);
    }
    report(opts.progress, 1.0);
    return levels;
}

namespace {

constexpr float alpha_floor = 1.0f / 65536; // e of weight_by_alpha

// fn(texel, alpha index) on every texel of an image with alpha, in parallel.
template <class Fn> void for_texels_with_alpha(Image& img, Fn fn)
{
    const int a = img.alpha_channel, nc = img.channels;
    if (a < 0)
        return;
    parallel_for(
        0, int64_t(img.pixel_count()),
        [&](int64_t b, int64_t e) {
            for (int64_t i = b; i < e; ++i)
                fn(&img.pixels[std::size_t(i) * std::size_t(nc)], a, nc);
        },
        16384);
}

} // namespace

void weight_by_alpha(Image& img)
{
    for_texels_with_alpha(img, [](float* p, int a, int nc) {
        const float w = alpha_floor + (1 - alpha_floor) * p[a];
        for (int c = 0; c < nc; ++c)
            if (c != a)
                p[c] *= w;
        p[a] = w;
    });
}

void unweight_by_alpha(Image& img)
{
    for_texels_with_alpha(img, [](float* p, int a, int nc) {
        // Negative lobes can take W below e near an isolated texel.
        const float w = std::max(p[a], alpha_floor);
        for (int c = 0; c < nc; ++c)
            if (c != a)
                p[c] /= w;
        p[a] = (p[a] - alpha_floor) / (1 - alpha_floor);
    });
}

void premultiply_alpha(Image& img)
{
    for_texels_with_alpha(img, [](float* p, int a, int nc) {
        for (int c = 0; c < nc; ++c)
            if (c != a)
                p[c] *= p[a];
    });
}

void unpremultiply_alpha(Image& img)
{
    for_texels_with_alpha(img, [](float* p, int a, int nc) {
        for (int c = 0; c < nc; ++c)
            if (c != a)
                p[c] = p[a] > 0 ? p[c] / p[a] : 0.0f;
    });
}

double alpha_coverage(const Image& img, double ref)
{
    const int a = img.alpha_channel;
    if (a < 0 || img.pixel_count() == 0)
        return 0;
    std::size_t above = 0;
    for (std::size_t i = 0; i < img.pixel_count(); ++i)
        above += img.pixels[i * std::size_t(img.channels) + std::size_t(a)] > ref;
    return double(above) / double(img.pixel_count());
}

void keep_alpha_coverage(Image& img, double ref, double target)
{
    const int a         = img.alpha_channel;
    const std::size_t n = img.pixel_count();
    if (a < 0 || n == 0 || !(ref > 0 && ref < 1))
        return;
    std::vector<float> alpha(n);
    for (std::size_t i = 0; i < n; ++i)
        alpha[i] = img.pixels[i * std::size_t(img.channels) + std::size_t(a)];
    std::sort(alpha.begin(), alpha.end(), std::greater<float>());
    // The scale puts ref between two distinct alphas: the cut after the
    // first `k` texels (largest first), k as near the target's count as
    // the ties among equal alphas allow.
    const double want = target * double(n);
    std::size_t best  = 0; // texels above ref at the best cut
    for (std::size_t k = 0; k <= n;) {
        if (std::fabs(double(k) - want) < std::fabs(double(best) - want)
            && (k == 0 || alpha[k - 1] > 0))
            best = k;
        if (k == n)
            break;
        std::size_t e = k + 1; // past the run of alphas equal to alpha[k]
        while (e < n && alpha[e] == alpha[k])
            ++e;
        k = e;
    }
    double scale;
    if (best == 0)
        scale = alpha[0] > 0 ? ref / double(alpha[0]) * (1 - 1e-6) : 1;
    else if (best == n || alpha[best] <= 0)
        scale = std::max(1.0, ref / double(alpha[best - 1]) * (1 + 1e-6));
    else
        scale = 2 * ref / (double(alpha[best - 1]) + double(alpha[best]));
    for (std::size_t i = 0; i < n; ++i) {
        float& v = img.pixels[i * std::size_t(img.channels) + std::size_t(a)];
        v        = float(std::clamp(double(v) * scale, 0.0, 1.0));
    }
}

void decode_normals(Image& img, NormalEncoding enc)
{
    if (img.channels < 2)
        throw Error("", "a normal map needs x and y (2 channels, z rebuilt) or x, y, z; this "
                        "image has 1");
    const float k = enc == NormalEncoding::unorm ? 2.0f : 1.0f, o = k - 1;
    if (img.channels
        == 2) { // BC5-style x and y: z = sqrt(1 - x^2 - y^2), as a shader rebuilds it
        Image xyz         = like(img, img.width, img.height);
        xyz.channels      = 3;
        xyz.alpha_channel = -1;
        xyz.channel_names = { "R", "G", "B" };
        xyz.pixels.resize(img.pixel_count() * 3);
        for (std::size_t p = 0; p < img.pixel_count(); ++p) {
            const float x = img.pixels[2 * p] * k - o, y = img.pixels[2 * p + 1] * k - o;
            xyz.pixels[3 * p]     = x;
            xyz.pixels[3 * p + 1] = y;
            xyz.pixels[3 * p + 2] = std::sqrt(std::max(0.0f, 1 - x * x - y * y));
        }
        img = std::move(xyz);
        return;
    }
    if (enc != NormalEncoding::unorm)
        return;
    const int nc = img.channels;
    for (std::size_t p = 0; p < img.pixel_count(); ++p)
        for (int c = 0; c < 3; ++c)
            img.pixels[p * nc + c] = img.pixels[p * nc + c] * 2.0f - 1.0f;
}

Image normal_proto(const Image& header)
{
    Image p = like(header, 0, 0);
    if (p.channels == 2) {
        p.channels      = 3;
        p.alpha_channel = -1;
        p.channel_names = { "R", "G", "B" };
    }
    return p;
}

Image normal_level(const Image& r, NormalEncoding enc, bool variance_alpha)
{
    const int nc   = r.channels;
    int alpha      = r.alpha_channel >= 3 ? r.alpha_channel : -1;
    bool add_alpha = variance_alpha && alpha < 0;
    Image o        = like_for_writing(r, r.width, r.height);
    if (add_alpha) {
        o.channels = nc + 1;
        o.channel_names.push_back("A");
        o.alpha_channel = nc;
        o.pixels.assign(o.value_count(), 0.0f);
        alpha = nc;
    }
    parallel_for(
        0, r.height,
        [&](int64_t y0, int64_t y1) {
            for (int64_t y = y0; y < y1; ++y)
                for (int x = 0; x < r.width; ++x) {
                    const float* p = r.at(x, int(y));
                    float* q       = o.at(x, int(y));
                    for (int c = 3; c < nc; ++c)
                        q[c] = p[c];
                    double len  = std::sqrt(double(p[0]) * p[0] + double(p[1]) * p[1]
                                            + double(p[2]) * p[2]);
                    double n[3] = { 0.0, 0.0, 1.0 };
                    if (len > 0)
                        for (int c = 0; c < 3; ++c)
                            n[c] = p[c] / len;
                    for (int c = 0; c < 3; ++c)
                        q[c] = enc == NormalEncoding::unorm ? float(n[c] * 0.5 + 0.5)
                                                            : float(n[c]);
                    if (variance_alpha)
                        q[alpha] = float(std::clamp(1.0 - len, 0.0, 1.0));
                }
        },
        4);
    return o;
}

std::vector<Image> build_normal_pyramid(Image level0, NormalEncoding enc,
                                        NormalEncoding out_enc, bool variance_alpha,
                                        const PyramidOptions& opts)
{
    decode_normals(level0, enc);
    std::vector<Image> raw = build_pyramid(std::move(level0), opts);
    std::vector<Image> out;
    out.reserve(raw.size());
    for (Image& r : raw) {
        out.push_back(normal_level(r, out_enc, variance_alpha));
        r = Image(); // free the unnormalised level as soon as it is used
    }
    return out;
}

Image williams_layout(const std::vector<Image>& levels)
{
    if (levels.empty())
        throw Error("", "no levels to lay out");
    const Image& l0 = levels[0];
    // Each level's 2w x 2h block starts where the one above ends. For a
    // square power of two they fill 2W x 2H; once one side stops halving
    // (a 2:1 map's height reaches 1) the blocks run on past it, so the
    // picture's size is the blocks' extent.
    int width = 0, height = 0;
    for (int ox = 0, oy = 0, l = 0; l < int(levels.size()); ++l) {
        width  = std::max(width, ox + 2 * levels[l].width);
        height = std::max(height, oy + 2 * levels[l].height);
        ox += levels[l].width;
        oy += levels[l].height;
    }
    Image out(width, height, 1);
    out.colorspace    = l0.colorspace;
    out.source_format = l0.source_format;
    int ox = 0, oy = 0; // origin of the current level's 2w x 2h block
    for (const Image& l : levels) {
        int planes[3] = { 0, std::min(1, l.channels - 1), std::min(2, l.channels - 1) };
        if (l.channels < 3)
            planes[1] = planes[2] = 0;
        int qx[3] = { 0, l.width, 0 }, qy[3] = { 0, 0, l.height };
        for (int p = 0; p < 3; ++p)
            for (int y = 0; y < l.height; ++y)
                for (int x = 0; x < l.width; ++x)
                    *out.at(ox + qx[p] + x, oy + qy[p] + y) = l.at(x, y)[planes[p]];
        ox += l.width;
        oy += l.height;
    }
    return out;
}

void add_channel_sums(const Image& img, std::vector<double>& sums)
{
    const int nc = img.channels;
    std::vector<double> rows(std::size_t(img.height) * nc, 0.0);
    parallel_for(
        0, img.height,
        [&](int64_t y0, int64_t y1) {
            for (int64_t y = y0; y < y1; ++y) {
                const float* p = img.row(int(y));
                double* r      = &rows[std::size_t(y) * nc];
                for (int x = 0; x < img.width; ++x)
                    for (int c = 0; c < nc; ++c)
                        r[c] += p[std::size_t(x) * nc + c];
            }
        },
        16);
    for (int y = 0; y < img.height; ++y)
        for (int c = 0; c < nc; ++c)
            sums[c] += rows[std::size_t(y) * nc + c];
}

std::vector<double> channel_means(const Image& img)
{
    std::vector<double> mean(img.channels, 0.0);
    add_channel_sums(img, mean);
    for (double& m : mean)
        m /= double(img.pixel_count());
    return mean;
}

RowResampler::RowResampler(const Image& proto, int in_w, int in_h, int out_w, int out_h,
                           Filter f, Wrap2D wrap)
    : rx_(in_w == out_w ? identity(in_w) : make_resample(in_w, out_w, f, wrap.s)),
      ry_(in_h == out_h ? identity(in_h) : make_resample(in_h, out_h, f, wrap.t)),
      same_x_(in_w == out_w), out_(like_for_writing(proto, out_w, out_h)), cache_(in_h),
      users_(in_h, 0), need_max_(out_h, -1), done_(out_h, 0)
{
    for (int y = 0; y < out_h; ++y)
        for (int k = 0; k < ry_.count[y]; ++k) {
            int j = ry_.index[ry_.offset[y] + k];
            ++users_[j];
            need_max_[y] = std::max(need_max_[y], j);
        }
}

void RowResampler::add_rows(int y0, const Image& band)
{
    const int nc         = band.channels;
    const std::size_t rn = std::size_t(rx_.out_size) * nc;
    // Filter the new rows along x (only those some output needs).
    parallel_for(
        0, band.height,
        [&](int64_t b, int64_t e) {
            std::vector<double> acc(nc);
            for (int64_t i = b; i < e; ++i) {
                int j = y0 + int(i);
                if (users_[j] == 0)
                    continue;
                cache_[j].resize(rn);
                if (same_x_)
                    std::copy(band.row(int(i)), band.row(int(i)) + rn, cache_[j].begin());
                else
                    filter_row(band.row(int(i)), cache_[j].data(), rx_, nc, acc.data());
            }
        },
        4);
    arrived_ = y0 + band.height;
    // Every output row whose input rows have all arrived.
    std::vector<int> ready;
    for (int y = 0; y < ry_.out_size; ++y)
        if (!done_[y] && need_max_[y] < arrived_)
            ready.push_back(y);
    parallel_for(
        0, int64_t(ready.size()),
        [&](int64_t b, int64_t e) {
            std::vector<double> acc(rn);
            for (int64_t i = b; i < e; ++i) {
                int y = ready[i];
                std::fill(acc.begin(), acc.end(), 0.0);
                int o = ry_.offset[y];
                for (int k = 0; k < ry_.count[y]; ++k) {
                    double w        = ry_.weight[o + k];
                    const float* in = cache_[ry_.index[o + k]].data();
                    for (std::size_t v = 0; v < rn; ++v)
                        acc[v] += w * in[v];
                }
                float* out = out_.row(y);
                for (std::size_t v = 0; v < rn; ++v)
                    out[v] = float(acc[v]);
            }
        },
        2);
    for (int y : ready) {
        done_[y] = 1;
        for (int k = 0; k < ry_.count[y]; ++k) {
            int j = ry_.index[ry_.offset[y] + k];
            if (--users_[j] == 0)
                PixelVector().swap(cache_[j]); // free it
        }
    }
    while (ready_top_ < ry_.out_size && done_[ready_top_])
        ++ready_top_;
}

Image RowResampler::finish()
{
    for (char d : done_)
        if (!d)
            throw Error("", "internal: resampler finished before all rows arrived");
    return std::move(out_);
}

} // namespace texkit
