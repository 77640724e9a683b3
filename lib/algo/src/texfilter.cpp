#include "texkit/algo/texfilter.h"

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <limits>
#include <numeric>

#include "exact_area.h"
#include "texkit/core/error.h"
#include "texkit/core/parallel.h"
#include "texkit/algo/pyramid.h"
#include "texkit/core/sample.h"

namespace texkit::tf {

// ---------------------------------------------------------------- geometry

Vec2 Mat3::apply(Vec2 p) const
{
    double x = m[0][0] * p.x + m[0][1] * p.y + m[0][2];
    double y = m[1][0] * p.x + m[1][1] * p.y + m[1][2];
    double w = m[2][0] * p.x + m[2][1] * p.y + m[2][2];
    return { x / w, y / w };
}

Mat3 multiply(const Mat3& a, const Mat3& b)
{
    Mat3 r;
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) {
            double s = 0;
            for (int k = 0; k < 3; ++k)
                s += a.m[i][k] * b.m[k][j];
            r.m[i][j] = s;
        }
    return r;
}

Mat3 inverse(const Mat3& a)
{
    const auto& m = a.m;
    double c00 = m[1][1] * m[2][2] - m[1][2] * m[2][1];
    double c01 = m[1][2] * m[2][0] - m[1][0] * m[2][2];
    double c02 = m[1][0] * m[2][1] - m[1][1] * m[2][0];
    double det = m[0][0] * c00 + m[0][1] * c01 + m[0][2] * c02;
    double scale = 0;
    for (const auto& row : m)
        for (double v : row)
            scale = std::max(scale, std::fabs(v));
    if (!(std::fabs(det) > 1e-14 * scale * scale * scale))
        throw usage_error("the warp is degenerate (it maps the texture onto a line)");
    Mat3 r;
    r.m[0][0] = c00 / det;
    r.m[1][0] = c01 / det;
    r.m[2][0] = c02 / det;
    r.m[0][1] = (m[0][2] * m[2][1] - m[0][1] * m[2][2]) / det;
    r.m[1][1] = (m[0][0] * m[2][2] - m[0][2] * m[2][0]) / det;
    r.m[2][1] = (m[0][1] * m[2][0] - m[0][0] * m[2][1]) / det;
    r.m[0][2] = (m[0][1] * m[1][2] - m[0][2] * m[1][1]) / det;
    r.m[1][2] = (m[0][2] * m[1][0] - m[0][0] * m[1][2]) / det;
    r.m[2][2] = (m[0][0] * m[1][1] - m[0][1] * m[1][0]) / det;
    return r;
}

Mat3 homography_from_quad(double w, double h, const std::array<Vec2, 4>& q)
{
    // Heckbert (1989): the unit square's corners in cyclic order go to
    // p0 = q[0] (0,0), p1 = q[1] (1,0), p2 = q[3] (1,1), p3 = q[2] (0,1).
    const Vec2 p0 = q[0], p1 = q[1], p2 = q[3], p3 = q[2];
    auto cross = [](Vec2 a, Vec2 b, Vec2 c) {
        return (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x);
    };
    double extent = 0;
    for (const Vec2& p : q)
        extent = std::max({ extent, std::fabs(p.x - p0.x), std::fabs(p.y - p0.y) });
    const Vec2 ring[4] = { p0, p1, p2, p3 };
    for (int k = 0; k < 4; ++k)
        if (!(std::fabs(cross(ring[k], ring[(k + 1) % 4], ring[(k + 2) % 4]))
              > 1e-9 * extent * extent))
            throw usage_error("--quad: three of the four points are on one line");
    double sx = p0.x - p1.x + p2.x - p3.x, sy = p0.y - p1.y + p2.y - p3.y;
    double dx1 = p1.x - p2.x, dx2 = p3.x - p2.x, dy1 = p1.y - p2.y, dy2 = p3.y - p2.y;
    double den = dx1 * dy2 - dx2 * dy1;
    double g = (sx * dy2 - dx2 * sy) / den;
    double hh = (dx1 * sy - sx * dy1) / den;
    Mat3 unit;
    unit.m[0][0] = p1.x - p0.x + g * p1.x;
    unit.m[0][1] = p3.x - p0.x + hh * p3.x;
    unit.m[0][2] = p0.x;
    unit.m[1][0] = p1.y - p0.y + g * p1.y;
    unit.m[1][1] = p3.y - p0.y + hh * p3.y;
    unit.m[1][2] = p0.y;
    unit.m[2][0] = g;
    unit.m[2][1] = hh;
    unit.m[2][2] = 1;
    Mat3 texels;  // texel position -> unit square
    texels.m[0][0] = 1 / w;
    texels.m[1][1] = 1 / h;
    Mat3 r = multiply(unit, texels);
    // The quad's own corners must be in front of the camera: W > 0 at the
    // texture centre (a self-crossing --quad fails here).
    for (const Vec2 t : { Vec2{ 0, 0 }, Vec2{ w, 0 }, Vec2{ 0, h }, Vec2{ w, h } })
        if (!(r.m[2][0] * t.x + r.m[2][1] * t.y + r.m[2][2] > 0))
            throw usage_error("--quad: the four points do not form a convex "
                              "quadrilateral (list them as the images of the "
                              "corners (0,0) (w,0) (0,h) (w,h))");
    return r;
}

