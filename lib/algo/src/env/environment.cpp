#include <algorithm>
#include <cstdio>
#include <cstring>
#include <limits>
#include <type_traits>

#include "texkit/algo/env/envmap.h"
#include "texkit/core/error.h"
#include "texkit/core/finite.h"
#include "texkit/core/limits.h"
#include "texkit/core/math.h"
#include "texkit/core/parallel.h"

namespace texkit::env {

// ---- Environment ------------------------------------------------------------

namespace {

constexpr int B = Environment::border;

// Bilinear lookup in a padded image at (x, y), x - 1.5 being the position
// on the texel grid (texel i's centre at i), the taps clamped to the
// grid and its first border texels. NC: channels, or 0 for img.channels.
template <int NC>
[[gnu::always_inline]] inline void bilinear(const Image& img, float x, float y, float* out)
{
    const int nc = NC > 0 ? NC : img.channels;
    float fx = std::max(0.0f, x - 0.5f), fy = std::max(0.0f, y - 0.5f);
    int ix = std::min(img.width - 2 * B, int(fx)), iy = std::min(img.height - 2 * B, int(fy));
    float ax = std::min(1.0f, fx - float(ix)), ay = std::min(1.0f, fy - float(iy));
    const float* p00 = img.at(ix + B - 1, iy + B - 1);
    const float* p10 = p00 + std::size_t(img.width) * nc;
    float w00 = (1 - ax) * (1 - ay), w01 = ax * (1 - ay), w10 = (1 - ax) * ay, w11 = ax * ay;
    for (int c = 0; c < nc; ++c)
        out[c] = w00 * p00[c] + w01 * p00[nc + c] + w10 * p10[c] + w11 * p10[nc + c];
}

// A probe's solid angle per unit disc area at radius r < 1 (a and b in
// [-1, 1]): pi sin(pi r) / r for the angular map, 4 for the mirror ball
// (equal-area).
double probe_dw_da(Layout l, double r)
{
    if (l == Layout::mirrorball)
        return 4;
    return r > 0 ? pi * std::sin(pi * r) / r : pi * pi;
}

// Solid angle of probe texel (x, y) of a w x h probe, its centre's dw/dA
// times the texel's area (da db = 4 / (w h)); 0 outside the disc.
double probe_texel_solid_angle(Layout l, const TexelGrid& gu, const TexelGrid& gv, int w, int h,
                               int x, int y)
{
    double a = 2.0 * gu.param(x) - 1, b = 1 - 2.0 * gv.param(y);
    double r = std::sqrt(a * a + b * b), dadb = 4.0 / (double(w) * h);
    return r >= 1 ? 0 : probe_dw_da(l, r) * dadb;
}

// The w x h block of `img` at (x0, y0), with a border of B texels left for
// the caller (rotated 180 degrees when `rot`).
Image padded_copy(const Image& img, int x0, int y0, int w, int h, bool rot = false)
{
    Image p = like_for_writing(img, w + 2 * B, h + 2 * B);
    for (int y = 0; y < h; ++y) {
        if (!rot) {
            std::copy_n(img.at(x0, y0 + y), std::size_t(w) * img.channels, p.at(B, y + B));
            continue;
        }
        for (int x = 0; x < w; ++x)
            std::copy_n(img.at(x0 + w - 1 - x, y0 + h - 1 - y), img.channels,
                        p.at(x + B, y + B));
    }
    return p;
}

// Texel k's footprint [k - 0.5, k + 0.5] on a texel grid, clipped to
// [0, 1].
void footprint(const TexelGrid& g, int k, double& lo, double& hi)
{
    lo = std::max(0.0, (k - 0.5 + g.offset) / g.span);
    hi = std::min(1.0, (k + 0.5 + g.offset) / g.span);
}

} // namespace

Environment::Environment(std::vector<Image> images, Layout layout, Convention conv,
                         Projection proj, const std::string& file)
    : layout_(layout), proj_(proj), frame_(&cube_frame(conv)), file_(file)
{
    if (images.empty())
        throw Error(file, "no image");
    proto_ = like(images[0], 0, 0);
    proto_.metadata.ints.erase("envmap"); // the input's layout, not a render's
    channels_ = images[0].channels;
    if (channels_ < 1 || channels_ > max_channels)
        throw Error(file, "an environment map needs 1 to " + std::to_string(max_channels)
                              + " channels, not " + std::to_string(channels_));
    if (is_cube(layout)) {
        if (layout == Layout::faces) {
            if (images.size() != 6)
                throw Error(file, "six face images are needed");
            for (const Image& f : images)
                padded_.push_back(padded_copy(f, 0, 0, f.width, f.height));
        } else {
            CubeLayout cl = cube_layout(layout, conv);
            int n         = images[0].width / cl.cols;
            for (int f = 0; f < 6; ++f)
                padded_.push_back(
                    padded_copy(images[0], cl.col[f] * n, cl.row[f] * n, n, n, cl.rot180[f]));
        }
        size_   = padded_[0].width - 2 * B;
        height_ = size_;
        gu_ = gv_ = texel_grid(frame_->centres_on_edges, size_);
        density_  = gu_.span / 2.0;
        // Each border texel: the neighbouring face's value in the direction
        // of the border texel's centre, so lookups blend across edges.
        const int n = size_;
        for (int f = 0; f < 6; ++f) {
            Image& p = padded_[std::size_t(f)];
            for (int y = -B; y < n + B; ++y)
                for (int x = -B; x < n + B; ++x) {
                    if (x >= 0 && x < n && y >= 0 && y < n)
                        continue;
                    Vec3 d = face_direction(*frame_, f, gu_.param(x), gv_.param(y));
                    int g;
                    float s, t;
                    direction_to_face(*frame_, d, g, s, t);
                    const Image& src = padded_[std::size_t(g)]; // its interior
                    int sx = std::max(0, std::min(n - 1, int(std::lround(gu_.position(s)))));
                    int sy = std::max(0, std::min(n - 1, int(std::lround(gv_.position(t)))));
                    std::copy_n(src.at(sx + B, sy + B), channels_, p.at(x + B, y + B));
                }
        }
        return;
    }
    const Image& img = images[0];
    size_            = img.width;
    height_          = img.height;
    Image p          = padded_copy(img, 0, 0, img.width, img.height);
    const int w = img.width, h = img.height, nc = channels_;
    bool edges = layout == Layout::latlong && frame_->centres_on_edges;
    gu_        = texel_grid(edges, w);
    gv_        = texel_grid(edges, h);
    if (layout == Layout::latlong) {
        density_ = gu_.span / (2 * pi);
        // texel()'s geometry, by row and by column.
        rows_.resize(std::size_t(h)), columns_.resize(std::size_t(w));
        for (int y = 0; y < h; ++y) {
            LatlongRow& r = rows_[std::size_t(y)];
            double v0, v1;
            footprint(gv_, y, v0, v1);
            latlong_row(proj_, gv_.param(float(y)), r.sl, r.cl);
            r.band = proj_ == Projection::cylindrical
                         ? 2 * (v1 - v0)
                         : std::sin(pi * (0.5 - v0)) - std::sin(pi * (0.5 - v1));
        }
        for (int x = 0; x < w; ++x) {
            LatlongColumn& c = columns_[std::size_t(x)];
            double u0, u1;
            footprint(gu_, x, u0, u1);
            latlong_column(gu_.param(float(x)), c.s, c.c);
            c.du = u1 - u0;
        }
        // Across a pole the neighbour of column x is column x + w/2, rows
        // mirrored: about the pole row itself when centres lie on the
        // edges, about the map's edge otherwise. Likewise the wrap: with
        // centres on the edges the first and last columns are one meridian.
        const int e = edges ? 1 : 0;
        auto row    = [&](int k) { return std::max(0, std::min(h - 1, k)); };
        for (int k = 1; k <= B; ++k)
            for (int x = 0; x < w; ++x) {
                int across = (x + w / 2) % w;
                std::copy_n(img.at(across, row(k - 1 + e)), nc, p.at(x + B, B - k));
                std::copy_n(img.at(across, row(h - k - e)), nc, p.at(x + B, h - 1 + k + B));
            }
        auto col = [&](int k) { return std::max(0, std::min(w - 1, k)); };
        for (int y = 0; y < h + 2 * B; ++y) // the wrap columns, both sides
            for (int k = 1; k <= B; ++k) {
                std::copy_n(p.at(col(w - k - e) + B, y), nc, p.at(B - k, y));
                std::copy_n(p.at(col(k - 1 + e) + B, y), nc, p.at(w - 1 + k + B, y));
            }
    } else { // probes: clamp
        density_   = layout == Layout::angular ? w / (2 * pi) : w / 4.0;
        double sum = 0;
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x)
                sum += probe_texel_solid_angle(layout, gu_, gv_, w, h, x, y);
        probe_scale_ = sum > 0 ? 4 * pi / sum : 1;
        for (int k = 1; k <= B; ++k)
            for (int x = 0; x < w; ++x) {
                std::copy_n(img.at(x, 0), nc, p.at(x + B, B - k));
                std::copy_n(img.at(x, h - 1), nc, p.at(x + B, h - 1 + k + B));
            }
        for (int y = 0; y < h + 2 * B; ++y)
            for (int k = 1; k <= B; ++k) {
                std::copy_n(p.at(B, y), nc, p.at(B - k, y));
                std::copy_n(p.at(w - 1 + B, y), nc, p.at(w - 1 + k + B, y));
            }
    }
    padded_.push_back(std::move(p));
}

