#include "texkit/algo/render/scene.h"

#include <algorithm>
#include <array>
#include <cstdint>

#include "texkit/core/check.h"
#include "texkit/core/error.h"
#include "texkit/core/math.h"

#include "teapot_data.h"

namespace texkit::scene {

namespace {

constexpr double torus_major = 1.0, torus_minor = 0.4;

// The distance from p to the torus's surface (exact: the torus is the set
// of points at distance `minor` from its centre circle).
double torus_distance(V3 p)
{
    double q = std::sqrt(p.x * p.x + p.z * p.z) - torus_major;
    return std::sqrt(q * q + p.y * p.y) - torus_minor;
}

// Where the ray o + d l enters and leaves the sphere of radius r about the
// origin (d unit); false when it misses it.
bool sphere_span(V3 o, V3 d, double r, double& l0, double& l1)
{
    // The closest approach first, so that a far origin loses no precision.
    double b  = -dot(o, d);
    V3 c      = o + b * d;
    double h2 = r * r - dot(c, c);
    if (h2 < 0)
        return false;
    double h = std::sqrt(h2);
    l0       = b - h;
    l1       = b + h;
    return l1 > 0;
}

} // namespace

Object::Object(ObjectKind kind, double plane_aspect, Displacement displacement)
    : kind_(kind), aspect_(plane_aspect), disp_(std::move(displacement))
{
    if (!(aspect_ > 0) || !std::isfinite(aspect_))
        aspect_ = 1;
    // (texrender's check refuses it with a message first.)
    TEXKIT_CHECK(!(disp_.height && kind_ == ObjectKind::plane),
                 "a displaced plane (the plane is infinite)");
    disp_.resolution = std::clamp(disp_.resolution, 4, 2048);
    if (kind_ == ObjectKind::teapot) {
        flip_.assign(std::size_t(teapot::patch_count), false);
        build_mesh();
        orient_patches();
    }
    if (kind_ == ObjectKind::teapot || disp_.height)
        build_mesh();
}

Object::~Object()                 = default;
Object::Object(Object&&) noexcept = default;

int Object::faces() const
{
    return kind_ == ObjectKind::cube     ? 6
           : kind_ == ObjectKind::teapot ? teapot::patch_count
                                         : 1;
}

SurfacePoint Object::at(int face, double s, double t) const
{
    if (!disp_.height)
        return surface(face, s, t);
    // The displaced surface P + k h N, its derivatives by central
    // differences (the height is only piecewise smooth).
    auto moved = [&](double a, double b) {
        SurfacePoint q = surface(face, a, b);
        return q.P + disp_.scale * disp_.height(face, a, b) * q.N;
    };
    SurfacePoint sp = surface(face, s, t);
    const double h  = 1e-5;
    sp.P            = moved(s, t);
    sp.Ps           = (0.5 / h) * (moved(s + h, t) - moved(s - h, t));
    sp.Pt           = (0.5 / h) * (moved(s, t + h) - moved(s, t - h));
    V3 n            = cross(sp.Ps, sp.Pt);
    if (length(n) > 1e-12 * (1 + dot(sp.Ps, sp.Ps) + dot(sp.Pt, sp.Pt)))
        sp.N = normalize(n);
    return sp;
}

double Object::bounding_radius() const
{
    if (mesh_)
        return radius_;
    switch (kind_) {
    case ObjectKind::plane: return 0;
    case ObjectKind::sphere: return 1;
    case ObjectKind::torus: return torus_major + torus_minor;
    case ObjectKind::cube: return std::sqrt(3.0);
    case ObjectKind::teapot: return radius_;
    }
    return 0;
}

SurfacePoint Object::surface(int face, double s, double t) const
{
    if (kind_ == ObjectKind::teapot)
        return patch(face, s, t);
    SurfacePoint sp;
    sp.s    = s;
    sp.t    = t;
    sp.face = face;
    switch (kind_) {
    case ObjectKind::plane:
        sp.P  = { s - 0.5, 0, -t * aspect_ };
        sp.Ps = { 1, 0, 0 };
        sp.Pt = { 0, 0, -aspect_ };
        sp.N  = { 0, 1, 0 };
        break;
    case ObjectKind::sphere:
    case ObjectKind::torus: {
        // Longitude phi (0 facing +Z), and the angle of the meridian's
        // circle: the sphere's polar angle from +Y, the tube's angle up
        // from its outer equator.
        double phi = 2 * pi * s - pi, sp_ = std::sin(phi), cp = std::cos(phi);
        if (kind_ == ObjectKind::sphere) {
            double th = pi * (1 - t), st = std::sin(th), ct = std::cos(th);
            sp.P = { st * sp_, ct, st * cp };
            sp.N = sp.P;
            // At the poles Ps vanishes; keep it a tiny vector along the
            // longitude so the tangent frame stays defined.
            double sl = std::max(st, 1e-9);
            sp.Ps     = { 2 * pi * sl * cp, 0, -2 * pi * sl * sp_ };
            sp.Pt     = { -pi * ct * sp_, pi * st, -pi * ct * cp };
        } else {
            double th = 2 * pi * t, st = std::sin(th), ct = std::cos(th);
            double ring = torus_major + torus_minor * ct;
            sp.P        = { ring * sp_, torus_minor * st, ring * cp };
            sp.N        = { ct * sp_, st, ct * cp };
            sp.Ps       = { 2 * pi * ring * cp, 0, -2 * pi * ring * sp_ };
            sp.Pt       = { -2 * pi * torus_minor * st * sp_, 2 * pi * torus_minor * ct,
                            -2 * pi * torus_minor * st * cp };
        }
        break;
    }
    case ObjectKind::cube: {
        double a = 2 * s - 1, b = 2 * t - 1;
        switch (face) {
        case 0:
            sp.P  = { 1, b, -a };
            sp.Ps = { 0, 0, -2 };
            sp.Pt = { 0, 2, 0 };
            break;
        case 1:
            sp.P  = { -1, b, a };
            sp.Ps = { 0, 0, 2 };
            sp.Pt = { 0, 2, 0 };
            break;
        case 2:
            sp.P  = { a, 1, -b };
            sp.Ps = { 2, 0, 0 };
            sp.Pt = { 0, 0, -2 };
            break;
        case 3:
            sp.P  = { a, -1, b };
            sp.Ps = { 2, 0, 0 };
            sp.Pt = { 0, 0, 2 };
            break;
        case 4:
            sp.P  = { a, b, 1 };
            sp.Ps = { 2, 0, 0 };
            sp.Pt = { 0, 2, 0 };
            break;
        default:
            sp.P  = { -a, b, -1 };
            sp.Ps = { -2, 0, 0 };
            sp.Pt = { 0, 2, 0 };
            break;
        }
        sp.N = normalize(cross(sp.Ps, sp.Pt));
        break;
    }
    case ObjectKind::teapot: break; // (patch() above)
    }
    return sp;
}

bool Object::intersect(V3 o, V3 d, double& l, SurfacePoint& hit) const
{
    const double eps = 1e-9;
    d                = normalize(d);
    if (mesh_)
        return intersect_mesh(o, d, l, hit);
    switch (kind_) {
    case ObjectKind::plane: {
        if (d.y == 0)
            return false;
        l = -o.y / d.y;
        if (!(l > eps) || !std::isfinite(l))
            return false;
        V3 p = o + l * d;
        hit  = at(0, p.x + 0.5, -p.z / aspect_);
        return true;
    }
    case ObjectKind::sphere: {
        double l0, l1;
        if (!sphere_span(o, d, 1, l0, l1))
            return false;
        l          = l0 > eps ? l0 : l1;
        V3 p       = normalize(o + l * d);
        double phi = (p.x == 0 && p.z == 0) ? 0 : std::atan2(p.x, p.z);
        hit = at(0, (phi + pi) / (2 * pi), 1 - std::acos(std::clamp(p.y, -1.0, 1.0)) / pi);
        return true;
    }
    case ObjectKind::torus: {
        double l0, l1;
        if (!sphere_span(o, d, torus_major + torus_minor, l0, l1))
            return false;
        // Sphere tracing: the distance to the surface is exact, so a step of
        // that length never passes through it (inside, |distance|: a ray
        // that starts inside the tube, behind a transparent hit, finds its
        // way out).
        l = std::max(l0, 0.0);
        for (int k = 0; k < 2000 && l <= l1; ++k) {
            double dist = std::fabs(torus_distance(o + l * d));
            if (dist < 1e-12 || (k == 1999 && dist < 1e-7)) {
                V3 p       = o + l * d;
                double rr  = std::sqrt(p.x * p.x + p.z * p.z);
                double phi = (p.x == 0 && p.z == 0) ? 0 : std::atan2(p.x, p.z);
                double th  = std::atan2(p.y, rr - torus_major);
                if (th < 0)
                    th += 2 * pi;
                hit = at(0, (phi + pi) / (2 * pi), th / (2 * pi));
                return l > eps;
            }
            l += dist;
        }
        return false;
    }
    case ObjectKind::cube: {
        double o3[3] = { o.x, o.y, o.z }, d3[3] = { d.x, d.y, d.z };
        double enter = -1e300, leave = 1e300;
        int enter_axis = 0, leave_axis = 0;
        for (int a = 0; a < 3; ++a) {
            if (d3[a] == 0) {
                if (std::fabs(o3[a]) > 1)
                    return false;
                continue;
            }
            double la = (-1 - o3[a]) / d3[a], lb = (1 - o3[a]) / d3[a];
            int fa = 2 * a + 1, fb = 2 * a; // the -1 face, the +1 face
            if (la > lb) {
                std::swap(la, lb);
                std::swap(fa, fb);
            }
            if (la > enter) {
                enter      = la;
                enter_axis = fa;
            }
            if (lb < leave) {
                leave      = lb;
                leave_axis = fb;
            }
        }
        if (enter > leave || leave <= eps)
            return false;
        int face = enter > eps ? enter_axis : leave_axis;
        l        = enter > eps ? enter : leave;
        V3 p     = o + l * d;
        double s = 0, t = 0;
        switch (face) {
        case 0:
            s = (1 - p.z) / 2;
            t = (p.y + 1) / 2;
            break;
        case 1:
            s = (p.z + 1) / 2;
            t = (p.y + 1) / 2;
            break;
        case 2:
            s = (p.x + 1) / 2;
            t = (1 - p.z) / 2;
            break;
        case 3:
            s = (p.x + 1) / 2;
            t = (p.z + 1) / 2;
            break;
        case 4:
            s = (p.x + 1) / 2;
            t = (p.y + 1) / 2;
            break;
        default:
            s = (1 - p.x) / 2;
            t = (p.y + 1) / 2;
            break;
        }
        hit = at(face, std::clamp(s, 0.0, 1.0), std::clamp(t, 0.0, 1.0));
        return true;
    }
    case ObjectKind::teapot: break; // (the mesh, above)
    }
    return false;
}

// ------------------------------------------------------------------ meshes

// Triangles over a grid of (s, t) per face, with a bounding-volume
// hierarchy (median splits of the centroids along the longest axis; leaves
// of up to four triangles).
struct Mesh {
    std::vector<V3> P;
    std::vector<double> s, t;
    std::vector<int> tri;  // 3 vertex indices per triangle
    std::vector<int> face; // per triangle
    struct Node {
        V3 lo, hi;
        int first = 0, count = 0; // leaf: order[first, first + count)
        int right = 0;            // inner: the second child (the first follows)
    };
    std::vector<Node> nodes;
    std::vector<int> order;