namespace {

// Sutherland-Hodgman: the part of polygon p (n corners) where
// a*x + b*y + c >= 0.
int clip_half_plane(const Vec2* p, int n, double a, double b, double c, Vec2* out)
{
    int m = 0;
    for (int k = 0; k < n; ++k) {
        const Vec2 s = p[k], e = p[(k + 1) % n];
        double ds = a * s.x + b * s.y + c, de = a * e.x + b * e.y + c;
        if (ds >= 0)
            out[m++] = s;
        if ((ds >= 0) != (de >= 0)) {
            double t = ds / (ds - de);
            out[m++] = { s.x + t * (e.x - s.x), s.y + t * (e.y - s.y) };
        }
    }
    return m;
}

double polygon_area(const Vec2* p, int n)
{
    double twice = 0;
    for (int k = 0; k < n; ++k) {
        const Vec2 a = p[k], b = p[(k + 1) % n];
        twice += a.x * b.y - b.x * a.y;
    }
    return std::fabs(twice) * 0.5;
}

Vec2 polygon_centroid(const Vec2* p, int n)
{
    double cx = 0, cy = 0, twice = 0;
    for (int k = 0; k < n; ++k) {
        const Vec2 a = p[k], b = p[(k + 1) % n];
        double c = a.x * b.y - b.x * a.y;
        twice += c;
        cx += (a.x + b.x) * c;
        cy += (a.y + b.y) * c;
    }
    if (twice == 0)
        return p[0];
    return { cx / (3 * twice), cy / (3 * twice) };
}

}  // namespace

PerspectiveWarp::PerspectiveWarp(const Mat3& h) : to_texture_(inverse(h))
{
    // to_texture_ is the true inverse, so its third output is 1/W: points
    // in front of the camera (W > 0, the texture's own side) have q > 0.
    // Points closer than HORIZON_MARGIN pixels to the horizon q = 0 are cut.
    double g0 = to_texture_.m[2][0], g1 = to_texture_.m[2][1];
    margin_ = HORIZON_MARGIN * std::sqrt(g0 * g0 + g1 * g1);
}

Footprint PerspectiveWarp::at(Vec2 s) const
{
    const auto& g = to_texture_.m;
    Footprint f;
    double q = g[2][0] * s.x + g[2][1] * s.y + g[2][2];
    double u = (g[0][0] * s.x + g[0][1] * s.y + g[0][2]) / q;
    double v = (g[1][0] * s.x + g[1][1] * s.y + g[1][2]) / q;
    f.centre = { u, v };
    f.dudx   = (g[0][0] - u * g[2][0]) / q;
    f.dudy   = (g[0][1] - u * g[2][1]) / q;
    f.dvdx   = (g[1][0] - v * g[2][0]) / q;
    f.dvdy   = (g[1][1] - v * g[2][1]) / q;
    return f;
}