void Environment::rotate_about_up(double degrees)
{
    const double turns = degrees / 360;
    const double k     = std::round(degrees / 90);
    if (std::fabs(degrees - 90 * k) < 1e-9) { // exact quarter turns
        static const float c[4] = { 1, 0, -1, 0 }, s[4] = { 0, 1, 0, -1 };
        const int q = int(((long long)k % 4 + 4) % 4);
        rot_cos_    = c[q];
        rot_sin_    = s[q];
    } else {
        rot_cos_ = float(std::cos(2 * pi * turns));
        rot_sin_ = float(std::sin(2 * pi * turns));
    }
    rotated_ = !(rot_cos_ == 1 && rot_sin_ == 0);
}

void Environment::expose(double ev)
{
    const float scale = float(std::exp2(ev));
    if (scale == 1)
        return;
    // Refused rather than saturated: a scale that overflows is a typo.
    float largest = 0;
    for (const Image& img : padded_)
        for (float v : img.pixels)
            largest = std::max(largest, std::fabs(v));
    if (double(largest) * double(scale) > std::numeric_limits<float>::max()) {
        char what[160];
        std::snprintf(what, sizeof what,
                      "%s %g scales its largest texel, %g, to %g, beyond the largest float "
                      "(%g)",
                      option("exposure").c_str(), ev, double(largest),
                      double(largest) * double(scale),
                      double(std::numeric_limits<float>::max()));
        throw Error(file_, what);
    }
    for (Image& img : padded_)
        for (float& v : img.pixels)
            v *= scale;
}

