#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <vector>

#include "texkit/algo/render/texrender.h"
#include "texkit/core/error.h"
#include "texkit/core/limits.h"
#include "texkit/core/parallel.h"

namespace texkit::scene {

namespace {

env::Vec3 to_env(V3 d)
{
    return { float(d.x), float(d.y), float(d.z) };
}

// The colour channels of a value with `channels` channels (alpha left out):
// the first three, or grey from the first.
struct ColourChannels {
    int c[3]         = { 0, 0, 0 };
    ColourChannels() = default;
    ColourChannels(int channels, int alpha)
    {
        int n = 0;
        for (int k = 0; k < channels && n < 3; ++k)
            if (k != alpha)
                c[n++] = k;
        for (int k = n; k < 3; ++k)
            c[k] = c[0];
    }
};

// A texture's texel grid on the surface: texel (u, v) = (s su W,
// (1 - t st) H), v = 0 at the top row as texfilter's coordinates are.
struct Grid {
    double W = 1, H = 1, su = 1, st = 1;
    double u(double s) const { return s * su * W; }
    double v(double t) const { return (1 - t * st) * H; }
    double s(double u) const { return u / (su * W); }
    double t(double v) const { return (1 - v / H) / st; }
};

Grid grid_of(const tf::Texture* tex, const Material& m)
{
    Grid g;
    g.su = m.uv_scale_s;
    g.st = m.uv_scale_t;
    if (tex) {
        g.W = tex->base().width;
        g.H = tex->base().height;
    }
    return g;
}

class Renderer {
public:
    Renderer(const Object& obj, const View& view, const Material& m, const Lighting& l,
             const SceneOptions& o)
        : obj_(obj), view_(view), m_(m), l_(l), o_(o), n_(std::max(1, o.samples)),
          albedo_grid_(grid_of(m.albedo, m)), bump_grid_(grid_of(m.bump, m)),
          normal_grid_(grid_of(m.normal_map, m)), opacity_grid_(grid_of(m.opacity, m))
    {
        if (m.opacity) { // its alpha, else its first channel
            int a       = m.opacity->base().alpha_channel;
            opacity_ch_ = ColourChannels(m.opacity->channels(), -1);
            if (a >= 0)
                opacity_ch_.c[0] = a;
        }
        if (m.albedo)
            albedo_ch_ = ColourChannels(m.albedo->channels(), m.albedo->base().alpha_channel);
        if (m.normal_map)
            normal_ch_ =
                ColourChannels(m.normal_map->channels(), m.normal_map->base().alpha_channel);
        if (l.env)
            env_ch_ = ColourChannels(l.env->channels(), l.env->proto().alpha_channel);
        if (l.diffuse_map)
            diffuse_ch_ =
                ColourChannels(l.diffuse_map->channels(), l.diffuse_map->proto().alpha_channel);
        if (l.specular_map)
            specular_ch_ = ColourChannels(l.specular_map->channels(),
                                          l.specular_map->proto().alpha_channel);
        if (obj.kind() == ObjectKind::plane)
            plane_warp_ = std::make_unique<tf::PerspectiveWarp>(
                film_map(obj.at(0, 0.5, 0), albedo_grid_));
    }

    // Pixel (x, y): RGB and coverage into px[4]; returns the colour
    // texture's reads.
    long pixel(int x, int y, float* px) const
    {
        double sum[3] = { 0, 0, 0 }, cover = 0;
        long reads = 0;
        for (int j = 0; j < n_; ++j)
            for (int i = 0; i < n_; ++i) {
                double rgb[3], cov;
                reads += sample(x * n_ + i, y * n_ + j, rgb, cov);
                for (int c = 0; c < 3; ++c)
                    sum[c] += rgb[c];
                cover += cov;
            }
        const double inv = 1.0 / (double(n_) * n_);
        for (int c = 0; c < 3; ++c)
            px[c] = float(sum[c] * inv);
        px[3] = l_.env ? 1.0f : float(cover * inv);
        return reads;
    }

private:
    const Object& obj_;
    const View& view_;
    const Material& m_;
    const Lighting& l_;
    const SceneOptions& o_;
    int n_;
    Grid albedo_grid_, bump_grid_, normal_grid_, opacity_grid_;
    ColourChannels albedo_ch_, normal_ch_, env_ch_, diffuse_ch_, specular_ch_, opacity_ch_;
    std::unique_ptr<tf::PerspectiveWarp> plane_warp_; // the plane's (one for all pixels)