Footprint PerspectiveWarp::footprint(int x, int y) const
{
    const auto& g = to_texture_.m;
    const Vec2 square[4] = { { double(x), double(y) }, { x + 1.0, double(y) },
                             { x + 1.0, y + 1.0 }, { double(x), y + 1.0 } };
    Vec2 front[6], kept[6];
    const double a = g[2][0], b = g[2][1], c = g[2][2];  // q, > 0 in front
    int nf = clip_half_plane(square, 4, a, b, c, front);
    double coverage = nf >= 3 ? polygon_area(front, nf) : 0;
    if (!(coverage > 1e-9))
        return Footprint();
    // Whole: every corner at least the margin in front of the horizon.
    bool whole = true;
    for (const Vec2& p : square)
        whole = whole && a * p.x + b * p.y + c >= margin_;
    int n = whole ? 4 : clip_half_plane(front, nf, a, b, c - margin_, kept);
    if (whole)
        std::copy(square, square + 4, kept);
    bool has_kept = n >= 3 && polygon_area(kept, n) > 1e-12;
    Footprint f = at(whole ? Vec2{ x + 0.5, y + 0.5 }
                           : polygon_centroid(has_kept ? kept : front, has_kept ? n : nf));
    f.coverage  = std::min(coverage, 1.0);
    f.unbounded = !whole;
    f.corners   = has_kept ? n : 0;
    for (int k = 0; k < f.corners; ++k)
        f.polygon[k] = to_texture_.apply(kept[k]);
    return f;
}

Mat3 plane_scene(const Camera& cam, int tw, int th, int ow, int oh)
{
    if (!(cam.height > 0))
        throw usage_error("--camera: the height must be above 0");
    if (!(cam.fov > 0 && cam.fov < 180))
        throw usage_error("--camera: the field of view must be between 0 and 180 degrees");
    if (!(cam.tilt > -90 && cam.tilt < 90))
        throw usage_error("--camera: the tilt must be between -90 and 90 degrees");
    const double pi = 3.14159265358979323846;
    if (!(cam.tilt + cam.fov / 2 > 0))
        throw usage_error("--camera: the camera looks above the horizon and sees no "
                          "ground (tilt it down: tilt + fov/2 must be above 0)");
    double p = cam.tilt * pi / 180, f = (oh / 2.0) / std::tan(cam.fov * pi / 360);
    // Ground coordinates in texture widths: X to the right, Z forward.
    // X = s/w - 1/2, Z = (h - t)/w, each a row (ds, dt, 1) of coefficients.
    const double X[3] = { 1.0 / tw, 0, -0.5 };
    const double Z[3] = { 0, -1.0 / tw, double(th) / tw };
    double xc[3], yc[3], zc[3];
    for (int k = 0; k < 3; ++k) {
        xc[k] = X[k];
        yc[k] = Z[k] * std::sin(p) - (k == 2 ? cam.height * std::cos(p) : 0);
        zc[k] = Z[k] * std::cos(p) + (k == 2 ? cam.height * std::sin(p) : 0);
    }
    Mat3 m;
    for (int k = 0; k < 3; ++k) {
        m.m[0][k] = ow / 2.0 * zc[k] + f * xc[k];
        m.m[1][k] = oh / 2.0 * zc[k] - f * yc[k];
        m.m[2][k] = zc[k];
    }
    return m;
}

UVMapWarp::UVMapWarp(const Image& uv, int tw, int th) : uv_(uv), sx_(tw), sy_(th)
{
    // u and v by name (u/U, v/V, also as a layer's last part: uv.u), else
    // the first two channels that are not alpha (an EXR's channels come
    // sorted, so a UV pass with alpha reads as A, u, v).
    auto named = [&](char lower) {
        for (int c = 0; c < uv.channels; ++c) {
            const std::string& n = uv.channel_names[c];
            std::size_t dot = n.rfind('.');
            std::string last = dot == std::string::npos ? n : n.substr(dot + 1);
            if (last.size() == 1 && std::tolower(static_cast<unsigned char>(last[0])) == lower)
                return c;
        }
        return -1;
    };
    u_ = named('u');
    v_ = named('v');
    if (u_ < 0 || v_ < 0) {
        std::vector<int> plain;
        for (int c = 0; c < uv.channels; ++c)
            if (c != uv.alpha_channel)
                plain.push_back(c);
        if (plain.size() < 2)
            throw Error("", "the --uvmap image needs two channels, u and v");
        u_ = plain[0];
        v_ = plain[1];
    }
    // Infinite or NaN coordinates have no texel to show: refuse them
    // rather than render them as nothing.
    for (int y = 0; y < uv.height; ++y)
        for (int x = 0; x < uv.width; ++x) {
            const float* p = uv.at(x, y);
            if (uv.alpha_channel >= 0 && !(p[uv.alpha_channel] > 0))
                continue;
            if (!std::isfinite(p[u_]) || !std::isfinite(p[v_]))
                throw Error("", "the UV image has a non-finite u or v at pixel ("
                                    + std::to_string(x) + ", " + std::to_string(y)
                                    + "); texture coordinates must be finite");
        }
}