[[gnu::always_inline]] inline void Environment::locate(Vec3 d, int& image, float& x,
                                                       float& y) const
{
    float u, v;
    if (padded_.size() == 6) {
        direction_to_face(*frame_, d, image, u, v);
    } else if (layout_ == Layout::latlong) {
        image = 0;
        direction_to_latlong(proj_, d, u, v);
    } else {
        image = 0;
        float a, b;
        direction_to_probe(*frame_, layout_, d, a, b);
        u = (a + 1) * 0.5f;
        v = (1 - b) * 0.5f;
    }
    x = gu_.position(u);
    y = gv_.position(v);
}

template <int NC> void Environment::sample_fixed(Vec3 d, float* out) const
{
    int i;
    float x, y;
    locate(unrotated(d), i, x, y);
    bilinear<NC>(padded_[std::size_t(i)], x + 1.5f, y + 1.5f, out);
}

void Environment::latlong_position(Vec3 d, float& x, float& y) const
{
    int i;
    locate(d, i, x, y);
}

template <int NC> void Environment::sample_at(float x, float y, float* out) const
{
    bilinear<NC>(padded_[0], x + 1.5f, y + 1.5f, out);
}

void Environment::sample(Vec3 d, float* out) const
{
    sample_fixed<0>(d, out);
}

int kernel_radius(Resampling r)
{
    switch (r) {
    case Resampling::area: return 0;
    case Resampling::bilinear: return 1;
    case Resampling::bicubic: return 2;
    case Resampling::lanczos3: return 3;
    }
    return 0;
}

float kernel_weight(Resampling r, float x)
{
    const float a = std::fabs(x);
    switch (r) {
    case Resampling::area: return a <= 0.5f ? 1.0f : 0.0f;
    case Resampling::bilinear: return std::max(0.0f, 1 - a);
    case Resampling::bicubic: // Catmull-Rom (Keys' a = -0.5)
        if (a < 1)
            return (1.5f * a - 2.5f) * a * a + 1;
        if (a < 2)
            return ((-0.5f * a + 2.5f) * a - 4) * a + 2;
        return 0;
    case Resampling::lanczos3: {
        if (a < 1e-6f)
            return 1;
        if (a >= 3)
            return 0;
        const double px = pi * a;
        return float(3 * std::sin(px) * std::sin(px / 3) / (px * px));
    }
    }
    return 0;
}

void Environment::interpolate(Resampling kernel, Vec3 d, float* out) const
{
    const int r = kernel_radius(kernel);
    if (r <= 1) {
        sample(d, out);
        return;
    }
    int i;
    float x, y;
    locate(unrotated(d), i, x, y);
    const Image& img = padded_[std::size_t(i)];
    // Taps i0 - r + 1 ... i0 + r around the position, in padded texels.
    const int x0 = int(std::floor(x)), y0 = int(std::floor(y)), n = 2 * r;
    float wx[2 * B], wy[2 * B], sx = 0, sy = 0;
    for (int k = 0; k < n; ++k) {
        wx[k] = kernel_weight(kernel, x - float(x0 - r + 1 + k));
        wy[k] = kernel_weight(kernel, y - float(y0 - r + 1 + k));
        sx += wx[k];
        sy += wy[k];
    }
    auto at = [&](int tx, int ty) {
        return img.at(std::max(0, std::min(img.width - 1, tx + B)),
                      std::max(0, std::min(img.height - 1, ty + B)));
    };
    const int nc             = channels_;
    double acc[max_channels] = {};
    for (int ky = 0; ky < n; ++ky)
        for (int kx = 0; kx < n; ++kx) {
            const float* p = at(x0 - r + 1 + kx, y0 - r + 1 + ky);
            const double w = double(wx[kx]) * wy[ky];
            for (int c = 0; c < nc; ++c)
                acc[c] += w * p[c];
        }
    // Clamped to the four texels around the position: no ringing.
    const float *a = at(x0, y0), *b = at(x0 + 1, y0), *c2 = at(x0, y0 + 1),
                *e    = at(x0 + 1, y0 + 1);
    const double norm = 1.0 / (double(sx) * sy);
    for (int c = 0; c < nc; ++c) {
        float lo = std::min(std::min(a[c], b[c]), std::min(c2[c], e[c]));
        float hi = std::max(std::max(a[c], b[c]), std::max(c2[c], e[c]));
        out[c]   = std::max(lo, std::min(hi, float(acc[c] * norm)));
    }
}

