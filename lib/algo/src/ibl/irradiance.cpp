// Spherical harmonics (projection, windows, their text forms) and the
// lobes and shading made from them: see texkit/algo/ibl/irradiance.h.
#include "texkit/algo/ibl/irradiance.h"

#include <algorithm>
#include <array>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <functional>
#include <limits>
#include <memory>
#include <sstream>

#include "texkit/core/error.h"
#include "texkit/core/limits.h"
#include "texkit/core/math.h"
#include "texkit/core/parallel.h"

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
                k[std::size_t(l * (l + 1) + m)] = std::sqrt((2 * l + 1) / (4 * pi) * ratio);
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
        return pi;
    if (l == 1)
        return 2 * pi / 3;
    if (l % 2)
        return 0;
    // 2 pi (-1)^(l/2 - 1) / ((l + 2)(l - 1)) * l! / (2^l ((l/2)!)^2)
    double binom = 1; // l! / ((l/2)!)^2 / 2^l, built up factor by factor
    for (int k = 1; k <= l / 2; ++k)
        binom *= double(l / 2 + k) / k / 4;
    double sign = (l / 2 - 1) % 2 ? -1 : 1;
    return 2 * pi * sign / ((l + 2) * (l - 1)) * binom;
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

double sh_window_factor(int l, double cutoff)
{
    if (l == 0)
        return 1;
    if (l >= cutoff)
        return 0;
    const double x = pi * l / cutoff;
    return std::pow(std::sin(x) / x, 4);
}

void window_sh(ShCoefficients& sh, double cutoff)
{
    for (int l = 1; l <= sh.order; ++l) {
        const double w = sh_window_factor(l, cutoff);
        for (int i = l * l; i < (l + 1) * (l + 1); ++i)
            for (int c = 0; c < sh.channels; ++c)
                sh.c[std::size_t(i) * sh.channels + c] *= w;
    }
}

namespace {

// The smallest value over the sphere of the irradiance sum_l A_l w_l
// sum_m L_lm Y_lm of one channel (order 2), w_l the window at `cutoff`:
// the best of a Fibonacci lattice of 4096 directions (3 degrees apart; the
// function, of degree 2, has at most two basins) refined by a pattern
// search on the sphere down to steps of 1e-9 radians.
double windowed_irradiance_min(const ShCoefficients& sh, int channel, double cutoff)
{
    double e[9];
    for (int l = 0; l <= 2; ++l)
        for (int i = l * l; i < (l + 1) * (l + 1); ++i)
            e[i] = sh_lambert(l) * sh_window_factor(l, cutoff)
                   * sh.c[std::size_t(i) * std::size_t(sh.channels) + std::size_t(channel)];
    auto f = [&](double theta, double phi) {
        const Vec3 d { float(std::sin(theta) * std::cos(phi)),
                       float(std::sin(theta) * std::sin(phi)), float(std::cos(theta)) };
        double y[9];
        sh_basis(2, d, y);
        double v = 0;
        for (int i = 0; i < 9; ++i)
            v += e[i] * y[i];
        return v;
    };
    constexpr int n = 4096;
    double best = std::numeric_limits<double>::infinity(), bt = 0, bp = 0;
    const double gold = pi * (3 - std::sqrt(5.0));
    for (int k = 0; k < n; ++k) {
        const double z = 1 - (2 * k + 1.0) / n, theta = std::acos(z), phi = gold * k;
        const double v = f(theta, phi);
        if (v < best)
            best = v, bt = theta, bp = phi;
    }
    for (double step = 0.05; step > 1e-9;) {
        bool moved = false;
        for (const auto& [dt, dp] :
             { std::pair { 1.0, 0.0 }, { -1.0, 0.0 }, { 0.0, 1.0 }, { 0.0, -1.0 } }) {
            const double t = bt + dt * step, p = bp + dp * step / std::max(0.05, std::sin(bt));
            const double v = f(t, p);
            if (v < best) {
                best = v, bt = t, bp = p, moved = true;
                break;
            }
        }
        if (!moved)
            step /= 2;
    }
    return best;
}

} // namespace

double auto_sh_window(const ShCoefficients& sh)
{
    if (sh.order != 2)
        throw Error("", option("sh-window") + " auto needs " + option("order")
                            + " 2 (cmgen's search is for three bands)");
    // As cmgen's windowSH with cutoff 0: per colour channel, a bisection
    // between 3 and 13 bands (16 steps at most, to 0.1 of a band) for the
    // widest cutoff whose windowed irradiance is nowhere negative; the
    // narrowest over the channels.
    double cutoff = 13;
    for (int c = 0; c < std::min(3, sh.channels); ++c) {
        double lo = 3, hi = cutoff;
        for (int i = 0; i < 16 && lo + 0.1 < hi; ++i) {
            const double mid                                    = 0.5 * (lo + hi);
            (windowed_irradiance_min(sh, c, mid) < 0 ? hi : lo) = mid;
        }
        cutoff = std::min(cutoff, lo);
    }
    return cutoff;
}