bool UVMapWarp::valid(int x, int y) const
{
    if (x < 0 || y < 0 || x >= uv_.width || y >= uv_.height)
        return false;
    const float* p = uv_.at(x, y);
    if (uv_.alpha_channel >= 0 && !(p[uv_.alpha_channel] > 0))
        return false;
    return std::isfinite(p[u_]) && std::isfinite(p[v_]);
}

Vec2 UVMapWarp::texel(int x, int y) const
{
    const float* p = uv_.at(x, y);
    return { p[u_] * sx_, (1.0 - p[v_]) * sy_ };
}

Footprint UVMapWarp::footprint(int x, int y) const
{
    Footprint f;
    if (!valid(x, y))
        return f;
    Vec2 c = texel(x, y);
    auto derivative = [&](int dx, int dy, double& du, double& dv) {
        bool a = valid(x - dx, y - dy), b = valid(x + dx, y + dy);
        Vec2 lo = a ? texel(x - dx, y - dy) : c, hi = b ? texel(x + dx, y + dy) : c;
        double span = (a ? 1 : 0) + (b ? 1 : 0);
        du = span > 0 ? (hi.x - lo.x) / span : 0;
        dv = span > 0 ? (hi.y - lo.y) / span : 0;
    };
    derivative(1, 0, f.dudx, f.dvdx);
    derivative(0, 1, f.dudy, f.dvdy);
    f.centre   = c;
    f.coverage = 1;
    // The parallelogram the Jacobian maps the pixel square to.
    const double sx[4] = { -0.5, 0.5, 0.5, -0.5 }, sy[4] = { -0.5, -0.5, 0.5, 0.5 };
    f.corners = 4;
    for (int k = 0; k < 4; ++k)
        f.polygon[k] = { c.x + sx[k] * f.dudx + sy[k] * f.dudy,
                         c.y + sx[k] * f.dvdx + sy[k] * f.dvdy };
    return f;
}

Bounds bounds(const Footprint& f)
{
    Bounds b;
    if (f.corners < 1)
        return b;
    b.u0 = b.u1 = f.polygon[0].x;
    b.v0 = b.v1 = f.polygon[0].y;
    for (int k = 1; k < f.corners; ++k) {
        b.u0 = std::min(b.u0, f.polygon[k].x);
        b.u1 = std::max(b.u1, f.polygon[k].x);
        b.v0 = std::min(b.v0, f.polygon[k].y);
        b.v1 = std::max(b.v1, f.polygon[k].y);
    }
    return b;
}

// ----------------------------------------------------------------- names

namespace {

const std::pair<const char*, FilterKind> filter_names[] = {
    { "point", FilterKind::point },         { "bilinear", FilterKind::bilinear },
    { "box", FilterKind::box },             { "mip-nearest", FilterKind::mip_nearest },
    { "trilinear", FilterKind::trilinear }, { "sat", FilterKind::sat },
    { "aniso", FilterKind::aniso },         { "ewa", FilterKind::ewa },
    { "exact", FilterKind::exact },
};

}  // namespace

Footprint bound_footprint(Footprint f, int width, int height, Wrap2D wrap, bool shrink)
{
    if (shrink && !f.unbounded && f.corners >= 3) {
        const Bounds b = bounds(f);
        double s = std::min({ 1.0, width / std::max(b.u1 - b.u0, 1e-300),
                              height / std::max(b.v1 - b.v0, 1e-300) });
        if (s < 1) {
            for (int k = 0; k < f.corners; ++k)
                f.polygon[k] = { f.centre.x + (f.polygon[k].x - f.centre.x) * s,
                                 f.centre.y + (f.polygon[k].y - f.centre.y) * s };
            f.dudx *= s;
            f.dudy *= s;
            f.dvdx *= s;
            f.dvdy *= s;
        }
    }
    // The shift along one axis: whole periods, or whole texels to the edge.
    auto shift = [&](double c, double lo, double hi, int n, Wrap w) {
        switch (w) {
        case Wrap::periodic: return -std::floor(c / n) * n;
        case Wrap::mirror: return -std::floor(c / (2.0 * n)) * 2.0 * n;
        default:
            if (f.corners >= 3 ? lo > n : c > n)
                return -std::floor((f.corners >= 3 ? lo : c) - n);
            if (f.corners >= 3 ? hi < 0 : c < 0)
                return std::floor(-(f.corners >= 3 ? hi : c));
            return 0.0;
        }
    };
    const Bounds b = f.corners >= 1 ? bounds(f) : Bounds{};
    const double du = shift(f.centre.x, b.u0, b.u1, width, wrap.s);
    const double dv = shift(f.centre.y, b.v0, b.v1, height, wrap.t);
    if (du != 0 || dv != 0) {
        f.centre = { f.centre.x + du, f.centre.y + dv };
        for (int k = 0; k < f.corners; ++k)
            f.polygon[k] = { f.polygon[k].x + du, f.polygon[k].y + dv };
    }
    return f;
}