Environment::Texel Environment::texel(int i, int x, int y) const
{
    const Image& p = padded_[std::size_t(i)];
    Texel t;
    t.value   = p.at(x + B, y + B);
    double u0 = 0, u1 = 0, v0 = 0, v1 = 0; // (a lat-long's are in its tables)
    if (layout_ != Layout::latlong) {
        footprint(gu_, x, u0, u1);
        footprint(gv_, y, v0, v1);
    }
    t = texel_unrotated(i, x, y, u0, u1, v0, v1, t);
    if (rotated_) // R d
        t.dir = { rot_cos_ * t.dir.x + rot_sin_ * t.dir.z, t.dir.y,
                  -rot_sin_ * t.dir.x + rot_cos_ * t.dir.z };
    return t;
}

Environment::Texel Environment::texel_unrotated(int i, int x, int y, double u0, double u1,
                                                double v0, double v1, Texel t) const
{
    if (padded_.size() == 6) {
        t.dir   = normalize(face_direction(*frame_, i, gu_.param(x), gv_.param(y)));
        t.omega = face_solid_angle(2 * u0 - 1, 2 * v0 - 1, 2 * u1 - 1, 2 * v1 - 1);
        return t;
    }
    if (layout_ == Layout::latlong) {
        const LatlongRow& r    = rows_[std::size_t(y)];
        const LatlongColumn& c = columns_[std::size_t(x)];
        t.dir                  = normalize(Vec3 { c.s * r.cl, r.sl, c.c * r.cl });
        t.omega                = 2 * pi * c.du * r.band;
        return t;
    }
    float a = 2 * gu_.param(x) - 1, b = 1 - 2 * gv_.param(y);
    t.dir   = normalize(probe_direction(*frame_, layout_, a, b));
    t.omega = probe_scale_ * probe_texel_solid_angle(layout_, gu_, gv_, size_, height_, x, y);
    return t;
}

// ---- Rendering ---------------------------------------------------------------