    int build(int first, int count)
    {
        int id = int(nodes.size());
        nodes.push_back({});
        Node nd;
        nd.lo = { 1e300, 1e300, 1e300 };
        nd.hi = { -1e300, -1e300, -1e300 };
        for (int k = first; k < first + count; ++k)
            for (int c = 0; c < 3; ++c) {
                V3 p  = P[std::size_t(tri[3 * std::size_t(order[k]) + c])];
                nd.lo = { std::min(nd.lo.x, p.x), std::min(nd.lo.y, p.y),
                          std::min(nd.lo.z, p.z) };
                nd.hi = { std::max(nd.hi.x, p.x), std::max(nd.hi.y, p.y),
                          std::max(nd.hi.z, p.z) };
            }
        if (count <= 4) {
            nd.first  = first;
            nd.count  = count;
            nodes[id] = nd;
            return id;
        }
        V3 ext   = nd.hi - nd.lo;
        int axis = ext.x >= ext.y && ext.x >= ext.z ? 0 : ext.y >= ext.z ? 1 : 2;
        auto key = [&](int k) {
            double c = 0;
            for (int v = 0; v < 3; ++v) {
                V3 p = P[std::size_t(tri[3 * std::size_t(k) + v])];
                c += axis == 0 ? p.x : axis == 1 ? p.y : p.z;
            }
            return c;
        };
        int half = count / 2;
        std::nth_element(order.begin() + first, order.begin() + first + half,
                         order.begin() + first + count, [&](int a, int b) {
                             double ka = key(a), kb = key(b);
                             return ka < kb || (ka == kb && a < b);
                         });
        build(first, half);
        nd.right  = build(first + half, count - half);
        nodes[id] = nd;
        return id;
    }