FilterKind parse_filter_kind(const std::string& n)
{
    for (const auto& p : filter_names)
        if (n == p.first)
            return p.second;
    throw usage_error("unknown filter '" + n
                      + "' (use point, bilinear, box, mip-nearest, trilinear, sat, "
                        "aniso, ewa or exact)");
}

const char* filter_kind_name(FilterKind f)
{
    for (const auto& p : filter_names)
        if (f == p.second)
            return p.first;
    return "?";
}

LodConvention parse_lod_convention(const std::string& n)
{
    if (n == "williams")
        return LodConvention::williams;
    if (n == "pbrt")
        return LodConvention::pbrt;
    if (n == "oiio")
        return LodConvention::oiio;
    throw usage_error("unknown --lod-convention '" + n + "' (use williams, pbrt or oiio)");
}

double level_of_detail(const Footprint& f, LodConvention c)
{
    double width;
    switch (c) {
    case LodConvention::williams:
        width = std::sqrt(std::max(f.dudx * f.dudx + f.dvdx * f.dvdx,
                                   f.dudy * f.dudy + f.dvdy * f.dvdy));
        break;
    case LodConvention::pbrt:
        width = 2 * std::max({ std::fabs(f.dudx), std::fabs(f.dvdx), std::fabs(f.dudy),
                               std::fabs(f.dvdy) });
        break;
    default:
        width = std::max({ std::fabs(f.dudx), std::fabs(f.dvdx), std::fabs(f.dudy),
                           std::fabs(f.dvdy) });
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
        coef[count] = c;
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
            t.add(x, 1);  // x * texel 0 = x * P(1)
        else {
            t.add(1 + (x - n), n);  // P(n) + (x - n) (P(n) - P(n-1))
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
            x = a.x + (v - a.y) / (b.y - a.y) * (b.x - a.x);
            lo = std::min(lo, x);
            hi = std::max(hi, x);
        }
    }
    return lo <= hi;
}

}  // namespace

// ------------------------------------------------------------------ tables

namespace {

// out[0..width] (x C channels): the running sums of one row of texels,
// out[0] = 0.
void prefix_row(const float* in, int width, int C, double* out)
{
    for (int c = 0; c < C; ++c)
        out[c] = 0;
    for (int x = 0; x < width; ++x)
        for (int c = 0; c < C; ++c)
            out[(x + 1) * C + c] = out[x * C + c] + in[x * C + c];
}

AreaTable zero_table(int width, int height, int channels)
{
    AreaTable t;
    t.width    = width;
    t.height   = height;
    t.channels = channels;
    t.sums.assign(std::size_t(width + 1) * (height + 1) * channels, 0.0);
    return t;
}

}  // namespace

AreaTable area_table(const Image& img)
{
    AreaTable t = zero_table(img.width, img.height, img.channels);
    const int W = img.width + 1, C = img.channels;
    // Row prefix sums in parallel, then the columns, in a fixed order.
    parallel_for(0, img.height, [&](int64_t y0, int64_t y1) {
        for (int64_t y = y0; y < y1; ++y)
            prefix_row(img.row(int(y)), img.width, C, &t.sums[std::size_t(y + 1) * W * C]);
    }, 16);
    parallel_for(0, int64_t(W) * C, [&](int64_t i0, int64_t i1) {
        for (int y = 1; y <= img.height; ++y) {
            double* row = &t.sums[std::size_t(y) * W * C];
            const double* above = row - std::size_t(W) * C;
            for (int64_t i = i0; i < i1; ++i)
                row[i] += above[i];
        }
    }, 256);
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
                auto at = [&](int x, int y) { return t.sums[(std::size_t(y) * W + x) * C + c]; };
                double got = (at(x1, y1) - at(x0, y1) - at(x1, y0) + at(x0, y0)) / area;
                double mean = want[(by * 4 + bx) * C + c] / area;
                if (!(std::fabs(mean - got) <= 1e-3 * std::max(1.0, std::fabs(mean))))
                    throw Error(name, "does not sum this texture's values (a box mean is "
                                          + std::to_string(got) + ", the texture's "
                                          + std::to_string(mean)
                                          + "); make it with mksat from this texture, and "
                                            "for an 8-bit or 16-bit texture give texfilter "
                                            "--colorspace linear (mksat sums the stored "
                                            "values)");
            }
        }
}