namespace {

// The area filters' texel: texel(acc) sums weighted samples into acc and
// returns the weights' sum. Summed in floats (the fast path) and, only
// when a sum overflows (texels near the largest float), again in doubles,
// the result saturated to a float.
template <class Texel> void area_texel(Texel& texel, int nc, float* out)
{
    float acc[max_channels];
    const float inv = 1 / texel(acc);
    bool finite     = true;
    for (int c = 0; c < nc; ++c) {
        out[c] = acc[c] * inv;
        finite = finite && std::isfinite(acc[c]);
    }
    if (finite)
        return;
    double wide[max_channels];
    const double winv = 1.0 / texel(wide);
    for (int c = 0; c < nc; ++c)
        out[c] = saturated(wide[c] * winv);
}

// Renders `images` (each w x h, texel centres at gx.param(x), gy.param(y))
// with a kernel filter (not area): dir(i, u, v) is the direction at grid
// parameters (u, v) of image i. With m == 1 the kernel interpolates the
// input at each texel's centre. Otherwise it is stretched over the output's
// texels: S = 2 r m bilinear lookups along each axis, (k + 0.5) / m - r
// texels from the centre, weighted by the kernel; the result is clamped to
// the range of the lookups inside the texel's own footprint. Neighbouring
// texels share their lookups (the offsets lie on one lattice of spacing
// 1/m), so each band of rows looks the lattice up once and filters it in
// two separable passes: m^2 lookups a texel instead of S^2.
template <class Dir>
void render_kernel(const Environment& env, Resampling filter, int m, std::vector<Image>& images,
                   const TexelGrid& gx, const TexelGrid& gy, const Progress& progress, Dir dir)
{
    const int w = images.at(0).width, h = images[0].height, nc = env.channels();
    if (m == 1) {
        parallel_for(
            0, int64_t(images.size()) * h,
            [&](int64_t r0, int64_t r1) {
                for (int64_t row = r0; row < r1; ++row) {
                    const int i = int(row / h), y = int(row % h);
                    float* o = images[std::size_t(i)].row(y);
                    for (int x = 0; x < w; ++x, o += nc)
                        env.interpolate(filter, dir(i, gx.param(float(x)), gy.param(float(y))),
                                        o);
                }
            },
            1, progress);
        return;
    }
    const int r = kernel_radius(filter), S = 2 * r * m;
    std::vector<float> weight(static_cast<std::size_t>(S));
    std::vector<char> inside(static_cast<std::size_t>(S));
    double wsum = 0;
    for (int k = 0; k < S; ++k) {
        const float o = (k + 0.5f) / float(m) - float(r);
        weight[k]     = kernel_weight(filter, o);
        inside[k]     = std::fabs(o) < 0.5f;
        wsum += weight[k];
    }
    const double norm = 1 / (wsum * wsum);
    // Lattice column j (row j) lies at grid position (j + 0.5) / m - r.
    const int cols = (w - 1) * m + S;
    std::vector<float> pu(static_cast<std::size_t>(cols)),
        pv(static_cast<std::size_t>((h - 1) * m + S));
    for (std::size_t j = 0; j < pu.size(); ++j)
        pu[j] = gx.param((float(j) + 0.5f) / float(m) - float(r));
    for (std::size_t j = 0; j < pv.size(); ++j)
        pv[j] = gy.param((float(j) + 0.5f) / float(m) - float(r));
    // A band of output rows and a tile of columns at a time, so that the
    // buffers stay small (about 16 MiB a thread) for any size and rate.
    constexpr int band  = 16;
    const int band_rows = (band - 1) * m + S;
    const int tile =
        int(std::max<int64_t>(1, std::min<int64_t>(w, (int64_t(16) << 20)
                                                          / (int64_t(band_rows) * nc * 16))));
    with_channels(nc, [&](auto fixed) {
        constexpr int NC = decltype(fixed)::value;
        parallel_for(
            0, int64_t(images.size()) * h,
            [&](int64_t r0, int64_t r1) {
                // Per band and tile: the lattice rows it needs, filtered
                // across (sum, and the footprint's min and max), then down.
                std::vector<float> look(std::size_t((tile - 1) * m + S) * nc);
                std::vector<double> across(std::size_t(band_rows) * tile * nc);
                std::vector<float> lo(across.size()), hi(across.size());
                for (int64_t b0 = r0; b0 < r1;) {
                    const int i = int(b0 / h), y0 = int(b0 % h);
                    const int y1    = int(std::min<int64_t>({ r1 - b0 + y0, h, y0 + band }));
                    const int lrows = (y1 - y0 - 1) * m + S;
                    for (int x0 = 0; x0 < w; x0 += tile) {
                        const int tw = std::min(tile, w - x0), lcols = (tw - 1) * m + S;
                        std::fill_n(across.begin(), std::size_t(lrows) * tw * nc, 0.0);
                        std::fill_n(lo.begin(), std::size_t(lrows) * tw * nc,
                                    std::numeric_limits<float>::infinity());
                        std::fill_n(hi.begin(), std::size_t(lrows) * tw * nc,
                                    -std::numeric_limits<float>::infinity());
                        for (int lr = 0; lr < lrows; ++lr) {
                            const float v = pv[std::size_t(y0) * m + lr];
                            for (int j = 0; j < lcols; ++j)
                                env.sample_fixed<NC>(dir(i, pu[std::size_t(x0) * m + j], v),
                                                     &look[std::size_t(j) * nc]);
                            for (int x = 0; x < tw; ++x) {
                                const std::size_t o = (std::size_t(lr) * tw + x) * nc;
                                for (int k = 0; k < S; ++k) {
                                    const float* sv = &look[(std::size_t(x) * m + k) * nc];
                                    for (int c = 0; c < nc; ++c)
                                        across[o + c] += double(weight[k]) * sv[c];
                                    if (inside[k])
                                        for (int c = 0; c < nc; ++c) {
                                            lo[o + c] = std::min(lo[o + c], sv[c]);
                                            hi[o + c] = std::max(hi[o + c], sv[c]);
                                        }
                                }
                            }
                        }
                        for (int y = y0; y < y1; ++y) {
                            float* out = images[std::size_t(i)].at(x0, y);
                            for (int x = 0; x < tw; ++x)
                                for (int c = 0; c < nc; ++c) {
                                    double acc = 0;
                                    float l = std::numeric_limits<float>::infinity(), u = -l;
                                    for (int k = 0; k < S; ++k) {
                                        const std::size_t o =
                                            (std::size_t((y - y0) * m + k) * tw + x) * nc + c;
                                        acc += double(weight[k]) * across[o];
                                        if (inside[k]) {
                                            l = std::min(l, lo[o]);
                                            u = std::max(u, hi[o]);
                                        }
                                    }
                                    out[std::size_t(x) * nc + c] =
                                        std::max(l, std::min(u, float(acc * norm)));
                                }
                        }
                    }
                    b0 += y1 - y0;
                }
            },
            1, progress);
    });
}

} // namespace

int auto_samples(const Environment& env, double out_texels_per_radian)
{
    double ratio = env.texels_per_radian() / std::max(1e-9, out_texels_per_radian);
    return std::max(1, std::min(16, int(std::ceil(ratio - 1e-6))));
}

// Output densities: a lat-long's at its equator, a face's at its centre.
int latlong_samples(const Environment& env, Convention conv, int w)
{
    return auto_samples(env, texel_grid(cube_frame(conv).centres_on_edges, w).span / (2 * pi));
}