    // The nearest triangle along o + d l, l > lmin: its barycentrics b1, b2.
    bool intersect(V3 o, V3 d, double lmin, double& l, int& hit, double& b1, double& b2) const
    {
        const double inv[3] = { 1 / d.x, 1 / d.y, 1 / d.z };
        const double org[3] = { o.x, o.y, o.z };
        l                   = 1e300;
        hit                 = -1;
        int stack[128], top = 0;
        stack[top++] = 0;
        while (top > 0) {
            const Node& nd     = nodes[std::size_t(stack[--top])];
            const double lo[3] = { nd.lo.x, nd.lo.y, nd.lo.z },
                         hi[3] = { nd.hi.x, nd.hi.y, nd.hi.z };
            double t0 = lmin, t1 = l;
            for (int a = 0; a < 3 && t0 <= t1; ++a) {
                double ta = (lo[a] - org[a]) * inv[a], tb = (hi[a] - org[a]) * inv[a];
                if (ta > tb)
                    std::swap(ta, tb);
                if (!(ta <= tb)) { // NaN: the ray lies in the slab's plane
                    ta = -1e300;
                    tb = 1e300;
                }
                t0 = std::max(t0, ta);
                t1 = std::min(t1, tb * (1 + 1e-12));
            }
            if (t0 > t1)
                continue;
            if (nd.count == 0) {
                stack[top++] = nd.right;
                stack[top++] = int(&nd - nodes.data()) + 1;
                continue;
            }
            for (int k = nd.first; k < nd.first + nd.count; ++k) {
                // Moller and Trumbore.
                std::size_t tr = std::size_t(order[std::size_t(k)]);
                V3 a = P[std::size_t(tri[3 * tr])], b = P[std::size_t(tri[3 * tr + 1])],
                   c  = P[std::size_t(tri[3 * tr + 2])];
                V3 e1 = b - a, e2 = c - a, pv = cross(d, e2);
                double det = dot(e1, pv);
                if (std::fabs(det) < 1e-300)
                    continue;
                double id = 1 / det;
                V3 tv     = o - a;
                double u  = dot(tv, pv) * id;
                if (u < 0 || u > 1)
                    continue;
                V3 qv    = cross(tv, e1);
                double v = dot(d, qv) * id;
                if (v < 0 || u + v > 1)
                    continue;
                double lt = dot(e2, qv) * id;
                if (lt > lmin && lt < l) {
                    l   = lt;
                    hit = int(tr);
                    b1  = u;
                    b2  = v;
                }
            }
        }
        return hit >= 0;
    }
};

void Object::build_mesh()
{
    mesh_       = std::make_unique<Mesh>();
    Mesh& m     = *mesh_;
    const int n = disp_.height ? disp_.resolution : 16;
    for (int f = 0; f < faces(); ++f) {
        int base      = int(m.P.size());
        double lifted = 0; // the face's largest |displacement|
        for (int j = 0; j <= n; ++j)
            for (int i = 0; i <= n; ++i) {
                double s = double(i) / n, t = double(j) / n;
                // at()'s point without its derivatives: P + k h N.
                const SurfacePoint q = surface(f, s, t);
                const double lift    = disp_.height ? disp_.scale * disp_.height(f, s, t) : 0;
                m.P.push_back(disp_.height ? q.P + lift * q.N : q.P);
                m.s.push_back(s);
                m.t.push_back(t);
                lifted = std::max(lifted, std::fabs(lift));
            }
        auto quad = [&](int v00, int v10, int v11, int v01) {
            m.tri.insert(m.tri.end(), { v00, v10, v11, v00, v11, v01 });
            m.face.push_back(f);
            m.face.push_back(f);
        };
        for (int j = 0; j < n; ++j)
            for (int i = 0; i < n; ++i) {
                int v00 = base + j * (n + 1) + i, v01 = v00 + n + 1;
                quad(v00, v00 + 1, v01 + 1, v01);
            }
        if (!(lifted > 0))
            continue;
        // A displaced face's edges need not meet its neighbours' (each face
        // or patch reads the map at its own (s, t)): a skirt hangs from
        // every edge towards the inside, twice the largest displacement
        // deep, so that a ray through the crack meets the skirt, which is
        // shaded as the edge above it, instead of seeing an inside.
        auto edge  = [&](int i, int j) { return base + j * (n + 1) + i; };
        auto skirt = [&](int top) {
            SurfacePoint q = surface(f, m.s[std::size_t(top)], m.t[std::size_t(top)]);
            m.P.push_back(m.P[std::size_t(top)] - (2 * lifted) * q.N);
            m.s.push_back(m.s[std::size_t(top)]);
            m.t.push_back(m.t[std::size_t(top)]);
            return int(m.P.size()) - 1;
        };
        for (int k = 0; k < n; ++k) {
            const int tops[4][2] = { { edge(k, 0), edge(k + 1, 0) },
                                     { edge(n, k), edge(n, k + 1) },
                                     { edge(k + 1, n), edge(k, n) },
                                     { edge(0, k + 1), edge(0, k) } };
            for (const auto& e : tops) {
                int a = skirt(e[0]), b = skirt(e[1]);
                quad(e[0], e[1], b, a);
            }
        }
    }
    m.order.resize(m.face.size());
    for (std::size_t k = 0; k < m.order.size(); ++k)
        m.order[k] = int(k);
    m.nodes.reserve(m.order.size());
    m.build(0, int(m.order.size()));
    radius_ = 0;
    for (const V3& p : m.P)
        radius_ = std::max(radius_, length(p));
}

void Object::orient_patches()
{
    // A patch faces out where a ray from outside along its normal reaches
    // it unobstructed: tried from both sides at a few of its points.
    for (int f = 0; f < teapot::patch_count; ++f) {
        const double probes[4][2] = { { 0.5, 0.5 }, { 0.3, 0.6 }, { 0.7, 0.4 }, { 0.5, 0.8 } };
        for (const auto& uv : probes) {
            SurfacePoint p = surface(f, uv[0], uv[1]);
            int verdict    = 0;
            for (int side : { 1, -1 }) {
                V3 o = p.P + (side * 5.0) * p.N;
                double l, b1, b2;
                int hit;
                if (mesh_->intersect(o, p.P - o, 1e-9, l, hit, b1, b2)
                    && mesh_->face[std::size_t(hit)] == f && std::fabs(l - 5) < 1e-2) {
                    verdict = side;
                    break;
                }
            }
            if (verdict != 0) {
                flip_[std::size_t(f)] = verdict < 0;
                break;
            }
        }
    }
}

bool Object::intersect_mesh(V3 o, V3 d, double& l, SurfacePoint& hit) const
{
    const Mesh& m = *mesh_;
    double b1, b2;
    int tr;
    if (!m.intersect(o, d, 1e-9, l, tr, b1, b2))
        return false;
    auto vertex = [&](int c) { return std::size_t(m.tri[3 * std::size_t(tr) + c]); };
    double w0   = 1 - b1 - b2;
    double s    = w0 * m.s[vertex(0)] + b1 * m.s[vertex(1)] + b2 * m.s[vertex(2)];
    double t    = w0 * m.t[vertex(0)] + b1 * m.t[vertex(1)] + b2 * m.t[vertex(2)];
    int face    = m.face[std::size_t(tr)];
    if (kind_ == ObjectKind::teapot && !disp_.height) {
        // Newton's method on P(s, t) = o + l d, from the triangle's hit.
        double ls = l, ss = s, ts = t;
        bool ok = false;
        for (int it = 0; it < 8; ++it) {
            SurfacePoint q = surface(face, ss, ts);
            V3 F           = q.P - (o + ls * d);
            if (length(F) < 1e-12) {
                ok = true;
                break;
            }
            // [Ps Pt -d] (ds dt dl) = -F, by Cramer's rule.
            V3 a = q.Ps, b = q.Pt, c = -d;
            double det = dot(a, cross(b, c));
            if (!(std::fabs(det) > 1e-300))
                break;
            V3 r = -F;
            ss += dot(r, cross(b, c)) / det;
            ts += dot(a, cross(r, c)) / det;
            ls += dot(a, cross(b, r)) / det;
        }
        if (ok && ss >= -1e-9 && ss <= 1 + 1e-9 && ts >= -1e-9 && ts <= 1 + 1e-9
            && std::fabs(ls - l) < 1e-2) {
            s = std::clamp(ss, 0.0, 1.0);
            t = std::clamp(ts, 0.0, 1.0);
            l = ls;
        }
    }
    hit = at(face, s, t);
    return true;
}

SurfacePoint Object::patch(int face, double s, double t) const
{
    // Bernstein polynomials of degree 3 and their derivatives.
    auto basis = [](double x, double b[4], double db[4]) {
        double y = 1 - x;
        b[0]     = y * y * y;
        b[1]     = 3 * x * y * y;
        b[2]     = 3 * x * x * y;
        b[3]     = x * x * x;
        db[0]    = -3 * y * y;
        db[1]    = 3 * y * y - 6 * x * y;
        db[2]    = 6 * x * y - 3 * x * x;
        db[3]    = 3 * x * x;
    };
    const bool flip = flip_[std::size_t(face)];
    double u        = flip ? 1 - s : s, bu[4], dbu[4], bv[4], dbv[4];
    basis(u, bu, dbu);
    basis(t, bv, dbv);
    SurfacePoint sp;
    sp.s    = s;
    sp.t    = t;
    sp.face = face;
    V3 Pu;
    for (int i = 0; i < 4; ++i)
        for (int j = 0; j < 4; ++j) {
            const double* c = teapot::points[teapot::patches[face][i * 4 + j] - 1];
            // Newell's z-up data to +Y up, half size, centred in height.
            V3 q  = { 0.5 * c[0], 0.5 * (c[2] - 1.575), -0.5 * c[1] };
            sp.P  = sp.P + (bv[i] * bu[j]) * q;
            Pu    = Pu + (bv[i] * dbu[j]) * q;
            sp.Pt = sp.Pt + (dbv[i] * bu[j]) * q;
        }
    sp.Ps = flip ? -Pu : Pu;
    V3 n  = cross(sp.Ps, sp.Pt);
    if (length(n) < 1e-9) {
        // A degenerate edge (the lid's knob and the bottom meet in a point):
        // the normal of the surface just inside.
        sp.N = patch(face, s, t < 0.5 ? t + 1e-4 : t - 1e-4).N;
        return sp;
    }
    sp.N = normalize(n);
    return sp;
}

V3 blinn_normal(const SurfacePoint& sp, double Bs, double Bt)
{
    V3 N     = cross(sp.Ps, sp.Pt);
    double L = length(N);
    if (!(L > 0))
        return sp.N;
    return normalize(N + (1 / L) * (Bs * cross(N, sp.Pt) - Bt * cross(N, sp.Ps)));
}

View::View(const CameraSpec& cam, int width, int height) : ortho_(cam.orthographic)
{
    cx_ = width / 2.0;
    cy_ = height / 2.0;
    if (ortho_) {
        if (!(cam.half_size > 0))
            throw usage_error(option("camera")
                              + ": the orthographic frame must be wider than 0");
        fwd_   = { 0, 0, -1 };
        right_ = { 1, 0, 0 };
        up_    = { 0, 1, 0 };
        eye_   = cam.target;
        scale_ = std::min(width, height) / 2.0 / cam.half_size;
        return;
    }
    if (!(cam.fov > 0 && cam.fov < 180))
        throw usage_error(option("camera")
                          + ": the field of view must be between 0 and 180 degrees");
    V3 f = cam.target - cam.eye;
    if (!(length(f) > 1e-12))
        throw usage_error(option("camera") + ": the eye is on the target; move one of them");
    eye_   = cam.eye;
    fwd_   = normalize(f);
    V3 up0 = { 0, 1, 0 };
    if (length(cross(fwd_, up0)) < 1e-9)
        up0 = { 0, 0, fwd_.y < 0 ? -1.0 : 1.0 };
    right_ = normalize(cross(fwd_, up0));
    up_    = cross(right_, fwd_);
    focal_ = cy_ / std::tan(cam.fov * pi / 360);
}

void View::ray(double x, double y, V3& origin, V3& dir) const
{
    if (ortho_) {
        // From well in front of any object (they lie within 2 of the
        // origin), along -Z.
        origin = eye_ + ((x - cx_) / scale_) * right_ - ((y - cy_) / scale_) * up_ - 10 * fwd_;
        dir    = fwd_;
        return;
    }
    origin = eye_;
    dir    = normalize(fwd_ + ((x - cx_) / focal_) * right_ - ((y - cy_) / focal_) * up_);
}

tf::Mat3 View::texture_to_film(V3 q, V3 pu, V3 pv) const
{
    tf::Mat3 m;
    V3 rows[3];
    V3 rel = q - eye_;
    if (ortho_) {
        rows[0] = scale_ * right_;
        rows[1] = -scale_ * up_;
        for (int i = 0; i < 2; ++i) {
            m.m[i][0] = dot(rows[i], pu);
            m.m[i][1] = dot(rows[i], pv);
            m.m[i][2] = dot(rows[i], rel) + (i == 0 ? cx_ : cy_);
        }
        m.m[2][0] = m.m[2][1] = 0;
        m.m[2][2]             = 1;
        return m;
    }
    rows[0] = focal_ * right_ + cx_ * fwd_;
    rows[1] = -focal_ * up_ + cy_ * fwd_;
    rows[2] = fwd_;
    for (int i = 0; i < 3; ++i) {
        m.m[i][0] = dot(rows[i], pu);
        m.m[i][1] = dot(rows[i], pv);
        m.m[i][2] = dot(rows[i], rel);
    }
    return m;
}

// ------------------------------------------------------------ solid textures

namespace {

// 0..255 shuffled by a fixed linear congruential generator, twice over so
// that p[i + 1] needs no wrap.
const std::array<uint8_t, 512>& permutation()
{
    static const std::array<uint8_t, 512> table = [] {
        std::array<uint8_t, 512> p {};
        for (int i = 0; i < 256; ++i)
            p[i] = uint8_t(i);
        uint64_t state = 0x2545F4914F6CDD1Dull;
        for (int i = 255; i > 0; --i) {
            state = state * 6364136223846793005ull + 1442695040888963407ull;
            int j = int((state >> 33) % uint64_t(i + 1));
            std::swap(p[i], p[j]);
        }
        for (int i = 0; i < 256; ++i)
            p[256 + i] = p[i];
        return p;
    }();
    return table;
}

double fade(double t)
{
    return t * t * t * (t * (t * 6 - 15) + 10);
}

double lerp(double t, double a, double b)
{
    return a + t * (b - a);
}

// Perlin's gradient: the dot product with one of the 12 cube edge
// directions (16 entries, four repeated).
double grad(int hash, double x, double y, double z)
{
    int h    = hash & 15;
    double u = h < 8 ? x : y;
    double v = h < 4 ? y : (h == 12 || h == 14 ? x : z);
    return ((h & 1) ? -u : u) + ((h & 2) ? -v : v);
}

double smoothstep(double a, double b, double x)
{
    double t = std::clamp((x - a) / (b - a), 0.0, 1.0);
    return t * t * (3 - 2 * t);
}

} // namespace

double perlin(V3 p)
{
    // Beyond 2^50 a double keeps no fraction of a lattice cell (and NaN is
    // no point at all): the noise is 0 there.
    const double far = 1125899906842624.0;
    if (!(std::fabs(p.x) < far && std::fabs(p.y) < far && std::fabs(p.z) < far))
        return 0;
    const auto& P = permutation();
    double fx = std::floor(p.x), fy = std::floor(p.y), fz = std::floor(p.z);
    int X = int(int64_t(fx) & 255), Y = int(int64_t(fy) & 255), Z = int(int64_t(fz) & 255);
    double x = p.x - fx, y = p.y - fy, z = p.z - fz;
    double u = fade(x), v = fade(y), w = fade(z);
    int A = P[X] + Y, AA = P[A] + Z, AB = P[A + 1] + Z;
    int B = P[X + 1] + Y, BA = P[B] + Z, BB = P[B + 1] + Z;
    return lerp(w,
                lerp(v, lerp(u, grad(P[AA], x, y, z), grad(P[BA], x - 1, y, z)),
                     lerp(u, grad(P[AB], x, y - 1, z), grad(P[BB], x - 1, y - 1, z))),
                lerp(v, lerp(u, grad(P[AA + 1], x, y, z - 1), grad(P[BA + 1], x - 1, y, z - 1)),
                     lerp(u, grad(P[AB + 1], x, y - 1, z - 1),
                          grad(P[BB + 1], x - 1, y - 1, z - 1))));
}

double turbulence(V3 p, double footprint, int octaves)
{
    // Octave k has wavelength 2^-k: keep it while 2^-k >= 2 footprint,
    // fading the last one in over one octave.
    double limit = footprint > 0 ? std::log2(1 / (2 * footprint)) : octaves;
    double sum = 0, f = 1;
    for (int k = 0; k < octaves; ++k, f *= 2) {
        double weight = std::clamp(limit - k, 0.0, 1.0);
        if (weight <= 0)
            break;
        sum += weight * std::fabs(perlin(f * p)) / f;
    }
    return sum;
}

void solid_texture(SolidKind kind, V3 p, double footprint, float rgb[3])
{
    auto mix = [&](const double a[3], const double b[3], double t) {
        for (int c = 0; c < 3; ++c)
            rgb[c] = float(a[c] + (b[c] - a[c]) * t);
    };
    switch (kind) {
    case SolidKind::none: rgb[0] = rgb[1] = rgb[2] = 1; return;
    case SolidKind::noise: {
        // The noise itself has wavelength 1: beyond two footprints per
        // wavelength it fades to its mean.
        double keep = std::clamp(std::log2(1 / (2 * std::max(footprint, 1e-30))), 0.0, 1.0);
        rgb[0] = rgb[1] = rgb[2] = float(0.5 + 0.5 * keep * perlin(p));
        return;
    }
    case SolidKind::turbulence:
        rgb[0] = rgb[1] = rgb[2] = float(std::min(1.0, turbulence(p, footprint)));
        return;
    case SolidKind::marble: {
        // Perlin's marble: a stripe function of x perturbed by turbulence
        // (veins 2 units apart); veins finer than two footprints blend to
        // their mean, 0.1657 of a vein (the mean of (1 - |sin|)^3).
        static const double vein[3] = { 0.25, 0.26, 0.32 }, stone[3] = { 0.93, 0.92, 0.88 };
        double x    = std::sin(pi * p.x + 3 * turbulence(p, footprint));
        double keep = std::clamp(std::log2(1 / (4 * std::max(footprint, 1e-30))), 0.0, 1.0);
        double v    = std::pow(1 - std::fabs(x), 3);
        mix(stone, vein, keep * v + (1 - keep) * 0.1657);
        return;
    }
    case SolidKind::wood: {
        // Peachey's wood: rings about the +Y axis, wobbled by noise; rings
        // finer than two footprints blend to their mean shade.
        static const double light[3] = { 0.80, 0.58, 0.33 }, dark[3] = { 0.45, 0.27, 0.11 };
        const double rings = 6;
        double r           = std::sqrt(p.x * p.x + p.z * p.z) * rings
                   + 0.6 * perlin({ 2 * p.x, 0.5 * p.y, 2 * p.z });
        double ring = r - std::floor(r);
        double band = smoothstep(0.0, 0.15, ring) - smoothstep(0.55, 0.75, ring);
        double keep =
            std::clamp(std::log2(1 / (2 * std::max(footprint * rings, 1e-30))), 0.0, 1.0);
        double mean = 0.575; // the band's mean over a ring: 0.925 - 0.35
        mix(dark, light, keep * band + (1 - keep) * mean);
        return;
    }
    }
}

} // namespace texkit::scene