void check_table_size(int w, int h, int channels, const Image& tex, const std::string& name)
{
    if (w != tex.width || h != tex.height || channels < tex.channels)
        throw Error(name, "is a " + std::to_string(w) + "x" + std::to_string(h)
                              + " table of " + std::to_string(channels)
                              + " channels; the texture is " + std::to_string(tex.width) + "x"
                              + std::to_string(tex.height) + " with "
                              + std::to_string(tex.channels) + " channels");
}

}  // namespace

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
        double* out = &t.sums[(std::size_t(y + 1) * W + 1) * C];
        for (int x = 0; x < tex.width; ++x)
            for (int c = 0; c < C; ++c)
                out[x * C + c] = double(in[x * sat.channels + c])
                                 + double(x + 1) * double(y + 1) * offset[c];
    }
    check_table(t, tex, name);
    return t;
}

AreaTable area_table_from_uint32(const std::vector<uint32_t>& table, int w, int h,
                                 int channels, double code_max, const Image& tex,
                                 const std::string& name)
{
    check_table_size(w, h, channels, tex, name);
    AreaTable t = zero_table(w, h, tex.channels);
    const int W = w + 1, C = tex.channels;
    auto S = [&](int x, int y, int c) -> uint32_t {
        return x < 0 || y < 0 ? 0u : table[(std::size_t(y) * w + x) * channels + c];
    };
    for (int y = 0; y < h; ++y) {
        double* row = &t.sums[std::size_t(y + 1) * W * C];
        const double* above = row - std::size_t(W) * C;
        for (int c = 0; c < C; ++c) {
            double run = 0;
            for (int x = 0; x < w; ++x) {
                // Wrap-around arithmetic: the code comes out exact.
                uint32_t code = S(x, y, c) - S(x - 1, y, c) - S(x, y - 1, c) + S(x - 1, y - 1, c);
                run += code / code_max;
                row[(x + 1) * C + c] = above[(x + 1) * C + c] + run;
            }
        }
    }
    check_table(t, tex, name);
    return t;
}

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
            double r2 = double(i) / (EWA_TABLE_SIZE - 1);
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

}  // namespace

const float* ewa_weights() { return ewa_table().weights.data(); }
double ewa_radius() { return ewa_table().radius; }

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
        parallel_for(0, b.height, [&](int64_t y0, int64_t y1) {
            for (int64_t y = y0; y < y1; ++y)
                prefix_row(b.row(int(y)), b.width, C, &row_prefix_[std::size_t(y) * W * C]);
        }, 16);
    }
    const bool area = filter == FilterKind::box || filter == FilterKind::sat
                      || filter == FilterKind::exact;
    if (area && mean_.empty())  // their limit for unbounded footprints
        mean_ = channel_means(b);
    if (filter == FilterKind::sat && table_.sums.empty())
        table_ = sat ? *sat : area_table(b);
}