int cube_samples(const Environment& env, Convention conv, int n)
{
    return auto_samples(env, texel_grid(cube_frame(conv).centres_on_edges, n).span / 2.0);
}

int probe_samples(const Environment& env, Layout probe, int size)
{
    return auto_samples(env, probe == Layout::angular ? size / (2 * pi) : size / 4.0);
}

Image render_probe(const Environment& env, Convention conv, Layout probe, int size, int samples,
                   const Progress& progress, Resampling filter)
{
    const CubeFrame& cf = cube_frame(conv);
    const TexelGrid g   = texel_grid(false, size); // as probes are read
    if (samples <= 0)
        samples = probe_samples(env, probe, size);
    const int n = samples, nc = env.channels();
    if (filter != Resampling::area) {
        // Outside the disc, the nearest rim point (as below).
        std::vector<Image> out { like_for_writing(env.proto(), size, size) };
        render_kernel(env, filter, n, out, g, g, progress, [&](int, float u, float v) {
            float a = 2 * u - 1, b = 1 - 2 * v, rr = std::sqrt(a * a + b * b);
            if (rr >= 0.9999f) {
                a *= 0.9999f / rr;
                b *= 0.9999f / rr;
            }
            return probe_direction(cf, probe, a, b);
        });
        return std::move(out[0]);
    }
    Image out = like_for_writing(env.proto(), size, size);
    parallel_for(
        0, size,
        [&](int64_t y0, int64_t y1) {
            double acc[max_channels];
            float s[max_channels];
            for (int64_t y = y0; y < y1; ++y)
                for (int x = 0; x < size; ++x) {
                    std::fill_n(acc, nc, 0.0);
                    double wsum = 0;
                    for (int j = 0; j < n; ++j)
                        for (int i = 0; i < n; ++i) {
                            const float a = 2 * g.param(x - 0.5f + (i + 0.5f) / n) - 1;
                            const float b = 1 - 2 * g.param(float(y) - 0.5f + (j + 0.5f) / n);
                            const float r = std::sqrt(a * a + b * b);
                            if (r >= 1)
                                continue;
                            const float w = float(probe_dw_da(probe, r));
                            env.sample(probe_direction(cf, probe, a, b), s);
                            for (int c = 0; c < nc; ++c)
                                acc[c] += double(w) * s[c];
                            wsum += w;
                        }
                    float* o = out.at(x, int(y));
                    if (wsum == 0) { // outside the disc: the nearest rim point's value, so
                        // that bilinear lookups at the rim stay the disc's own
                        const float a = 2 * g.param(float(x)) - 1,
                                    b = 1 - 2 * g.param(float(y));
                        const float k = 0.9999f / std::max(1e-6f, std::sqrt(a * a + b * b));
                        env.sample(probe_direction(cf, probe, k * a, k * b), s);
                        std::copy_n(s, nc, acc);
                        wsum = 1;
                    }
                    for (int c = 0; c < nc; ++c)
                        o[c] = saturated(acc[c] / wsum);
                }
        },
        1, progress);
    return out;
}

Image render_latlong(const Environment& env, Convention conv, Projection proj, int w, int h,
                     int samples, const Progress& progress, Resampling filter)
{
    const TexelGrid gu = texel_grid(cube_frame(conv).centres_on_edges, w);
    const TexelGrid gv = texel_grid(cube_frame(conv).centres_on_edges, h);
    if (samples <= 0)
        samples = latlong_samples(env, conv, w);
    const int n = samples, nc = env.channels();
    if (filter != Resampling::area) { // past a pole the rows continue down the far side
        std::vector<Image> out { like_for_writing(env.proto(), w, h) };
        render_kernel(env, filter, n, out, gu, gv, progress,
                      [&](int, float u, float v) { return latlong_direction(proj, u, v); });
        return std::move(out[0]);
    }
    Image out = like_for_writing(env.proto(), w, h);
    // Each texel's footprint is [i - 0.5, i + 0.5] on the grid (beyond a
    // pole it continues down the far side); sub-sample longitudes are
    // shared by all rows.
    std::vector<float> slon(std::size_t(w) * n), clon(std::size_t(w) * n);
    for (int i = 0; i < w * n; ++i) {
        float lon = float(pi) * (1 - 2 * gu.param(i / n - 0.5f + (i % n + 0.5f) / n));
        slon[i]   = std::sin(lon);
        clon[i]   = std::cos(lon);
    }
    with_channels(nc, [&](auto fixed) {
        constexpr int NC = decltype(fixed)::value;
        parallel_for(
            0, h,
            [&](int64_t y0, int64_t y1) {
                float s[max_channels];
                std::vector<float> sl(n), cl(n), wt(n);
                for (int64_t y = y0; y < y1; ++y) {
                    for (int j = 0; j < n; ++j) {
                        float v = gv.param(float(y) - 0.5f + (j + 0.5f) / n);
                        if (proj == Projection::equirect) {
                            float lat = float(pi) * (0.5f - v);
                            sl[j]     = std::sin(lat);
                            cl[j]     = std::cos(lat);    // < 0 past a pole: the far side
                            wt[j]     = std::fabs(cl[j]); // solid angle per sub-sample
                        } else {
                            sl[j] = std::max(-1.0f, std::min(1.0f, 1 - 2 * v));
                            cl[j] = std::sqrt(1 - sl[j] * sl[j]);
                            wt[j] = 1; // equal-area
                        }
                    }
                    float* row = out.row(int(y));
                    for (int x = 0; x < w; ++x) {
                        // Float sums (fast), in doubles again if they overflow.
                        auto texel = [&](auto* acc) {
                            using Acc = std::remove_pointer_t<decltype(acc)>;
                            std::fill_n(acc, nc, Acc(0));
                            float wsum = 0;
                            for (int j = 0; j < n; ++j) {
                                for (int i = 0; i < n; ++i) {
                                    std::size_t k = std::size_t(x) * n + i;
                                    env.sample_fixed<NC>({ slon[k] * cl[j], sl[j],
                                                           clon[k] * cl[j] },
                                                         s);
                                    for (int c = 0; c < (NC > 0 ? NC : nc); ++c)
                                        acc[c] += Acc(wt[j]) * s[c];
                                    wsum += wt[j];
                                }
                            }
                            if (wsum == 0) { // a pole row with one sample: take it
                                env.sample({ 0, sl[0], 0 }, s);
                                std::copy_n(s, nc, acc);
                                wsum = 1;
                            }
                            return wsum;
                        };
                        area_texel(texel, nc, row + std::size_t(x) * nc);
                    }
                }
            },
            1, progress);
    });
    return out;
}

