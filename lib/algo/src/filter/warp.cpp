#include "texkit/algo/filter/warp.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "texkit/core/error.h"
#include "texkit/core/math.h"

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
    double c00    = m[1][1] * m[2][2] - m[1][2] * m[2][1];
    double c01    = m[1][2] * m[2][0] - m[1][0] * m[2][2];
    double c02    = m[1][0] * m[2][1] - m[1][1] * m[2][0];
    double det    = m[0][0] * c00 + m[0][1] * c01 + m[0][2] * c02;
    double scale  = 0;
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
            throw usage_error(option("quad") + ": three of the four points are on one line");
    double sx = p0.x - p1.x + p2.x - p3.x, sy = p0.y - p1.y + p2.y - p3.y;
    double dx1 = p1.x - p2.x, dx2 = p3.x - p2.x, dy1 = p1.y - p2.y, dy2 = p3.y - p2.y;
    double den = dx1 * dy2 - dx2 * dy1;
    double g   = (sx * dy2 - dx2 * sy) / den;
    double hh  = (dx1 * sy - sx * dy1) / den;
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
    Mat3 texels; // texel position -> unit square
    texels.m[0][0] = 1 / w;
    texels.m[1][1] = 1 / h;
    Mat3 r         = multiply(unit, texels);
    // The quad's own corners must be in front of the camera: W > 0 at the
    // texture centre (a self-crossing --quad fails here).
    for (const Vec2 t : { Vec2 { 0, 0 }, Vec2 { w, 0 }, Vec2 { 0, h }, Vec2 { w, h } })
        if (!(r.m[2][0] * t.x + r.m[2][1] * t.y + r.m[2][2] > 0))
            throw usage_error(option("quad")
                              + ": the four points do not form a convex "
                                "quadrilateral (list them as the images of the "
                                "corners (0,0) (w,0) (0,h) (w,h))");
    return r;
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

} // namespace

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
    const auto& g        = to_texture_.m;
    const Vec2 square[4] = { { double(x), double(y) },
                             { x + 1.0, double(y) },
                             { x + 1.0, y + 1.0 },
                             { double(x), y + 1.0 } };
    Vec2 front[6], kept[6];
    const double a = g[2][0], b = g[2][1], c = g[2][2]; // q, > 0 in front
    int nf          = clip_half_plane(square, 4, a, b, c, front);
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
    Footprint f   = at(whole ? Vec2 { x + 0.5, y + 0.5 }
                             : polygon_centroid(has_kept ? kept : front, has_kept ? n : nf));
    f.coverage    = std::min(coverage, 1.0);
    f.unbounded   = !whole;
    f.corners     = has_kept ? n : 0;
    for (int k = 0; k < f.corners; ++k)
        f.polygon[k] = to_texture_.apply(kept[k]);
    return f;
}

Mat3 plane_scene(const Camera& cam, int tw, int th, int ow, int oh)
{
    if (!(cam.height > 0))
        throw usage_error(option("camera") + ": the height must be above 0");
    if (!(cam.fov > 0 && cam.fov < 180))
        throw usage_error(option("camera")
                          + ": the field of view must be between 0 and 180 degrees");
    if (!(cam.tilt > -90 && cam.tilt < 90))
        throw usage_error(option("camera") + ": the tilt must be between -90 and 90 degrees");
    if (!(cam.tilt + cam.fov / 2 > 0))
        throw usage_error(option("camera")
                          + ": the camera looks above the horizon and sees no "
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
            std::size_t dot      = n.rfind('.');
            std::string last     = dot == std::string::npos ? n : n.substr(dot + 1);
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
            throw Error("", "the " + option("uvmap") + " image needs two channels, u and v");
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
    Vec2 c          = texel(x, y);
    auto derivative = [&](int dx, int dy, double& du, double& dv) {
        bool a = valid(x - dx, y - dy), b = valid(x + dx, y + dy);
        Vec2 lo = a ? texel(x - dx, y - dy) : c, hi = b ? texel(x + dx, y + dy) : c;
        double span = (a ? 1 : 0) + (b ? 1 : 0);
        du          = span > 0 ? (hi.x - lo.x) / span : 0;
        dv          = span > 0 ? (hi.y - lo.y) / span : 0;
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

Footprint bound_footprint(Footprint f, int width, int height, Wrap2D wrap, bool shrink)
{
    if (shrink && !f.unbounded && f.corners >= 3) {
        const Bounds b = bounds(f);
        double s       = std::min({ 1.0, width / std::max(b.u1 - b.u0, 1e-300),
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
    const Bounds b  = f.corners >= 1 ? bounds(f) : Bounds {};
    const double du = shift(f.centre.x, b.u0, b.u1, width, wrap.s);
    const double dv = shift(f.centre.y, b.v0, b.v1, height, wrap.t);
    if (du != 0 || dv != 0) {
        f.centre = { f.centre.x + du, f.centre.y + dv };
        for (int k = 0; k < f.corners; ++k)
            f.polygon[k] = { f.polygon[k].x + du, f.polygon[k].y + dv };
    }
    return f;
}

} // namespace texkit::tf