    // Film position of sub-pixel coordinates (n_ sub-pixels per pixel).
    double film(double sub) const { return sub / n_; }

    // The texture plane through sp (its tangent plane, texel coordinates of
    // grid g) to the sub-pixel film: n_ times the film's map.
    tf::Mat3 film_map(const SurfacePoint& sp, const Grid& g) const
    {
        V3 pu = (1 / (g.su * g.W)) * sp.Ps, pv = (-1 / (g.st * g.H)) * sp.Pt;
        V3 q       = sp.P - g.u(sp.s) * pu - g.v(sp.t) * pv;
        tf::Mat3 m = view_.texture_to_film(q, pu, pv);
        for (int k = 0; k < 3; ++k) {
            m.m[0][k] *= n_;
            m.m[1][k] *= n_;
        }
        return m;
    }

    // The footprint of sub-pixel (X, Y) on grid g about the hit sp, its
    // centre the hit itself (a curved surface's tangent plane may also be
    // crossed by its own horizon inside the pixel, at the silhouette).
    tf::Footprint footprint(const SurfacePoint& sp, const Grid& g, int X, int Y) const
    {
        if (plane_warp_) // the plane's own map, the same for every pixel
            return &g == &albedo_grid_ ? plane_warp_->footprint(X, Y)
                                       : tf::PerspectiveWarp(film_map(sp, g)).footprint(X, Y);
        tf::Footprint f;
        try {
            f = tf::PerspectiveWarp(film_map(sp, g)).footprint(X, Y);
        } catch (const Error&) {
            // Seen exactly edge-on: the whole texture's width.
            f.dudx      = g.W;
            f.dvdy      = g.H;
            f.unbounded = true;
        }
        f.centre   = { g.u(sp.s), g.v(sp.t) };
        f.coverage = 1;
        return f;
    }

    // One filtered texture value at footprint f into rgb (colour channels
    // ch); returns the values read.
    long lookup(const tf::Texture& tex, const ColourChannels& ch, const tf::Footprint& f,
                double* rgb) const
    {
        float v[max_channels];
        long r = tf::filter_footprint(tex, o_.filter, f, v);
        for (int c = 0; c < 3; ++c)
            rgb[c] = v[ch.c[c]];
        return r;
    }

    double height(const tf::Footprint& f, double du, double dv) const
    {
        tf::Footprint g = f;
        g.centre.x += du;
        g.centre.y += dv;
        for (int k = 0; k < g.corners; ++k) {
            g.polygon[k].x += du;
            g.polygon[k].y += dv;
        }
        float v[max_channels];
        tf::filter_footprint(*m_.bump, o_.filter, g, v);
        return v[0];
    }

    // The shading normal: Blinn's perturbed normal, or the normal map's, or
    // the geometric one; facing the viewer.
    V3 shading_normal(const SurfacePoint& sp, int X, int Y) const
    {
        V3 n = sp.N;
        if (m_.bump) {
            tf::Footprint f = footprint(sp, bump_grid_, X, Y);
            double du = 0.5 * std::max(1.0, std::max(std::fabs(f.dudx), std::fabs(f.dudy)));
            double dv = 0.5 * std::max(1.0, std::max(std::fabs(f.dvdx), std::fabs(f.dvdy)));
            double hu = (height(f, du, 0) - height(f, -du, 0)) / (2 * du);
            double hv = (height(f, 0, dv) - height(f, 0, -dv)) / (2 * dv);
            // Per unit of s and t: du/ds = su W, dv/dt = -st H.
            double Bs = m_.bump_scale * hu * bump_grid_.su * bump_grid_.W;
            double Bt = -m_.bump_scale * hv * bump_grid_.st * bump_grid_.H;
            n         = blinn_normal(sp, Bs, Bt);
        } else if (m_.normal_map) {
            tf::Footprint f = footprint(sp, normal_grid_, X, Y);
            double c[3];
            lookup(*m_.normal_map, normal_ch_, f, c);
            V3 T = normalize(sp.Ps);
            V3 B = normalize(cross(sp.N, T));
            if (!m_.normals_signed)
                for (double& v : c)
                    v = 2 * v - 1;
            n = normalize(c[0] * T + c[1] * B + c[2] * sp.N);
        }
        return n;
    }