namespace {

uint32_t bits(float v)
{
    uint32_t u;
    std::memcpy(&u, &v, sizeof u);
    return u;
}

// Where render_cube's samples fall in a plain lat-long (Environment::
// plain_latlong), kept in tables: on a side face (its down the up axis)
// a sample's x depends on its column alone, and its y on the column's
// |(d.x, d.z)|, the same on all four side faces, and on the row's d.y. So
// x is kept by face and column and y by row for the four faces at once:
// about one atan2 per four samples there in place of two. A sample is
// looked up by table only when its direction has its column's and row's
// components bit for bit (and the column's |(d.x, d.z)| is the first side
// face's): the same positions as sample() finds, so the same bytes.
struct LatlongSides {
    int ref      = -1; // the first side face, whose columns the rows use
    bool side[6] = {};
    std::vector<float> x[6];            // by column of sub-samples
    std::vector<uint32_t> dx[6], dz[6]; // the column's d.x and d.z, as bits
    std::vector<float> ref_dx, ref_dz;

    // The y of rows j0 ... j0 + m - 1 of sub-samples (m x span, by row)
    // and each row's d.y (as bits).
    void rows(const Environment& env, const CubeFrame& cf, const std::vector<float>& pos,
              std::size_t j0, int m, uint32_t* dy, float* y) const
    {
        const std::size_t span = pos.size();
        for (std::size_t j = 0; j < std::size_t(m); ++j) {
            const float t  = pos[j0 + j];
            const float up = face_direction(cf, ref, pos[0], t).y;
            dy[j]          = bits(up);
            for (std::size_t i = 0; i < span; ++i) {
                float unused;
                env.latlong_position({ ref_dx[i], up, ref_dz[i] }, unused, y[j * span + i]);
            }
        }
    }
};

LatlongSides latlong_sides(const Environment& env, const CubeFrame& cf,
                           const std::vector<float>& pos)
{
    LatlongSides ls;
    if (!env.plain_latlong())
        return ls;
    auto flat = [](float x, float z) { return std::sqrt(x * x + z * z); };
    for (int f = 0; f < 6; ++f) {
        const FaceFrame& ff = cf.face[f];
        if (!(ff.down.x == 0 && ff.down.z == 0 && ff.right.y == 0 && ff.centre.y == 0))
            continue;
        if (ls.ref < 0)
            ls.ref = f;
        ls.side[f] = true;
        for (std::size_t i = 0; i < pos.size(); ++i) {
            const Vec3 d = face_direction(cf, f, pos[i], pos[0]);
            float x, unused;
            env.latlong_position(d, x, unused);
            if (f == ls.ref)
                ls.ref_dx.push_back(d.x), ls.ref_dz.push_back(d.z);
            // A column whose |(d.x, d.z)| is not the first face's never
            // matches: its d.x is stored as a NaN's bits.
            const bool same = bits(flat(d.x, d.z)) == bits(flat(ls.ref_dx[i], ls.ref_dz[i]));
            ls.x[f].push_back(x);
            ls.dx[f].push_back(same ? bits(d.x) : 0x7fc00001u);
            ls.dz[f].push_back(bits(d.z));
        }
    }
    return ls;
}

} // namespace

