#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <limits>
#include <numeric>

#include "texkit/algo/filter/texfilter.h"
#include "texkit/algo/mip/pyramid.h"
#include "texkit/core/error.h"
#include "texkit/core/limits.h"
#include "texkit/core/parallel.h"
#include "texkit/core/sample.h"

#include "exact_area.h"

namespace texkit::tf {

double level_of_detail(const Footprint& f, LodConvention c)
{
    double width;
    switch (c) {
    case LodConvention::williams:
        width = std::sqrt(
            std::max(f.dudx * f.dudx + f.dvdx * f.dvdx, f.dudy * f.dudy + f.dvdy * f.dvdy));
        break;
    case LodConvention::pbrt:
        width = 2
                * std::max({ std::fabs(f.dudx), std::fabs(f.dvdx), std::fabs(f.dudy),
                             std::fabs(f.dvdy) });
        break;
    default:
        width = std::max(
            { std::fabs(f.dudx), std::fabs(f.dvdx), std::fabs(f.dudy), std::fabs(f.dvdy) });
        break;
    }
    return std::log2(std::max(width, 1e-12));
}

// ------------------------------------------------------- wrapped integrals

namespace {

// F(x) = the integral over [0, x] of one wrapped axis of box-reconstructed
// texels, written as sum_k coef[k] * P(pos[k]), P the plain prefix integral
// on [0, n]. Returns the number of terms (at most 3).
struct Terms {
    int count = 0;
    double coef[3], pos[3];
    void add(double c, double p)
    {
        coef[count]  = c;
        pos[count++] = p;
    }
};

Terms wrap_terms(double x, int n, Wrap w)
{
    Terms t;
    if (x >= 0 && x <= n) {
        t.add(1, x);
        return t;
    }
    switch (w) {
    case Wrap::black: t.add(1, x < 0 ? 0 : n); break;
    case Wrap::clamp:
        if (x < 0)
            t.add(x, 1); // x * texel 0 = x * P(1)
        else {
            t.add(1 + (x - n), n); // P(n) + (x - n) (P(n) - P(n-1))
            t.add(-(x - n), n - 1);
        }
        break;
    case Wrap::periodic: {
        double a = std::floor(x / n), r = std::min(std::max(x - a * n, 0.0), double(n));
        t.add(a, n);
        t.add(1, r);
        break;
    }
    case Wrap::mirror: {
        double a = std::floor(x / (2.0 * n));
        double r = std::min(std::max(x - a * 2.0 * n, 0.0), 2.0 * n);
        if (r <= n) {
            t.add(2 * a, n);
            t.add(1, r);
        } else {
            t.add(2 * a + 2, n);
            t.add(-1, 2.0 * n - r);
        }
        break;
    }
    }
    return t;
}

// P(pos) from a prefix array p[0..n] with stride, linear between entries.
inline double prefix_at(const double* p, int n, double pos, std::size_t stride)
{
    int k = int(pos);
    if (k >= n)
        return p[std::size_t(n) * stride];
    double a = p[std::size_t(k) * stride];
    return a + (pos - k) * (p[std::size_t(k + 1) * stride] - a);
}

// x range of convex polygon p at height v: false if the line misses it.
bool span_at(const Vec2* p, int n, double v, double& lo, double& hi)
{
    lo = std::numeric_limits<double>::infinity();
    hi = -lo;
    for (int k = 0; k < n; ++k) {
        Vec2 a = p[k], b = p[(k + 1) % n];
        if ((a.y <= v && b.y >= v) || (b.y <= v && a.y >= v)) {
            double x;
            if (a.y == b.y) {
                lo = std::min({ lo, a.x, b.x });
                hi = std::max({ hi, a.x, b.x });
                continue;
            }
            x  = a.x + (v - a.y) / (b.y - a.y) * (b.x - a.x);
            lo = std::min(lo, x);
            hi = std::max(hi, x);
        }
    }
    return lo <= hi;
}

} // namespace

// ----------------------------------------------------------------- texture

namespace {

struct EwaTable {
    std::vector<float> weights;
    double radius = 1;
};

const EwaTable& ewa_table()
{
    static const EwaTable table = [] {
        EwaTable t;
        t.weights.resize(EWA_TABLE_SIZE);
        const double alpha = 2;
        for (int i = 0; i < EWA_TABLE_SIZE; ++i) {
            double r2    = double(i) / (EWA_TABLE_SIZE - 1);
            t.weights[i] = float(std::exp(-alpha * r2) - std::exp(-alpha));
        }
        // The radius (in pixels) at which the weights have the second moment
        // of the pixel's own box, 1/12 per axis: E[x^2] = E[r^2]/2 over the
        // unit disc, by the midpoint rule.
        double m2 = 0, m0 = 0;
        const int n = 4096;
        for (int i = 0; i < n; ++i) {
            double r = (i + 0.5) / n, w = std::exp(-alpha * r * r) - std::exp(-alpha);
            m0 += w * r;
            m2 += w * r * r * r;
        }
        t.radius = std::sqrt(1.0 / (12.0 * (m2 / m0) / 2));
        return t;
    }();
    return table;
}

} // namespace

const float* ewa_weights()
{
    return ewa_table().weights.data();
}
double ewa_radius()
{
    return ewa_table().radius;
}

Texture::Texture(std::vector<Image> levels, Wrap2D wrap)
    : levels_(std::move(levels)), wrap_(wrap)
{
    if (levels_.empty() || levels_[0].empty())
        throw Error("", "texfilter needs a texture with pixels");
}

void Texture::prepare(FilterKind filter, const AreaTable* sat)
{
    const Image& b = base();
    const int C = b.channels, W = b.width + 1;
    if ((filter == FilterKind::box || filter == FilterKind::exact) && row_prefix_.empty()) {
        row_prefix_.resize(std::size_t(W) * b.height * C);
        parallel_for(
            0, b.height,
            [&](int64_t y0, int64_t y1) {
                for (int64_t y = y0; y < y1; ++y)
                    prefix_row(b.row(int(y)), b.width, C, &row_prefix_[std::size_t(y) * W * C]);
            },
            16);
    }
    const bool area =
        filter == FilterKind::box || filter == FilterKind::sat || filter == FilterKind::exact;
    if (area && mean_.empty()) // their limit for unbounded footprints
        mean_ = channel_means(b);
    if (filter == FilterKind::sat && table_.sums.empty())
        table_ = sat ? *sat : area_table(b);
}

double Texture::row_integral(int row, double x, int c) const
{
    const Image& b  = base();
    const int C     = b.channels;
    const double* p = &row_prefix_[std::size_t(row) * (b.width + 1) * C + c];
    Terms t         = wrap_terms(x, b.width, wrap_.s);
    double s        = 0;
    for (int k = 0; k < t.count; ++k)
        s += t.coef[k] * prefix_at(p, b.width, t.pos[k], C);
    return s;
}

double Texture::table_integral(double x, double y, int c) const
{
    const int W = table_.width + 1, C = table_.channels;
    Terms tx = wrap_terms(x, table_.width, wrap_.s);
    Terms ty = wrap_terms(y, table_.height, wrap_.t);
    double s = 0;
    for (int j = 0; j < ty.count; ++j) {
        // Bilinear in the table is exact: the integral of box texels is
        // bilinear inside each texel.
        double py        = ty.pos[j];
        int y0           = std::min(int(py), table_.height - 1);
        double fy        = py - y0;
        const double* r0 = &table_.sums[std::size_t(y0) * W * C + c];
        const double* r1 = r0 + std::size_t(W) * C;
        for (int i = 0; i < tx.count; ++i) {
            double px  = tx.pos[i];
            int x0     = std::min(int(px), table_.width - 1);
            double fx  = px - x0;
            double top = r0[x0 * C] + fx * (r0[(x0 + 1) * C] - r0[x0 * C]);
            double bot = r1[x0 * C] + fx * (r1[(x0 + 1) * C] - r1[x0 * C]);
            s += ty.coef[j] * tx.coef[i] * (top + fy * (bot - top));
        }
    }
    return s;
}

namespace {

void store(const double* acc, int channels, double scale, float* out)
{
    for (int c = 0; c < channels; ++c)
        out[c] = float(acc[c] * scale);
}

} // namespace

void ellipse_axes(const Footprint& f, double& major, double& minor, Vec2& dir)
{
    double a = f.dudx, b = f.dudy, c = f.dvdx, d = f.dvdy;
    double p = a * a + b * b, q = a * c + b * d, r = c * c + d * d; // J J^T
    double tr = p + r, det = (a * d - b * c) * (a * d - b * c);
    double disc = std::sqrt(std::max(0.0, tr * tr / 4 - det));
    double l1 = tr / 2 + disc, l2 = std::max(0.0, tr / 2 - disc);
    major   = std::sqrt(l1);
    minor   = std::sqrt(l2);
    Vec2 e1 = { q, l1 - p }, e2 = { l1 - r, q };
    Vec2 e     = (e1.x * e1.x + e1.y * e1.y) > (e2.x * e2.x + e2.y * e2.y) ? e1 : e2;
    double len = std::sqrt(e.x * e.x + e.y * e.y);
    dir        = len > 0 ? Vec2 { e.x / len, e.y / len } : Vec2 { 1, 0 };
}

bool Texture::limit(const Footprint& f, float* out) const
{
    // An infinite pre-image (a pixel the horizon crosses): the limit of the
    // mean over ever larger regions, the texture's mean when it tiles, 0
    // when an axis is black. Clamp has no such limit; the margin polygon
    // stands in for it.
    if (!f.unbounded || wrap_.s == Wrap::clamp || wrap_.t == Wrap::clamp)
        return false;
    bool black = wrap_.s == Wrap::black || wrap_.t == Wrap::black;
    for (int c = 0; c < channels(); ++c)
        out[c] = black ? 0.0f : float(mean_[c]);
    return true;
}

long Texture::point(const Footprint& f, float* out) const
{
    fetch(base(), int(std::floor(f.centre.x)), int(std::floor(f.centre.y)), wrap_, out);
    return 1;
}

long Texture::bilinear_at(int level, double u, double v, double* acc, double weight) const
{
    const Image& img = levels_[level];
    const Image& b   = base();
    double x = u * img.width / b.width - 0.5, y = v * img.height / b.height - 0.5;
    double x0 = std::floor(x), y0 = std::floor(y);
    double ax = x - x0, ay = y - y0;
    int ix             = int(std::max(std::min(x0, 1e9), -1e9)),
        iy             = int(std::max(std::min(y0, 1e9), -1e9));
    const double wx[2] = { 1 - ax, ax }, wy[2] = { 1 - ay, ay };
    const int C = img.channels;
    for (int j = 0; j < 2; ++j) {
        int yy = wrap_index(iy + j, img.height, wrap_.t);
        if (yy < 0)
            continue;
        for (int i = 0; i < 2; ++i) {
            int xx = wrap_index(ix + i, img.width, wrap_.s);
            if (xx < 0)
                continue;
            const float* p = img.at(xx, yy);
            double w       = weight * wx[i] * wy[j];
            for (int c = 0; c < C; ++c)
                acc[c] += w * p[c];
        }
    }
    return 4;
}

long Texture::bilinear(const Footprint& f, float* out) const
{
    double acc[max_channels] = {};
    long n                   = bilinear_at(0, f.centre.x, f.centre.y, acc, 1);
    store(acc, channels(), 1, out);
    return n;
}

long Texture::trilinear_at(double lod, double u, double v, double* acc, double weight) const
{
    const int top = int(levels_.size()) - 1;
    lod           = std::min(std::max(lod, 0.0), double(top));
    int l0        = int(std::floor(lod));
    double t      = lod - l0;
    long n        = bilinear_at(l0, u, v, acc, weight * (1 - t));
    if (t > 0 && l0 < top)
        n += bilinear_at(l0 + 1, u, v, acc, weight * t);
    return n;
}

long Texture::mip_nearest(const Footprint& f, LodConvention c, float* out) const
{
    double acc[max_channels] = {};
    const int top            = int(levels_.size()) - 1;
    int level = int(std::lround(std::min(std::max(level_of_detail(f, c), 0.0), double(top))));
    long n    = bilinear_at(level, f.centre.x, f.centre.y, acc, 1);
    store(acc, channels(), 1, out);
    return n;
}

long Texture::trilinear(const Footprint& f, LodConvention c, float* out) const
{
    double acc[max_channels] = {};
    long n = trilinear_at(level_of_detail(f, c), f.centre.x, f.centre.y, acc, 1);
    store(acc, channels(), 1, out);
    return n;
}

long Texture::aniso(const Footprint& f, int max_aniso, float* out) const
{
    double major, minor;
    Vec2 dir;
    ellipse_axes(f, major, minor, dir);
    int probes               = minor > 0 ? int(std::ceil(major / minor - 1e-9)) : max_aniso;
    probes                   = std::min(std::max(probes, 1), max_aniso);
    double lod               = std::log2(std::max(major / probes, 1e-12));
    double acc[max_channels] = {};
    long n                   = 0;
    for (int k = 0; k < probes; ++k) {
        double t = major * ((k + 0.5) / probes - 0.5);
        n += trilinear_at(lod, f.centre.x + t * dir.x, f.centre.y + t * dir.y, acc,
                          1.0 / probes);
    }
    store(acc, channels(), 1, out);
    return n;
}

long Texture::ewa_level(int level, const Footprint& f, double axes[4], double* acc) const
{
    const Image& img = levels_[level];
    const Image& b   = base();
    const double sx = double(img.width) / b.width, sy = double(img.height) / b.height;
    // The ellipse whose semi-axes are the (clamped) derivative axes, in this
    // level's texels, widened by a unit reconstruction filter (Heckbert).
    double ax = axes[0] * sx, ay = axes[1] * sy, bx = axes[2] * sx, by = axes[3] * sy;
    double A = ay * ay + by * by + 1, B = -2 * (ax * ay + bx * by), C = ax * ax + bx * bx + 1;
    double F = A * C - B * B / 4;
    A /= F;
    B /= F;
    C /= F;
    double det = A * C - B * B / 4;
    double ex = std::sqrt(C / det), ey = std::sqrt(A / det);
    double u = f.centre.x * sx, v = f.centre.y * sy;
    long x0 = long(std::ceil(u - ex - 0.5)), x1 = long(std::floor(u + ex - 0.5));
    long y0 = long(std::ceil(v - ey - 0.5)), y1 = long(std::floor(v + ey - 0.5));
    const float* lut             = ewa_weights();
    const int NC                 = img.channels;
    double sum[max_channels + 1] = {};
    double wsum                  = 0;
    for (long j = y0; j <= y1; ++j) {
        int yy    = wrap_index(int(j), img.height, wrap_.t);
        double dy = j + 0.5 - v;
        for (long i = x0; i <= x1; ++i) {
            double dx = i + 0.5 - u;
            double r2 = A * dx * dx + B * dx * dy + C * dy * dy;
            if (r2 >= 1)
                continue;
            double w = lut[int(r2 * (EWA_TABLE_SIZE - 1))];
            wsum += w;
            int xx = wrap_index(int(i), img.width, wrap_.s);
            if (xx < 0 || yy < 0)
                continue; // black outside: weight counted, value 0
            const float* p = img.at(xx, yy);
            for (int c = 0; c < NC; ++c)
                sum[c] += w * p[c];
        }
    }
    long reads = (x1 - x0 + 1) * (y1 - y0 + 1);
    if (!(wsum > 0))
        return reads;
    for (int c = 0; c < NC; ++c)
        acc[c] = sum[c] / wsum;
    return reads;
}

long Texture::ewa(const Footprint& f, int max_aniso, float* out) const
{
    double major, minor;
    Vec2 dir;
    ellipse_axes(f, major, minor, dir);
    // Greene & Heckbert on the pyramid (as pbrt does it): the minor axis
    // is widened until the eccentricity is at most max_aniso, and picks the
    // level, so the texels visited stay bounded however far away the pixel.
    // Pixel radius ewa_radius() (0.78): the Gaussian then has the second
    // moments of the pixel square (pbrt uses radius 1, which blurs more).
    major *= ewa_radius();
    minor *= ewa_radius();
    minor = std::max(minor, major / max_aniso);
    // A footprint larger than the whole texture (by a horizon) is shrunk to
    // it: the top level already averages everything, and the ellipse then
    // covers at most max_aniso texels there.
    const int top      = int(levels_.size()) - 1;
    const double whole = std::max(base().width, base().height);
    if (minor > whole) {
        major *= whole / minor;
        minor = whole;
    }
    double axes[4] = { dir.x * major, dir.y * major, -dir.y * minor, dir.x * minor };
    double lod     = std::min(std::max(std::log2(std::max(minor, 1e-12)), 0.0), double(top));
    int l0         = int(std::floor(lod));
    double t       = lod - l0;
    const int C    = channels();
    double a[max_channels] = {}, b[max_channels] = {};
    long n = ewa_level(l0, f, axes, a);
    if (t > 0 && l0 < top) {
        n += ewa_level(l0 + 1, f, axes, b);
        for (int c = 0; c < C; ++c)
            a[c] = (1 - t) * a[c] + t * b[c];
    }
    store(a, C, 1, out);
    return n;
}

long Texture::box(const Footprint& f, float* out) const
{
    // Catmull: the plain mean of the texels whose centres the pre-image holds.
    if (limit(f, out))
        return 0;
    const Image& b           = base();
    const int C              = b.channels;
    double acc[max_channels] = {};
    double count             = 0;
    long reads               = 0;
    const Bounds bb          = bounds(f);
    const double vmin = bb.v0, vmax = bb.v1;
    if (f.corners >= 3)
        for (double j = std::ceil(vmin - 0.5); j + 0.5 <= vmax; ++j) {
            double lo, hi;
            if (!span_at(f.polygon, f.corners, j + 0.5, lo, hi))
                continue;
            double i0 = std::ceil(lo - 0.5), i1 = std::floor(hi - 0.5);
            if (i1 < i0)
                continue;
            count += i1 - i0 + 1;
            reads += 2;
            int row = wrap_index(int(j), b.height, wrap_.t);
            if (row < 0)
                continue;
            for (int c = 0; c < C; ++c)
                acc[c] += row_integral(row, i1 + 1, c) - row_integral(row, i0, c);
        }
    if (count == 0)
        return point(f, out);
    store(acc, C, 1 / count, out);
    return reads;
}

long Texture::sat(const Footprint& f, float* out) const
{
    // Crow: the mean over the pre-image's bounding rectangle.
    if (limit(f, out))
        return 0;
    const Bounds b  = bounds(f);
    const double u0 = b.u0, u1 = b.u1, v0 = b.v0, v1 = b.v1;
    double area = (u1 - u0) * (v1 - v0);
    if (f.corners < 3 || !(area > 1e-12))
        return point(f, out);
    const int C = channels();
    for (int c = 0; c < C; ++c) {
        double s = table_integral(u1, v1, c) - table_integral(u0, v1, c)
                   - table_integral(u1, v0, c) + table_integral(u0, v0, c);
        out[c] = float(s / area);
    }
    return 16;
}

long Texture::exact(const Footprint& f, float* out) const
{
    // Feibush, Levoy & Cook: every texel weighted by the exact area of it
    // inside the pre-image. Row by row: texels wholly inside come from the
    // row's prefix sums, the ones the boundary crosses from CGAL.
    const Image& b = base();
    const int C    = b.channels;
    if (limit(f, out))
        return 0;
    double area = f.corners >= 3 ? polygon_area(f.polygon, f.corners) : 0;
    if (!(area > 1e-12))
        return point(f, out);
    ExactOverlap overlap(f.polygon, f.corners);
    const Bounds bb   = bounds(f);
    const double vmin = bb.v0, vmax = bb.v1;
    double acc[max_channels] = {};
    long reads               = 0;
    double j0 = std::floor(vmin), j1 = std::ceil(vmax);
    if (wrap_.t == Wrap::black) {
        j0 = std::max(j0, 0.0);
        j1 = std::min(j1, double(b.height));
    }
    for (double j = j0; j < j1; ++j) {
        int row = wrap_index(int(j), b.height, wrap_.t);
        if (row < 0)
            continue;
        // The band's extent, and the columns wholly inside it.
        double lo_t, hi_t, lo_b, hi_b;
        double top = std::max(j, vmin), bottom = std::min(j + 1, vmax);
        bool has_t = span_at(f.polygon, f.corners, top, lo_t, hi_t);
        bool has_b = span_at(f.polygon, f.corners, bottom, lo_b, hi_b);
        if (!has_t && !has_b)
            continue;
        double umin = std::min(has_t ? lo_t : hi_b, has_b ? lo_b : lo_t);
        double umax = std::max(has_t ? hi_t : hi_b, has_b ? hi_b : hi_t);
        for (int k = 0; k < f.corners; ++k)
            if (f.polygon[k].y > j && f.polygon[k].y < j + 1) {
                umin = std::min(umin, f.polygon[k].x);
                umax = std::max(umax, f.polygon[k].x);
            }
        double full0 = 0, full1 = 0; // whole columns [full0, full1)
        if (j >= vmin && j + 1 <= vmax && has_t && has_b) {
            full0 = std::ceil(std::max(lo_t, lo_b));
            full1 = std::floor(std::min(hi_t, hi_b));
        }
        double first = std::floor(umin), last = std::ceil(umax);
        if (wrap_.s == Wrap::black) {
            first = std::max(first, 0.0);
            last  = std::min(last, double(b.width));
        }
        auto partial = [&](double i) {
            int col = wrap_index(int(i), b.width, wrap_.s);
            if (col < 0)
                return;
            double a = overlap.texel(long(i), long(j));
            ++reads;
            if (a > 0) {
                const float* p = b.at(col, row);
                for (int c = 0; c < C; ++c)
                    acc[c] += a * p[c];
            }
        };
        if (full1 > full0) {
            for (double i = first; i < std::min(full0, last); ++i)
                partial(i);
            for (double i = std::max(full1, first); i < last; ++i)
                partial(i);
            for (int c = 0; c < C; ++c)
                acc[c] += row_integral(row, full1, c) - row_integral(row, full0, c);
            reads += 2;
        } else {
            for (double i = first; i < last; ++i)
                partial(i);
        }
    }
    store(acc, C, 1 / area, out);
    return reads;
}

} // namespace texkit::tf