    void env_rgb(const env::Environment& e, const ColourChannels& ch, V3 d, double* rgb) const
    {
        float v[max_channels];
        e.sample(to_env(d), v);
        for (int c = 0; c < 3; ++c)
            rgb[c] = v[ch.c[c]];
    }

    // The environment averaged over the quadrilateral of directions d[4]
    // (corners in order round the pixel) by solid angle: m x m points of
    // the bilinear patch between the corners (m from its angular size and
    // the map's density), each weighted by the solid angle it stands for,
    // |(d_a x d_b) . d| / |d|^3 for the patch point d(a, b). An equal weight
    // would overweight the directions where the patch, normalised onto
    // the sphere, is squeezed (a mirror ball's rim).
    void cone(const V3 d[4], double* rgb) const
    {
        double extent = std::max(length(d[0] - d[2]), length(d[1] - d[3]));
        double want   = std::ceil(extent * l_.env->texels_per_radian());
        int m         = want > 1 ? int(std::min(want, 16.0)) : 1; // (NaN: 1)
        double sum[3] = { 0, 0, 0 }, wsum = 0;
        for (int j = 0; j < m; ++j)
            for (int i = 0; i < m; ++i) {
                double a = (i + 0.5) / m, b = (j + 0.5) / m;
                V3 dir = (1 - a) * (1 - b) * d[0] + a * (1 - b) * d[1] + a * b * d[2]
                         + (1 - a) * b * d[3];
                V3 da      = (1 - b) * (d[1] - d[0]) + b * (d[2] - d[3]);
                V3 db      = (1 - a) * (d[3] - d[0]) + a * (d[2] - d[1]);
                double len = length(dir);
                double w = m == 1 ? 1 : std::fabs(dot(cross(da, db), dir)) / (len * len * len);
                if (!(w > 0) || !std::isfinite(w))
                    continue;
                double v[3];
                env_rgb(*l_.env, env_ch_, dir, v);
                for (int c = 0; c < 3; ++c)
                    sum[c] += w * v[c];
                wsum += w;
            }
        if (!(wsum > 0)) { // a degenerate cone: its first corner alone
            env_rgb(*l_.env, env_ch_, d[0], rgb);
            return;
        }
        for (int c = 0; c < 3; ++c)
            rgb[c] = sum[c] / wsum;
    }

    // The rays through sub-pixel (X, Y)'s corners.
    void corner_rays(int X, int Y, V3 o[4], V3 d[4]) const
    {
        const double cx[4] = { 0, 1, 1, 0 }, cy[4] = { 0, 0, 1, 1 };
        for (int k = 0; k < 4; ++k)
            view_.ray(film(X + cx[k]), film(Y + cy[k]), o[k], d[k]);
    }

