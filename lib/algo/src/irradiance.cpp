#include "texkit/algo/irradiance.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <cstdio>
#include <fstream>
#include <functional>
#include <memory>
#include <sstream>

#include "texkit/core/limits.h"
#include "texkit/core/error.h"
#include "texkit/core/parallel.h"
#include "texkit/algo/pyramid.h"

namespace texkit::env {

// ---- Spherical harmonics ---------------------------------------------------

void sh_basis(int order, Vec3 d, double* out)
{
    // Real SH without the Condon-Shortley phase (R&H's signs):
    //   Y_l0 = K_l0 P_l0(z), Y_l+-m = sqrt(2) K_lm P~_lm(z) {Re, Im}(x + iy)^m
    // where P~_lm = P_lm / (1 - z^2)^(m/2), by the usual recurrences.
    // K_lm = sqrt((2l+1)/(4 pi) (l-m)!/(l+m)!), computed once (order <= 16).
    static const std::vector<double> norms = [] {
        std::vector<double> k(std::size_t(sh_count(16)));
        for (int l = 0; l <= 16; ++l)
            for (int m = 0; m <= l; ++m) {
                double ratio = 1;
                for (int f = l - m + 1; f <= l + m; ++f)
                    ratio /= f;
                k[std::size_t(l * (l + 1) + m)] = std::sqrt((2 * l + 1) / (4 * M_PI) * ratio);
            }
        return k;
    }();
    const double x = d.x, y = d.y, z = d.z;
    double re = 1, im = 0; // (x + iy)^m
    double pmm = 1;        // P~_mm = (2m - 1)!!
    for (int m = 0; m <= order; ++m) {
        if (m > 0) {
            double r = re * x - im * y;
            im       = re * y + im * x;
            re       = r;
            pmm *= 2 * m - 1;
        }
        double p_prev = 0, p = pmm; // P~_(l-1)m, P~_lm for l = m
        for (int l = m; l <= order; ++l) {
            if (l > m) {
                double next = ((2 * l - 1) * z * p - (l + m - 1) * p_prev) / (l - m);
                p_prev      = p;
                p           = next;
            }
            double k_lm = norms[l * (l + 1) + m];
            if (m == 0) {
                out[l * (l + 1)] = k_lm * p;
            } else {
                out[l * (l + 1) + m] = M_SQRT2 * k_lm * p * re;
                out[l * (l + 1) - m] = M_SQRT2 * k_lm * p * im;
            }
        }
    }
}

double sh_lambert(int l)
{
    if (l == 0)
        return M_PI;
    if (l == 1)
        return 2 * M_PI / 3;
    if (l % 2)
        return 0;
    // 2 pi (-1)^(l/2 - 1) / ((l + 2)(l - 1)) * l! / (2^l ((l/2)!)^2)
    double binom = 1; // l! / ((l/2)!)^2 / 2^l, built up factor by factor
    for (int k = 1; k <= l / 2; ++k)
        binom *= double(l / 2 + k) / k / 4;
    double sign = (l / 2 - 1) % 2 ? -1 : 1;
    return 2 * M_PI * sign / ((l + 2) * (l - 1)) * binom;
}

Quadrature gauss_legendre(int n)
{
    Quadrature q;
    for (int i = 0; i < n; ++i) {
        double z = std::cos(M_PI * (i + 0.75) / (n + 0.5)), pp = 0;
        for (int it = 0; it < 100; ++it) {
            double p1 = 1, p2 = 0;
            for (int j = 1; j <= n; ++j) {
                double p3 = p2;
                p2        = p1;
                p1        = ((2 * j - 1) * z * p2 - (j - 1) * p3) / j;
            }
            pp        = n * (z * p1 - p2) / (z * z - 1);
            double dz = p1 / pp;
            z -= dz;
            if (std::fabs(dz) < 1e-15)
                break;
        }
        q.x.push_back(z);
        q.w.push_back(2 / ((1 - z * z) * pp * pp));
    }
    return q;
}

double legendre(int l, double t)
{
    double p0 = 1, p1 = t;
    if (l == 0)
        return 1;
    for (int k = 2; k <= l; ++k) {
        double p2 = ((2 * k - 1) * t * p1 - (k - 1) * p0) / k;
        p0        = p1;
        p1        = p2;
    }
    return p1;
}

double sh_phong(int l, double e)
{
    // 2 pi * integral over the hemisphere of P_l(cos t) (e+1)/(2 pi) cos^e t
    // = (e + 1) * integral_0^1 P_l(t) t^e dt, by 96-point Gauss-Legendre
    // mapped to [0, 1] (nodes computed once).
    static const Quadrature q = gauss_legendre(96);
    double sum                = 0;
    for (std::size_t i = 0; i < q.x.size(); ++i) {
        double t = 0.5 * (q.x[i] + 1);
        sum += 0.5 * q.w[i] * legendre(l, t) * std::pow(t, e);
    }
    return (e + 1) * sum;
}

ShCoefficients project_sh(const Environment& env, int order)
{
    ShCoefficients sh;
    sh.order     = order;
    sh.channels  = env.channels();
    const int nk = sh_count(order), nc = env.channels();
    sh.c.assign(std::size_t(nk) * nc, 0.0);
    // Per-row partial sums, added in row order: the same bytes for any
    // thread count.
    for (int i = 0; i < env.images(); ++i) {
        const int w = env.image_width(i), h = env.image_height(i);
        std::vector<double> rows(std::size_t(h) * nk * nc, 0.0);
        parallel_for(
            0, h,
            [&](int64_t y0, int64_t y1) {
                std::vector<double> y_lm(nk);
                for (int64_t y = y0; y < y1; ++y) {
                    double* acc = &rows[std::size_t(y) * nk * nc];
                    for (int x = 0; x < w; ++x) {
                        Environment::Texel t = env.texel(i, x, int(y));
                        if (t.omega == 0)
                            continue;
                        sh_basis(order, t.dir, y_lm.data());
                        for (int k = 0; k < nk; ++k) {
                            double b = y_lm[k] * t.omega;
                            for (int c = 0; c < nc; ++c)
                                acc[k * nc + c] += b * t.value[c];
                        }
                    }
                }
            },
            4);
        for (int y = 0; y < h; ++y)
            for (std::size_t j = 0; j < sh.c.size(); ++j)
                sh.c[j] += rows[std::size_t(y) * nk * nc + j];
    }
    return sh;
}

std::string format_sh(const ShCoefficients& sh)
{
    std::string s;
    char buf[64];
    for (int l = 0; l <= sh.order; ++l)
        for (int m = -l; m <= l; ++m) {
            std::snprintf(buf, sizeof buf, "%d %d", l, m);
            s += buf;
            for (int c = 0; c < sh.channels; ++c) {
                std::snprintf(buf, sizeof buf, " %.9g",
                              sh.c[std::size_t(l * (l + 1) + m) * sh.channels + c]);
                s += buf;
            }
            s += "\n";
        }
    return s;
}

ShCoefficients parse_sh(const std::string& text, const std::string& file)
{
    std::istringstream in(text);
    std::string line;
    std::vector<std::vector<double>> rows;
    int lineno = 0;
    while (std::getline(in, line)) {
        ++lineno;
        if (line.find_first_not_of(" \t\r") == std::string::npos || line[0] == '#')
            continue;
        std::istringstream ls(line);
        long l, m;
        if (!(ls >> l >> m))
            throw Error(file, "line " + std::to_string(lineno) + ": expected 'l m values...'");
        std::vector<double> v;
        double x;
        while (ls >> x)
            v.push_back(x);
        if (!ls.eof() || v.empty())
            throw Error(file,
                        "line " + std::to_string(lineno) + ": expected numbers after l m");
        std::size_t k = rows.size();
        long want_l   = long(std::sqrt(double(k)));
        long want_m   = long(k) - want_l * (want_l + 1);
        if (l != want_l || m != want_m)
            throw Error(file, "line " + std::to_string(lineno) + ": expected l m = "
                                  + std::to_string(want_l) + " " + std::to_string(want_m)
                                  + " (coefficients in order l = 0.., m = -l..l)");
        if (!rows.empty() && v.size() != rows[0].size())
            throw Error(file, "line " + std::to_string(lineno) + ": " + std::to_string(v.size())
                                  + " values, the first line has "
                                  + std::to_string(rows[0].size()));
        if (v.size() > std::size_t(max_channels) || l > 16)
            throw Error(file, "line " + std::to_string(lineno)
                                  + ": more than 64 values or an order above 16");
        rows.push_back(v);
    }
    int order = int(std::sqrt(double(rows.size()))) - 1;
    if (rows.empty() || sh_count(order) != int(rows.size()))
        throw Error(file, "expected (order+1)^2 coefficient lines, got "
                              + std::to_string(rows.size()));
    ShCoefficients sh;
    sh.order    = order;
    sh.channels = int(rows[0].size());
    for (auto& r : rows)
        sh.c.insert(sh.c.end(), r.begin(), r.end());
    return sh;
}

// ---- Exact convolution -------------------------------------------------------

ExactIrradiance::ExactIrradiance(const Environment& env) : channels_(env.channels())
{
    const int nc      = channels_;
    std::size_t total = 0;
    for (int i = 0; i < env.images(); ++i)
        total += std::size_t(env.image_width(i)) * env.image_height(i);
    // Blocks of b x b texels: about N/b^2 whole blocks plus the ~sqrt(N)/b
    // the horizon crosses, b^2 texels each, per output texel; b ~ N^(1/6)
    // balances the two.
    const int b =
        std::max(4, std::min(32, int(std::lround(1.5 * std::pow(double(total), 1.0 / 6)))));
    for (int i = 0; i < env.images(); ++i) {
        const int w = env.image_width(i), h = env.image_height(i);
        for (int by = 0; by < h; by += b)
            for (int bx = 0; bx < w; bx += b) {
                Block blk;
                blk.begin  = dirs_.size();
                blk.moment = moments_.size();
                moments_.resize(moments_.size() + 3 * std::size_t(nc), 0.0);
                double cx = 0, cy = 0, cz = 0;
                for (int y = by; y < std::min(h, by + b); ++y)
                    for (int x = bx; x < std::min(w, bx + b); ++x) {
                        Environment::Texel t = env.texel(i, x, y);
                        if (t.omega == 0)
                            continue;
                        dirs_.push_back(t.dir);
                        omegas_.push_back(t.omega);
                        for (int c = 0; c < nc; ++c) {
                            double wt = t.omega * t.value[c];
                            weights_.push_back(wt);
                            moments_[blk.moment + 3 * c] += wt * t.dir.x;
                            moments_[blk.moment + 3 * c + 1] += wt * t.dir.y;
                            moments_[blk.moment + 3 * c + 2] += wt * t.dir.z;
                        }
                        cx += t.omega * t.dir.x;
                        cy += t.omega * t.dir.y;
                        cz += t.omega * t.dir.z;
                    }
                blk.end = dirs_.size();
                if (blk.end == blk.begin) {
                    moments_.resize(blk.moment);
                    continue;
                }
                blk.centre    = normalize({ float(cx), float(cy), float(cz) });
                float min_cos = 1;
                for (std::size_t k = blk.begin; k < blk.end; ++k)
                    min_cos = std::min(min_cos, dot(dirs_[k], blk.centre));
                min_cos        = std::max(-1.0f, std::min(1.0f, min_cos));
                blk.sin_radius = std::sqrt(1 - min_cos * min_cos) + 1e-5f;
                blk.radius     = std::asin(std::min(1.0f, blk.sin_radius));
                if (min_cos < 0) // wider than a hemisphere: always texel by texel
                    blk.sin_radius = 2;
                blocks_.push_back(blk);
            }
    }
}

void ExactIrradiance::irradiance(Vec3 n, double* out) const
{
    const int nc = channels_;
    for (int c = 0; c < nc; ++c)
        out[c] = 0;
    const double nx = n.x, ny = n.y, nz = n.z;
    for (const Block& blk : blocks_) {
        float t = dot(n, blk.centre);
        if (t >= blk.sin_radius) { // all above the horizon: linear
            const double* m = &moments_[blk.moment];
            for (int c = 0; c < nc; ++c)
                out[c] += nx * m[3 * c] + ny * m[3 * c + 1] + nz * m[3 * c + 2];
        } else if (t > -blk.sin_radius) { // the horizon crosses it
            for (std::size_t k = blk.begin; k < blk.end; ++k) {
                const Vec3& d = dirs_[k];
                double cosine = nx * d.x + ny * d.y + nz * d.z;
                if (cosine <= 0)
                    continue;
                const double* wt = &weights_[k * nc];
                for (int c = 0; c < nc; ++c)
                    out[c] += cosine * wt[c];
            }
        }
    }
}

// Sums weight(r.w) L omega (into sum) and weight(r.w) omega (into *wsum)
// over the texels above the horizon of r, skipping blocks whose largest
// possible cosine gives less than 1e-12 of weight(1) (weight grows with the
// cosine).
template <class Weight>
void ExactIrradiance::lobe_sum(Vec3 r, Weight weight, double* sum, double* wsum) const
{
    const int nc = channels_;
    for (int c = 0; c < nc; ++c)
        sum[c] = 0;
    *wsum                   = 0;
    const double negligible = 1e-12 * weight(1.0);
    for (const Block& blk : blocks_) {
        if (blk.sin_radius < 1) {
            double a   = std::acos(std::max(-1.0f, std::min(1.0f, dot(r, blk.centre))));
            double rad = blk.radius;
            if (a - rad > M_PI / 2 || weight(std::cos(std::max(0.0, a - rad))) < negligible)
                continue;
        }
        for (std::size_t k = blk.begin; k < blk.end; ++k) {
            const Vec3& d = dirs_[k];
            double cosine = double(r.x) * d.x + double(r.y) * d.y + double(r.z) * d.z;
            if (cosine <= 0)
                continue;
            double w         = weight(cosine);
            const double* wt = &weights_[k * nc];
            for (int c = 0; c < nc; ++c)
                sum[c] += w * wt[c];
            *wsum += w * omegas_[k];
        }
    }
}

void ExactIrradiance::phong(Vec3 r, double e, double* out) const
{
    double wsum;
    lobe_sum(
        r, [e](double c) { return std::pow(c, e); }, out, &wsum);
}

void ExactIrradiance::ggx(Vec3 r, double alpha, double* out) const
{
    // Weight of a direction at cosine c from r: c * D(h), (n.h)^2 = (1+c)/2.
    const double a2 = alpha * alpha;
    double wsum;
    lobe_sum(
        r,
        [a2](double c) {
            double nh2 = 0.5 * (1 + c), q = nh2 * (a2 - 1) + 1;
            return c * a2 / (M_PI * q * q);
        },
        out, &wsum);
    for (int c = 0; c < channels_; ++c)
        out[c] = wsum > 0 ? out[c] / wsum : 0;
}

// ---- Lobes from SH, shading -------------------------------------------------

ShMap::ShMap(const ShCoefficients& sh, const std::vector<double>& kernel)
    : order_(sh.order), nc_(sh.channels)
{
    e_lm_.resize(sh.c.size());
    for (int l = 0; l <= order_; ++l)
        for (int m = -l; m <= l; ++m)
            for (int c = 0; c < nc_; ++c) {
                std::size_t k = std::size_t(l * (l + 1) + m) * nc_ + c;
                e_lm_[k]      = kernel[std::size_t(l)] * sh.c[k];
            }
}

void ShMap::operator()(Vec3 n, double* out) const
{
    double y_lm[17 * 17];
    sh_basis(order_, n, y_lm);
    for (int c = 0; c < nc_; ++c) {
        double v = 0;
        for (int k = 0; k < sh_count(order_); ++k)
            v += e_lm_[std::size_t(k) * nc_ + c] * y_lm[k];
        out[c] = v;
    }
}

Image sphere_normals(int size)
{
    Image n(size, size, 3);
    for (int y = 0; y < size; ++y)
        for (int x = 0; x < size; ++x) {
            double a = 2 * (x + 0.5) / size - 1, b = 1 - 2 * (y + 0.5) / size;
            double r2 = a * a + b * b;
            float* p  = n.at(x, y);
            if (r2 < 1) {
                p[0] = float(a);
                p[1] = float(b);
                p[2] = float(std::sqrt(1 - r2));
            } else {
                p[0] = p[1] = p[2] = 0;
            }
        }
    return n;
}

} // namespace texkit::env