double Texture::row_integral(int row, double x, int c) const
{
    const Image& b = base();
    const int C = b.channels;
    const double* p = &row_prefix_[std::size_t(row) * (b.width + 1) * C + c];
    Terms t = wrap_terms(x, b.width, wrap_.s);
    double s = 0;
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
        double py = ty.pos[j];
        int y0 = std::min(int(py), table_.height - 1);
        double fy = py - y0;
        const double* r0 = &table_.sums[std::size_t(y0) * W * C + c];
        const double* r1 = r0 + std::size_t(W) * C;
        for (int i = 0; i < tx.count; ++i) {
            double px = tx.pos[i];
            int x0 = std::min(int(px), table_.width - 1);
            double fx = px - x0;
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

}  // namespace

void ellipse_axes(const Footprint& f, double& major, double& minor, Vec2& dir)
{
    double a = f.dudx, b = f.dudy, c = f.dvdx, d = f.dvdy;
    double p = a * a + b * b, q = a * c + b * d, r = c * c + d * d;  // J J^T
    double tr = p + r, det = (a * d - b * c) * (a * d - b * c);
    double disc = std::sqrt(std::max(0.0, tr * tr / 4 - det));
    double l1 = tr / 2 + disc, l2 = std::max(0.0, tr / 2 - disc);
    major = std::sqrt(l1);
    minor = std::sqrt(l2);
    Vec2 e1 = { q, l1 - p }, e2 = { l1 - r, q };
    Vec2 e = (e1.x * e1.x + e1.y * e1.y) > (e2.x * e2.x + e2.y * e2.y) ? e1 : e2;
    double len = std::sqrt(e.x * e.x + e.y * e.y);
    dir = len > 0 ? Vec2{ e.x / len, e.y / len } : Vec2{ 1, 0 };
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
    const Image& b = base();
    double x = u * img.width / b.width - 0.5, y = v * img.height / b.height - 0.5;
    double x0 = std::floor(x), y0 = std::floor(y);
    double ax = x - x0, ay = y - y0;
    int ix = int(std::max(std::min(x0, 1e9), -1e9)), iy = int(std::max(std::min(y0, 1e9), -1e9));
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
            double w = weight * wx[i] * wy[j];
            for (int c = 0; c < C; ++c)
                acc[c] += w * p[c];
        }
    }
    return 4;
}

long Texture::bilinear(const Footprint& f, float* out) const
{
    double acc[64] = {};
    long n = bilinear_at(0, f.centre.x, f.centre.y, acc, 1);
    store(acc, channels(), 1, out);
    return n;
}

long Texture::trilinear_at(double lod, double u, double v, double* acc, double weight) const
{
    const int top = int(levels_.size()) - 1;
    lod = std::min(std::max(lod, 0.0), double(top));
    int l0 = int(std::floor(lod));
    double t = lod - l0;
    long n = bilinear_at(l0, u, v, acc, weight * (1 - t));
    if (t > 0 && l0 < top)
        n += bilinear_at(l0 + 1, u, v, acc, weight * t);
    return n;
}

long Texture::mip_nearest(const Footprint& f, LodConvention c, float* out) const
{
    double acc[64] = {};
    const int top = int(levels_.size()) - 1;
    int level = int(std::lround(std::min(std::max(level_of_detail(f, c), 0.0), double(top))));
    long n = bilinear_at(level, f.centre.x, f.centre.y, acc, 1);
    store(acc, channels(), 1, out);
    return n;
}

long Texture::trilinear(const Footprint& f, LodConvention c, float* out) const
{
    double acc[64] = {};
    long n = trilinear_at(level_of_detail(f, c), f.centre.x, f.centre.y, acc, 1);
    store(acc, channels(), 1, out);
    return n;
}