    // The mirror reflection over the pixel's reflected cone: each corner
    // ray meets the tangent plane, takes the surface's normal there (the
    // bump's tilt kept) and is reflected.
    void reflection(const SurfacePoint& sp, V3 n, V3 r, int X, int Y, double* rgb) const
    {
        V3 o[4], d[4], rc[4];
        corner_rays(X, Y, o, d);
        const double g00 = dot(sp.Ps, sp.Ps), g01 = dot(sp.Ps, sp.Pt), g11 = dot(sp.Pt, sp.Pt);
        const double det = g00 * g11 - g01 * g01;
        V3 ng            = dot(n, sp.N) < 0 ? -sp.N : sp.N;
        for (int k = 0; k < 4; ++k) {
            rc[k]      = r;
            double den = dot(d[k], ng);
            if (!(std::fabs(den) > 1e-12) || !(det > 0))
                continue;
            double lk = dot(sp.P - o[k], ng) / den;
            if (!(lk > 0))
                continue;
            V3 off   = o[k] + lk * d[k] - sp.P;
            double a = (g11 * dot(off, sp.Ps) - g01 * dot(off, sp.Pt)) / det;
            double b = (g00 * dot(off, sp.Pt) - g01 * dot(off, sp.Ps)) / det;
            V3 nk    = obj_.at(sp.face, sp.s + a, sp.t + b).N;
            if (dot(nk, ng) < 0)
                nk = -nk;
            rc[k] = reflect(d[k], normalize(n + nk - ng));
        }
        cone(rc, rgb);
    }

    // What lies behind everything along sub-pixel (X, Y): the environment
    // through the cone of its corner rays, else black. Worked out only if
    // a ray reaches it (a miss, a partly covered pixel, a transparent
    // surface), once per sub-pixel.
    struct Background {
        const Renderer& r;
        int X, Y;
        bool known    = false;
        double rgb[3] = { 0, 0, 0 };
        const double* get()
        {
            if (!known && r.l_.env) {
                V3 o[4], d[4];
                r.corner_rays(X, Y, o, d);
                r.cone(d, rgb);
            }
            known = true;
            return rgb;
        }
    };

    long sample(int X, int Y, double* rgb, double& coverage) const
    {
        V3 o, d;
        view_.ray(film(X + 0.5), film(Y + 0.5), o, d);
        Background bg { *this, X, Y };
        return trace(o, d, X, Y, 0, bg, rgb, coverage);
    }

    // The colour along the ray o + d l through sub-pixel (X, Y): the
    // surface it meets shaded, over what lies behind it where the opacity
    // map lets that through (up to four surfaces deep), over the
    // background (the environment, else black: then rgb is premultiplied
    // by coverage).
    long trace(V3 o, V3 d, int X, int Y, int depth, Background& bg, double* rgb,
               double& coverage) const
    {
        SurfacePoint sp;
        tf::Footprint fa;
        bool hit = false;
        coverage = 0;
        if (plane_warp_ && depth == 0) {
            fa  = plane_warp_->footprint(X, Y);
            hit = fa.coverage > 0;
            if (hit) {
                sp = obj_.at(0, albedo_grid_.s(fa.centre.x), albedo_grid_.t(fa.centre.y));
                if (!view_.orthographic())
                    d = normalize(sp.P - o);
            }
        } else if (!plane_warp_) {
            double l;
            hit = obj_.intersect(o, d, l, sp);
            if (hit)
                fa = footprint(sp, albedo_grid_, X, Y);
        }
        if (!hit) {
            const double* under = bg.get();
            std::copy(under, under + 3, rgb);
            return 0;
        }
        const double cov = std::min(fa.coverage, 1.0);
        double out[3];
        long reads = shade(sp, fa, d, X, Y, out);
        // Gardner's transparency: the opacity map's value at the footprint.
        double alpha = 1;
        if (m_.opacity) {
            double a[3];
            lookup(*m_.opacity, opacity_ch_, footprint(sp, opacity_grid_, X, Y), a);
            alpha = std::clamp(a[0], 0.0, 1.0);
        }
        double behind[3] = { 0, 0, 0 }, behind_cov = 0;
        if (alpha < 1 && depth < 3)
            reads += trace(sp.P + 1e-7 * d, d, X, Y, depth + 1, bg, behind, behind_cov);
        else if (alpha < 1)
            std::copy(bg.get(), bg.get() + 3, behind);
        const double* under = cov < 1 ? bg.get() : behind; // (unused when covered)
        for (int c = 0; c < 3; ++c) {
            double surface = alpha * out[c] + (1 - alpha) * behind[c];
            rgb[c]         = cov * surface + (1 - cov) * under[c];
        }
        coverage = cov * (alpha + (1 - alpha) * behind_cov);
        return reads;
    }