std::vector<Image> render_cube(const Environment& env, Convention conv, int n, int samples,
                               const Progress& progress, Resampling filter)
{
    const CubeFrame& cf = cube_frame(conv);
    const TexelGrid g   = texel_grid(cf.centres_on_edges, n);
    if (samples <= 0)
        samples = cube_samples(env, conv, n);
    const int m = samples, nc = env.channels();
    std::vector<Image> faces;
    for (int f = 0; f < 6; ++f)
        faces.push_back(like_for_writing(env.proto(), n, n));
    if (filter != Resampling::area) { // past an edge, on into the neighbouring face
        render_kernel(env, filter, m, faces, g, g, progress,
                      [&](int f, float s, float t) { return face_direction(cf, f, s, t); });
        return faces;
    }
    // Sub-sample positions across each texel's footprint (past the face
    // edge for OpenEXR's edge texels), weighted by solid angle, which on the
    // face plane is proportional to (1 + a^2 + b^2)^(-3/2): the same for
    // every face, so kept by row of texels for all six.
    std::vector<float> pos(std::size_t(n) * m);
    for (int i = 0; i < n * m; ++i)
        pos[i] = g.param(i / m - 0.5f + (i % m + 0.5f) / m);
    const std::size_t span = pos.size(); // sub-samples across a face
    auto weight            = [&](std::size_t i, std::size_t j) {
        const float a = 2 * pos[i] - 1, b = 2 * pos[j] - 1, q = 1 + a * a + b * b;
        return 1 / (q * std::sqrt(q));
    };
    const LatlongSides sides = latlong_sides(env, cf, pos);
    with_channels(nc, [&](auto fixed) {
        constexpr int NC = decltype(fixed)::value;
        parallel_for(
            0, n,
            [&](int64_t y0, int64_t y1) {
                std::vector<float> wt(std::size_t(m) * span), band_y(std::size_t(m) * span);
                std::vector<uint32_t> band_dy(static_cast<std::size_t>(m));
                float s[max_channels];
                for (int64_t y = y0; y < y1; ++y) {
                    const std::size_t j0 = std::size_t(y) * m;
                    for (std::size_t j = 0; j < std::size_t(m); ++j)
                        for (std::size_t i = 0; i < span; ++i)
                            wt[j * span + i] = weight(i, j0 + j);
                    if (sides.ref >= 0)
                        sides.rows(env, cf, pos, j0, m, band_dy.data(), band_y.data());
                    for (int f = 0; f < 6; ++f) {
                        float* row             = faces[std::size_t(f)].row(int(y));
                        const bool tabled      = sides.side[f];
                        const float* col_x     = tabled ? sides.x[f].data() : nullptr;
                        const uint32_t *col_dx = tabled ? sides.dx[f].data() : nullptr,
                                       *col_dz = tabled ? sides.dz[f].data() : nullptr;
                        for (int x = 0; x < n; ++x) {
                            // Float sums (fast), in doubles again if they overflow.
                            auto texel = [&](auto* acc) {
                                using Acc = std::remove_pointer_t<decltype(acc)>;
                                std::fill_n(acc, nc, Acc(0));
                                float wsum = 0;
                                for (std::size_t j = 0; j < std::size_t(m); ++j) {
                                    const float t = pos[j0 + j];
                                    for (std::size_t i = std::size_t(x) * m,
                                                     e = i + std::size_t(m);
                                         i < e; ++i) {
                                        const float w = wt[j * span + i];
                                        const Vec3 d  = face_direction(cf, f, pos[i], t);
                                        if (tabled && bits(d.x) == col_dx[i]
                                            && bits(d.z) == col_dz[i]
                                            && bits(d.y) == band_dy[j])
                                            env.sample_at<NC>(col_x[i], band_y[j * span + i],
                                                              s);
                                        else
                                            env.sample_fixed<NC>(d, s);
                                        for (int c = 0; c < (NC > 0 ? NC : nc); ++c)
                                            acc[c] += Acc(w) * s[c];
                                        wsum += w;
                                    }
                                }
                                return wsum;
                            };
                            area_texel(texel, nc, row + std::size_t(x) * nc);
                        }
                    }
                }
            },
            1, progress);
    });
    return faces;
}

// ---- Cube images ---------------------------------------------------------------

Image cube_image(const std::vector<Image>& faces, Layout layout, Convention conv)
{
    CubeLayout cl = cube_layout(layout, conv);
    const int n   = faces.at(0).width;
    Image out     = like(faces[0], n * cl.cols, n * cl.rows); // zeros off the faces
    for (int f = 0; f < 6; ++f) {
        const Image& face = faces[std::size_t(f)];
        for (int y = 0; y < n; ++y)
            for (int x = 0; x < n; ++x) {
                int sx = cl.rot180[f] ? n - 1 - x : x, sy = cl.rot180[f] ? n - 1 - y : y;
                std::copy_n(face.at(sx, sy), out.channels,
                            out.at(cl.col[f] * n + x, cl.row[f] * n + y));
            }
    }
    return out;
}

} // namespace texkit::env