namespace {

// Filament's pre-scaled base: K_lm of the R&H basis times A_l / pi (1, 2/3,
// 1/4 for l = 0, 1, 2), for coefficient i (l m order).
double filament_prescale(int i)
{
    static const double k[9] = { 0.282094791773878, 0.488602511902920, 0.488602511902920,
                                 0.488602511902920, 1.092548430592079, 1.092548430592079,
                                 0.315391565252520, 1.092548430592079, 0.546274215296040 };
    static const double a[9] = { 1, 2.0 / 3, 2.0 / 3, 2.0 / 3, 0.25, 0.25, 0.25, 0.25, 0.25 };
    return k[i] * a[i];
}

} // namespace

std::string filament_sh_key(const ShCoefficients& sh)
{
    if (sh.order != 2 || sh.channels < 3)
        throw Error("filament", "takes the nine coefficients of --order 2 of an RGB "
                                "environment");
    std::string s;
    char buf[96];
    for (int i = 0; i < 9; ++i) {
        const double f  = filament_prescale(i);
        const double* c = &sh.c[std::size_t(i) * std::size_t(sh.channels)];
        std::snprintf(buf, sizeof buf, "%.9g %.9g %.9g\n", f * c[0], f * c[1], f * c[2]);
        s += buf;
    }
    return s;
}

std::string format_sh(const ShCoefficients& sh, ShForm form)
{
    if (form == ShForm::texkit)
        return format_sh(sh);
    // R, G and B (an alpha channel, HDRIs often have one, is left out).
    if (sh.order != 2 || sh.channels < 3)
        throw Error(name_of(sh_form_names, form), "takes the nine coefficients of --order 2 "
                                                  "of an RGB environment");
    auto c = [&](int i, int ch) {
        return sh.c[std::size_t(i) * std::size_t(sh.channels) + std::size_t(ch)];
    };
    std::string s;
    char buf[160];
    if (form == ShForm::filament) {
        static const char* names[9] = { "L00",  "L1-1", "L10", "L11", "L2-2",
                                        "L2-1", "L20",  "L21", "L22" };
        for (int i = 0; i < 9; ++i) {
            const double f = filament_prescale(i);
            std::snprintf(buf, sizeof buf,
                          "(%18.15f, %18.15f, %18.15f); // %s, irradiance, pre-scaled base\n",
                          f * c(i, 0), f * c(i, 1), f * c(i, 2), names[i]);
            s += buf;
        }
        return s;
    }
    if (form == ShForm::gltf) {
        // Babylon's Y_i(d_gl), d_gl = (-x, y, z), against texkit's Y_i(d):
        // the same magnitudes, the sign of Babylon's phase times the sign
        // x takes: -y, z, x, -xy, -yz, 3z^2 - 1, xz, x^2 - y^2.
        static const double sign[9] = { 1, -1, 1, 1, -1, -1, 1, 1, 1 };
        s                           = "[";
        for (int i = 0; i < 9; ++i) {
            const double f = sign[i] * sh_lambert(i == 0 ? 0 : i < 4 ? 1 : 2);
            std::snprintf(buf, sizeof buf, "%s[%.9g, %.9g, %.9g]", i == 0 ? "" : ", ",
                          f * c(i, 0), f * c(i, 1), f * c(i, 2));
            s += buf;
        }
        return s + "]\n";
    }
    // three.js: L'(d) = L(M^-1 d) with M d = (z, y, -x), so L'_i = integral of
    // L(d) Y_i(M d): Y(M d) in texkit's basis, term by term (y -> y, z -> -x,
    // x -> z, xy -> yz, yz -> -xy, xz -> -xz; 3z^2 - 1 -> 3x^2 - 1 =
    // -(3z^2 - 1)/2 + 3(x^2 - y^2)/2, x^2 - y^2 -> z^2 - y^2 = (3z^2 - 1)/2 +
    // (x^2 - y^2)/2, with K20 / K22 = 1 / sqrt(3)).
    const double h = std::sqrt(3.0) / 2;
    s              = "{\"type\": \"LightProbe\", \"intensity\": 1, \"sh\": [";
    for (int i = 0; i < 9; ++i)
        for (int ch = 0; ch < 3; ++ch) {
            double v = 0;
            switch (i) {
            case 0: v = c(0, ch); break;
            case 1: v = c(1, ch); break;
            case 2: v = -c(3, ch); break;
            case 3: v = c(2, ch); break;
            case 4: v = c(5, ch); break;
            case 5: v = -c(4, ch); break;
            case 6: v = -0.5 * c(6, ch) + h * c(8, ch); break;
            case 7: v = -c(7, ch); break;
            case 8: v = h * c(6, ch) + 0.5 * c(8, ch); break;
            }
            std::snprintf(buf, sizeof buf, "%s%.9g", i + ch == 0 ? "" : ", ", v);
            s += buf;
        }
    return s + "]}\n";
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