    // The surface's colour at sp (seen along d; fa the colour texture's
    // footprint) into out[3].
    long shade(const SurfacePoint& sp, const tf::Footprint& fa, V3 d, int X, int Y,
               double* out) const
    {
        long reads     = 0;
        double base[3] = { 1, 1, 1 };
        if (m_.albedo)
            reads += lookup(*m_.albedo, albedo_ch_, fa, base);
        if (m_.solid != SolidKind::none) {
            // The pixel's size on the surface: the square root of its area
            // there (texel area |pu x pv| times texels per pixel |det J|).
            const Grid& g = albedo_grid_;
            double texel =
                length(cross((1 / (g.su * g.W)) * sp.Ps, (1 / (g.st * g.H)) * sp.Pt));
            double jac  = std::fabs(fa.dudx * fa.dvdy - fa.dudy * fa.dvdx);
            double size = std::sqrt(texel * jac) * n_; // per pixel, not per sub-pixel
            if (fa.unbounded || !std::isfinite(size))
                size = 1e30;
            if (!m_.solid_antialias)
                size = 0;
            float s3[3];
            solid_texture(m_.solid, m_.solid_scale * sp.P, m_.solid_scale * size, s3);
            for (int c = 0; c < 3; ++c)
                base[c] *= s3[c];
        }
        out[0] = out[1] = out[2] = 0;
        if (!l_.env && !l_.light) {
            std::copy(base, base + 3, out); // unlit: the texture as it is
        } else {
            V3 n = shading_normal(sp, X, Y);
            if (dot(sp.N, d) > 0) // seen from behind (the plane from below)
                n = -n;
            V3 r = reflect(d, n);
            if (l_.light) {
                double diffuse = m_.kd * std::max(0.0, dot(n, l_.light_dir));
                double spec =
                    m_.ks * std::pow(std::max(0.0, dot(r, l_.light_dir)), m_.exponent);
                for (int c = 0; c < 3; ++c)
                    out[c] += diffuse * base[c] + spec;
            }
            if (l_.env) {
                double D[3] = { 0, 0, 0 }, S[3] = { 0, 0, 0 };
                if (m_.kd != 0) {
                    if (l_.diffuse_map)
                        env_rgb(*l_.diffuse_map, diffuse_ch_, n, D);
                }
                if (m_.ks != 0) {
                    if (l_.specular_map)
                        env_rgb(*l_.specular_map, specular_ch_, r, S);
                    else
                        reflection(sp, n, r, X, Y, S);
                }
                for (int c = 0; c < 3; ++c)
                    out[c] += m_.kd * base[c] * D[c] + m_.ks * S[c];
            }
        }
        return reads;
    }
};

} // namespace

Image render_scene(const Object& object, const View& view, const Material& material,
                   const Lighting& lighting, int width, int height, const SceneOptions& opts,
                   tf::RenderStats* stats)
{
    Image out = image_for_writing(width, height, 4);
    if (material.albedo) {
        const Image& b        = material.albedo->base();
        out.colorspace        = b.colorspace;
        out.source_colorspace = b.source_colorspace;
        out.source_format     = b.source_format;
    }
    Renderer r(object, view, material, lighting, opts);
    std::vector<long> row_reads(std::size_t(height), 0);
    auto t0 = std::chrono::steady_clock::now();
    parallel_for(
        0, height,
        [&](int64_t y0, int64_t y1) {
            for (int64_t y = y0; y < y1; ++y) {
                long reads = 0;
                for (int x = 0; x < width; ++x)
                    reads += r.pixel(x, int(y), out.at(x, int(y)));
                row_reads[std::size_t(y)] = reads;
            }
        },
        1, opts.progress);
    auto t1 = std::chrono::steady_clock::now();
    if (stats) {
        long total = 0;
        for (long v : row_reads)
            total += v;
        stats->seconds         = std::chrono::duration<double>(t1 - t0).count();
        stats->reads_per_pixel = double(total) / (double(width) * height);
    }
    return out;
}

} // namespace texkit::scene