long Texture::aniso(const Footprint& f, int max_aniso, float* out) const
{
    double major, minor;
    Vec2 dir;
    ellipse_axes(f, major, minor, dir);
    int probes = minor > 0 ? int(std::ceil(major / minor - 1e-9)) : max_aniso;
    probes = std::min(std::max(probes, 1), max_aniso);
    double lod = std::log2(std::max(major / probes, 1e-12));
    double acc[64] = {};
    long n = 0;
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
    const Image& b = base();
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
    const float* lut = ewa_weights();
    const int NC = img.channels;
    double sum[65] = {};
    double wsum = 0;
    for (long j = y0; j <= y1; ++j) {
        int yy = wrap_index(int(j), img.height, wrap_.t);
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
                continue;  // black outside: weight counted, value 0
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
    const int top = int(levels_.size()) - 1;
    const double whole = std::max(base().width, base().height);
    if (minor > whole) {
        major *= whole / minor;
        minor = whole;
    }
    double axes[4] = { dir.x * major, dir.y * major, -dir.y * minor, dir.x * minor };
    double lod = std::min(std::max(std::log2(std::max(minor, 1e-12)), 0.0), double(top));
    int l0 = int(std::floor(lod));
    double t = lod - l0;
    const int C = channels();
    double a[64] = {}, b[64] = {};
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
    const Image& b = base();
    const int C = b.channels;
    double acc[64] = {};
    double count = 0;
    long reads = 0;
    const Bounds bb = bounds(f);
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
    const Bounds b = bounds(f);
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
    const int C = b.channels;
    if (limit(f, out))
        return 0;
    double area = f.corners >= 3 ? polygon_area(f.polygon, f.corners) : 0;
    if (!(area > 1e-12))
        return point(f, out);
    ExactOverlap overlap(f.polygon, f.corners);
    const Bounds bb = bounds(f);
    const double vmin = bb.v0, vmax = bb.v1;
    double acc[64] = {};
    long reads = 0;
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
        double full0 = 0, full1 = 0;  // whole columns [full0, full1)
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

// ------------------------------------------------------------------ render

Image render(const Texture& tex, const Warp& warp, int width, int height,
             const RenderOptions& o, RenderStats* stats)
{
    const Image& b = tex.base();
    const int C = b.channels;
    if (C > 63)
        throw Error("", "texfilter filters at most 63 channels");
    const bool add_alpha = b.alpha_channel < 0;
    Image out = image_for_writing(width, height, C + (add_alpha ? 1 : 0));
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
    int64_t stride = 7919;
    while (std::gcd(stride, units) != 1)
        stride += 2;
    std::vector<uint64_t> unit_reads(units, 0);
    const bool area_filter = o.filter == FilterKind::box || o.filter == FilterKind::sat
                             || o.filter == FilterKind::exact;
    auto t0 = std::chrono::steady_clock::now();
    parallel_for(0, units, [&](int64_t k0, int64_t k1) {
        float v[64];
        for (int64_t k = k0; k < k1; ++k) {
            int64_t u = k * stride % units;
            int y = int(u / runs_per_row), x0 = int(u % runs_per_row) * run;
            float* row = out.row(y);
            uint64_t reads = 0;
            for (int x = x0; x < std::min(width, x0 + run); ++x) {
                float* px = row + std::size_t(x) * out.channels;
                Footprint f = warp.footprint(x, y);
                if (!(f.coverage > 0)) {
                    std::fill(px, px + out.channels, 0.0f);
                    continue;
                }
                f = bound_footprint(f, b.width, b.height, tex.wrap(), area_filter);
                switch (o.filter) {
                case FilterKind::point: reads += tex.point(f, v); break;
                case FilterKind::bilinear: reads += tex.bilinear(f, v); break;
                case FilterKind::box: reads += tex.box(f, v); break;
                case FilterKind::mip_nearest: reads += tex.mip_nearest(f, o.lod, v); break;
                case FilterKind::trilinear: reads += tex.trilinear(f, o.lod, v); break;
                case FilterKind::sat: reads += tex.sat(f, v); break;
                case FilterKind::aniso: reads += tex.aniso(f, o.max_aniso, v); break;
                case FilterKind::ewa: reads += tex.ewa(f, o.max_aniso, v); break;
                case FilterKind::exact: reads += tex.exact(f, v); break;
                }
                float cov = float(f.coverage);
                for (int c = 0; c < C; ++c)
                    px[c] = v[c] * cov;
                if (add_alpha)
                    px[C] = cov;
            }
            unit_reads[u] = reads;
        }
    }, 1, o.progress);
    auto t1 = std::chrono::steady_clock::now();
    if (stats) {
        uint64_t total = 0;
        for (uint64_t r : unit_reads)
            total += r;
        stats->seconds = std::chrono::duration<double>(t1 - t0).count();
        stats->reads_per_pixel = double(total) / (double(width) * height);
    }
    return out;
}

Difference difference(const Image& a, const Image& b)
{
    if (a.width != b.width || a.height != b.height || a.channels != b.channels)
        throw Error("", "images of different sizes cannot be compared");
    double sum = 0;
    long n = 0;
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
    r.rmse = std::sqrt(mse);
    r.psnr = mse > 0 ? 10 * std::log10(1 / mse) : std::numeric_limits<double>::infinity();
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
            double err = 0;
            for (int c : colour)
                err += std::fabs(double(r[c]) - e[c]);
            err /= std::max<std::size_t>(colour.size(), 1);
            for (int k = 0; k < 3; ++k) {
                int c = colour[std::min<std::size_t>(k, colour.size() - 1)];
                sheet.at(x, y)[k]     = r[c];
                sheet.at(x + w, y)[k] = e[c];
            }
            // Heat: black -> red -> yellow -> white as the error goes 0 -> 1/4.
            double t = std::min(err * 4, 1.0) * 3;
            float* p = sheet.at(x + 2 * w, y);
            p[0] = float(std::min(t, 1.0));
            p[1] = float(std::min(std::max(t - 1, 0.0), 1.0));
            p[2] = float(std::min(std::max(t - 2, 0.0), 1.0));
        }
    return sheet;
}

}  // namespace texkit::tf
