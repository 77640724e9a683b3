#include "texkit/algo/irradiance.h"

#include <algorithm>
#include <array>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <cstdio>
#include <fstream>
#include <functional>
#include <limits>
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

double sh_window_factor(int l, double cutoff)
{
    if (l == 0)
        return 1;
    if (l >= cutoff)
        return 0;
    const double x = M_PI * l / cutoff;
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
    const double gold = M_PI * (3 - std::sqrt(5.0));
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
        // K_lm of the R&H basis times A_l / pi: 1, 2/3, 1/4 for l = 0, 1, 2.
        static const double k[9] = { 0.282094791773878, 0.488602511902920, 0.488602511902920,
                                     0.488602511902920, 1.092548430592079, 1.092548430592079,
                                     0.315391565252520, 1.092548430592079, 0.546274215296040 };
        static const double a[9] = {
            1, 2.0 / 3, 2.0 / 3, 2.0 / 3, 0.25, 0.25, 0.25, 0.25, 0.25
        };
        static const char* names[9] = { "L00",  "L1-1", "L10", "L11", "L2-2",
                                        "L2-1", "L20",  "L21", "L22" };
        for (int i = 0; i < 9; ++i) {
            const double f = k[i] * a[i];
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

// ---- Exact convolution -------------------------------------------------------

ExactIrradiance::ExactIrradiance(const Environment& env) : channels_(env.channels())
{
    const int nc = channels_;
    // The nodes, each image's quadtree split depth first: a node's texels
    // are one stretch of the slots, placed by the images' sizes alone (so
    // the leaves fill in parallel, the same for any thread count).
    struct Rect {
        int image, x0, y0, x1, y1;
    };
    std::vector<Rect> rects;
    std::vector<int> leaves;
    std::size_t at = 0;
    auto split     = [&](auto&& self, int id) -> void {
        const Rect r = rects[std::size_t(id)];
        const int w = r.x1 - r.x0, h = r.y1 - r.y0;
        blocks_[std::size_t(id)].begin = at;
        if (w <= leaf && h <= leaf) {
            at += std::size_t(w) * std::size_t(h);
            blocks_[std::size_t(id)].end = at;
            leaves.push_back(id);
            return;
        }
        const int xs[3] = { r.x0, w > leaf ? r.x0 + w / 2 : r.x1, r.x1 };
        const int ys[3] = { r.y0, h > leaf ? r.y0 + h / 2 : r.y1, r.y1 };
        const int first = int(blocks_.size());
        for (int j = 0; j < 2; ++j)
            for (int i = 0; i < 2; ++i)
                if (xs[i] < xs[i + 1] && ys[j] < ys[j + 1]) {
                    rects.push_back({ r.image, xs[i], ys[j], xs[i + 1], ys[j + 1] });
                    blocks_.emplace_back();
                }
        const int children                = int(blocks_.size()) - first;
        blocks_[std::size_t(id)].first    = first;
        blocks_[std::size_t(id)].children = children;
        for (int k = first; k < first + children; ++k) // (blocks_ grows meanwhile)
            self(self, k);
        blocks_[std::size_t(id)].end = at;
    };
    for (int i = 0; i < env.images(); ++i) {
        roots_.push_back(int(blocks_.size()));
        rects.push_back({ i, 0, 0, env.image_width(i), env.image_height(i) });
        blocks_.emplace_back();
        split(split, roots_.back());
    }
    const std::size_t total = at, nodes = blocks_.size();
    // (Not zeroed here: each slot is written by its leaf's task.)
    dirs_.reset(new float[3 * total]);
    omegas_.reset(new double[total]);
    weights_.reset(new double[total * std::size_t(nc)]);
    moments_.assign(nodes * 3 * std::size_t(nc), 0.0);
    std::vector<double> csum(nodes * 3, 0.0); // omega w, for the centres
    // The leaves, their texels and sums; a leaf's cone from its texels.
    parallel_for(0, int64_t(leaves.size()), [&](int64_t k0, int64_t k1) {
        for (int64_t k = k0; k < k1; ++k) {
            const int id  = leaves[std::size_t(k)];
            const Rect& p = rects[std::size_t(id)];
            Block& blk    = blocks_[std::size_t(id)];
            double* m     = &moments_[std::size_t(id) * 3 * std::size_t(nc)];
            double* cs    = &csum[std::size_t(id) * 3];
            std::size_t j = blk.begin;
            for (int y = p.y0; y < p.y1; ++y)
                for (int x = p.x0; x < p.x1; ++x, ++j) {
                    Environment::Texel t = env.texel(p.image, x, y);
                    if (t.omega == 0) { // (outside a probe's disc: adds nothing)
                        std::fill_n(&dirs_[3 * j], 3, 0.0f);
                        omegas_[j] = 0;
                        std::fill_n(&weights_[j * std::size_t(nc)], nc, 0.0);
                        continue;
                    }
                    blk.empty    = false;
                    dirs_[3 * j] = t.dir.x, dirs_[3 * j + 1] = t.dir.y,
                              dirs_[3 * j + 2] = t.dir.z;
                    omegas_[j]                 = t.omega;
                    for (int c = 0; c < nc; ++c) {
                        double wt                                      = t.omega * t.value[c];
                        weights_[j * std::size_t(nc) + std::size_t(c)] = wt;
                        m[3 * c] += wt * t.dir.x;
                        m[3 * c + 1] += wt * t.dir.y;
                        m[3 * c + 2] += wt * t.dir.z;
                    }
                    cs[0] += t.omega * t.dir.x;
                    cs[1] += t.omega * t.dir.y;
                    cs[2] += t.omega * t.dir.z;
                }
            if (blk.empty)
                continue;
            blk.centre    = normalize({ float(cs[0]), float(cs[1]), float(cs[2]) });
            float min_cos = 1;
            for (std::size_t i = blk.begin; i < blk.end; ++i)
                if (omegas_[i] != 0)
                    min_cos = std::min(min_cos, dot(direction(i), blk.centre));
            min_cos        = std::max(-1.0f, std::min(1.0f, min_cos));
            blk.sin_radius = std::sqrt(1 - min_cos * min_cos) + 1e-5f;
            blk.radius     = std::asin(std::min(1.0f, blk.sin_radius));
            if (min_cos < 0) // wider than a hemisphere: never wholly above or below
                blk.sin_radius = 2;
        }
    });
    // The other nodes from their children (which come after them): the
    // sums added up, the cone around the children's cones.
    for (std::size_t id = nodes; id-- > 0;) {
        Block& blk = blocks_[id];
        if (blk.first < 0)
            continue;
        double* m  = &moments_[id * 3 * std::size_t(nc)];
        double* cs = &csum[id * 3];
        for (int k = blk.first; k < blk.first + blk.children; ++k) {
            if (blocks_[std::size_t(k)].empty)
                continue;
            blk.empty = false;
            for (int i = 0; i < 3 * nc; ++i)
                m[i] += moments_[std::size_t(k) * 3 * std::size_t(nc) + std::size_t(i)];
            for (int i = 0; i < 3; ++i)
                cs[i] += csum[std::size_t(k) * 3 + std::size_t(i)];
        }
        if (blk.empty)
            continue;
        blk.centre = normalize({ float(cs[0]), float(cs[1]), float(cs[2]) });
        double rad = 0;
        for (int k = blk.first; k < blk.first + blk.children; ++k) {
            const Block& child = blocks_[std::size_t(k)];
            if (!child.empty)
                rad = std::max(rad, std::acos(std::clamp(double(dot(blk.centre, child.centre)),
                                                         -1.0, 1.0))
                                        + child.radius + 1e-6);
        }
        blk.radius     = float(std::min(M_PI, rad));
        blk.sin_radius = rad >= M_PI / 2 ? 2.0f : float(std::sin(rad)) + 1e-5f;
    }
}

// The sums are kept in locals: out may alias nothing, but the compiler
// cannot know.
template <int NC> void ExactIrradiance::irradiance_fixed(Vec3 n, double* out) const
{
    const int nc             = NC > 0 ? NC : channels_;
    double acc[max_channels] = {};
    const double nx = n.x, ny = n.y, nz = n.z;
    int stack[256], sp = 0; // (depth <= 32 levels, at most 4 children each)
    for (int root : roots_)
        stack[sp++] = root;
    while (sp > 0) {
        const int id     = stack[--sp];
        const Block& blk = blocks_[std::size_t(id)];
        if (blk.empty)
            continue;
        const float t = dot(n, blk.centre);
        if (t >= blk.sin_radius) { // all above the horizon: linear
            const double* m = &moments_[std::size_t(id) * 3 * std::size_t(nc)];
            for (int c = 0; c < nc; ++c)
                acc[c] += nx * m[3 * c] + ny * m[3 * c + 1] + nz * m[3 * c + 2];
        } else if (t > -blk.sin_radius) { // the horizon crosses it
            if (blk.first >= 0) {
                for (int k = blk.first; k < blk.first + blk.children; ++k)
                    stack[sp++] = k;
                continue;
            }
            for (std::size_t k = blk.begin; k < blk.end; ++k) {
                const Vec3 d        = direction(k);
                const double cosine = nx * d.x + ny * d.y + nz * d.z;
                if (cosine <= 0)
                    continue;
                const double* wt = &weights_[k * std::size_t(nc)];
                for (int c = 0; c < nc; ++c)
                    acc[c] += cosine * wt[c];
            }
        }
    }
    std::copy_n(acc, nc, out);
}

void ExactIrradiance::irradiance(Vec3 n, double* out) const
{
    with_channels(channels_,
                  [&](auto fixed) { irradiance_fixed<decltype(fixed)::value>(n, out); });
}

// Sums weight(r.w) L omega (into sum) and weight(r.w) omega (into *wsum)
// over the texels above the horizon of r, skipping nodes whose largest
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
    int stack[256], sp = 0;
    for (int root : roots_)
        stack[sp++] = root;
    while (sp > 0) {
        const Block& blk = blocks_[std::size_t(stack[--sp])];
        if (blk.empty)
            continue;
        if (blk.sin_radius < 1) {
            double a   = std::acos(std::max(-1.0f, std::min(1.0f, dot(r, blk.centre))));
            double rad = blk.radius;
            if (a - rad > M_PI / 2 || weight(std::cos(std::max(0.0, a - rad))) < negligible)
                continue;
        }
        if (blk.first >= 0) {
            for (int k = blk.first; k < blk.first + blk.children; ++k)
                stack[sp++] = k;
            continue;
        }
        for (std::size_t k = blk.begin; k < blk.end; ++k) {
            const Vec3 d  = direction(k);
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

// ---- The tree of texels ------------------------------------------------------

namespace {

thread_local std::size_t lobe_visits = 0;
thread_local std::size_t lobe_texels = 0; // of them texels

// The second, third and fourth moments' components: xx xy xz yy yz zz,
// xxx xxy xxz xyy xyz xzz yyy yyz yzz zzz, and xxxx xxxy ... zzzz.
constexpr int pairs[6][2]    = { { 0, 0 }, { 0, 1 }, { 0, 2 }, { 1, 1 }, { 1, 2 }, { 2, 2 } };
constexpr int triples[10][3] = { { 0, 0, 0 }, { 0, 0, 1 }, { 0, 0, 2 }, { 0, 1, 1 },
                                 { 0, 1, 2 }, { 0, 2, 2 }, { 1, 1, 1 }, { 1, 1, 2 },
                                 { 1, 2, 2 }, { 2, 2, 2 } };
constexpr int quads[15][4]   = { { 0, 0, 0, 0 }, { 0, 0, 0, 1 }, { 0, 0, 0, 2 }, { 0, 0, 1, 1 },
                                 { 0, 0, 1, 2 }, { 0, 0, 2, 2 }, { 0, 1, 1, 1 }, { 0, 1, 1, 2 },
                                 { 0, 1, 2, 2 }, { 0, 2, 2, 2 }, { 1, 1, 1, 1 }, { 1, 1, 1, 2 },
                                 { 1, 1, 2, 2 }, { 1, 2, 2, 2 }, { 2, 2, 2, 2 } };
// Where each pair (i, j) sits among the second moments.
constexpr int pair_at[3][3] = { { 0, 1, 2 }, { 1, 3, 4 }, { 2, 4, 5 } };

// Where the moment of the (ascending) indices idx[0..n) sits in a
// Sums' m: 0, 1 + i, 4 + pair, 10 + triple, 20 + quad.
int moment_at(const int* idx, int n)
{
    switch (n) {
    case 0: return 0;
    case 1: return 1 + idx[0];
    case 2: return 4 + pair_at[idx[0]][idx[1]];
    case 3:
        for (int t = 0; t < 10; ++t)
            if (std::equal(idx, idx + 3, triples[t]))
                return 10 + t;
        break;
    case 4:
        for (int q = 0; q < 15; ++q)
            if (std::equal(idx, idx + 4, quads[q]))
                return 20 + q;
        break;
    }
    return -1;
}

// The parallel-axis rule for a fourth moment: the product of (e_t + d_t)
// over its four indices, expanded over the 16 subsets of them that take e:
// per term the moment of that subset and the indices that take d. Made
// once (the tree's build runs it for every child of every node).
struct ShiftTerm {
    int at;   // in a Sums' m
    int n_d;  // how many of d's components multiply it
    int d[4]; // which
};
using ShiftTable = std::array<std::array<ShiftTerm, 16>, 15>;
const ShiftTable& fourth_shift_terms()
{
    static const ShiftTable table = [] {
        ShiftTable t {};
        for (int q = 0; q < 15; ++q)
            for (int mask = 0; mask < 16; ++mask) {
                int idx[4], k = 0;
                ShiftTerm& term = t[std::size_t(q)][std::size_t(mask)];
                for (int b = 0; b < 4; ++b) {
                    if (mask & (1 << b))
                        idx[k++] = quads[q][b];
                    else
                        term.d[term.n_d++] = quads[q][b];
                }
                term.at = moment_at(idx, k);
            }
        return t;
    }();
    return table;
}

// The 35 monomials of d = (dx, dy, dz) up to the fourth degree, in Sums'
// order (1, d, the pairs, the triples, the quads): made once per texel for
// all of its sums.
void monomials(double dx, double dy, double dz, double (&mono)[35])
{
    const double d[3] = { dx, dy, dz };
    mono[0]           = 1;
    for (int i = 0; i < 3; ++i)
        mono[1 + i] = d[i];
    for (int p = 0; p < 6; ++p)
        mono[4 + p] = d[pairs[p][0]] * d[pairs[p][1]];
    for (int t = 0; t < 10; ++t)
        mono[10 + t] = d[triples[t][0]] * d[triples[t][1]] * d[triples[t][2]];
    for (int q = 0; q < 15; ++q)
        mono[20 + q] = d[quads[q][0]] * d[quads[q][1]] * d[quads[q][2]] * d[quads[q][3]];
}

// Moments being summed, in double: m, m (d - c), m (d - c)(d - c)^T, the
// third and (for the bounds of omega and mass) the fourth, in that order;
// `n` (10, 20 or 35) says up to which.
struct Sums {
    double m[35] = {};
    // w times a texel's monomials (as monomials() gives them), up to n.
    void add(double w, const double (&mono)[35], int n)
    {
        for (int i = 0; i < n; ++i)
            m[i] += w * mono[i];
    }
    // Moments about another centre (d: that centre less this one), by the
    // parallel-axis rule: with e = x - that centre, x - this = e + d.
    // `from` as m, up to n.
    void add_shifted(const float* from, double dx, double dy, double dz, int n = 20)
    {
        const double d[3] = { dx, dy, dz };
        const double m0   = from[0];
        const double l[3] = { from[1], from[2], from[3] };
        auto S            = [&](int i, int j) { return double(from[4 + pair_at[i][j]]); };
        m[0] += m0;
        for (int i = 0; i < 3; ++i)
            m[1 + i] += l[i] + m0 * d[i];
        for (int p = 0; p < 6; ++p) {
            const int i = pairs[p][0], j = pairs[p][1];
            m[4 + p] += S(i, j) + l[i] * d[j] + d[i] * l[j] + m0 * d[i] * d[j];
        }
        for (int t = 0; t < 10 && n > 10; ++t) {
            const int i = triples[t][0], j = triples[t][1], k = triples[t][2];
            m[10 + t] += from[10 + t] + d[i] * S(j, k) + d[j] * S(i, k) + d[k] * S(i, j)
                         + d[i] * d[j] * l[k] + d[i] * d[k] * l[j] + d[j] * d[k] * l[i]
                         + m0 * d[i] * d[j] * d[k];
        }
        if (n <= 20)
            return;
        const ShiftTable& terms = fourth_shift_terms();
        for (int q = 0; q < 15; ++q) {
            double s = 0;
            for (const ShiftTerm& t : terms[std::size_t(q)]) {
                double dd = 1;
                for (int b = 0; b < t.n_d; ++b)
                    dd *= d[t.d[b]];
                s += dd * from[t.at];
            }
            m[20 + q] += s;
        }
    }
    void store(float* to, int n = 20) const
    {
        for (int i = 0; i < n; ++i)
            to[i] = float(m[i]);
    }
};

} // namespace

std::size_t LobeTree::last_visits()
{
    return lobe_visits;
}

std::size_t LobeTree::last_texels()
{
    return lobe_texels;
}

namespace {

// A leaf's largest side. 8x8 rather than 4x4: a quarter of the nodes (a
// 4096x2048 input's tree 0.5 GB -> 0.25 GB, built faster), for about the
// same search (a leaf is split texel by texel only near a narrow lobe's
// peak); 16x16 doubled the search on a 1024x512 input.
constexpr int leaf_side = 8;

// The quadtree's split of [x0, x1) x [y0, y1): the halves of each side
// longer than leaf_side (a leaf when neither is); returns how many
// rectangles.
int split_rect(int x0, int y0, int x1, int y1, int (&rects)[4][4])
{
    const int xm = x1 - x0 > leaf_side ? (x0 + x1 + 1) / 2 : x1;
    const int ym = y1 - y0 > leaf_side ? (y0 + y1 + 1) / 2 : y1;
    int n        = 0;
    for (const auto& q : { std::array { x0, y0, xm, ym }, std::array { xm, y0, x1, ym },
                           std::array { x0, ym, xm, y1 }, std::array { xm, ym, x1, y1 } })
        if (q[2] > q[0] && q[3] > q[1])
            std::copy(q.begin(), q.end(), rects[n++]);
    return n;
}

bool is_leaf(int x0, int y0, int x1, int y1)
{
    return x1 - x0 <= leaf_side && y1 - y0 <= leaf_side;
}

// The nodes of the quadtree over a rectangle.
std::size_t count_nodes(int x0, int y0, int x1, int y1)
{
    if (is_leaf(x0, y0, x1, y1))
        return 1;
    int rects[4][4];
    const int n       = split_rect(x0, y0, x1, y1, rects);
    std::size_t total = 1;
    for (int k = 0; k < n; ++k)
        total += count_nodes(rects[k][0], rects[k][1], rects[k][2], rects[k][3]);
    return total;
}

} // namespace

LobeTree::LobeTree(const Environment& env) : env_(&env), channels_(env.channels())
{
    // The moments are floats, and the search multiplies them by the
    // weight's Taylor coefficients: radiance near float's range (3.4e38)
    // would overflow them (a constant 3e38 map gave 0 everywhere).
    constexpr float max_radiance = 1e30f;
    for (int i = 0; i < env.images(); ++i)
        for (int y = 0; y < env.image_height(i); ++y)
            for (int x = 0; x < env.image_width(i); ++x) {
                const float* v = env.value(i, x, y);
                for (int c = 0; c < channels_; ++c)
                    if (!(std::fabs(v[c]) <= max_radiance)) {
                        char value[32];
                        std::snprintf(value, sizeof value, "%g", double(v[c]));
                        throw Error(
                            env.file(),
                            "holds a value of " + std::string(value)
                                + ", beyond the 1e30 the GGX tree's float moments hold "
                                  "(the tree serves --mips, --method tree, --bundle and "
                                  "texrender --roughness); scale it down with "
                                + option("exposure") + " or use " + option("method")
                                + " exact");
                    }
            }
    // Each image's quadtree. The nodes above subtrees of at most 2^16
    // texels come first (children side by side, as everywhere); then each
    // subtree's nodes but its root, in a stretch of their own, built in
    // parallel; then the nodes above, children before parents. Where each
    // node goes depends on the images' sizes only: the same tree for any
    // thread count.
    struct Task {
        int image, root, x0, y0, x1, y1;
        std::size_t first;       // where its nodes below the root go
        std::size_t texel_first; // and its texels' directions
    };
    std::vector<Task> tasks;
    std::vector<Node> top;
    Node blank {};
    blank.first = -1; // (a subtree's root until plan splits it)
    std::function<void(int, int, int, int, int, int)> plan = [&](int i, int id, int x0, int y0,
                                                                 int x1, int y1) {
        if (int64_t(x1 - x0) * (y1 - y0) <= 65536 || is_leaf(x0, y0, x1, y1)) {
            tasks.push_back({ i, id, x0, y0, x1, y1, count_nodes(x0, y0, x1, y1) - 1, 0 });
            return;
        }
        int rects[4][4];
        const int n                   = split_rect(x0, y0, x1, y1, rects);
        const int first               = int(top.size());
        top[std::size_t(id)].first    = first;
        top[std::size_t(id)].children = n;
        top.resize(top.size() + std::size_t(n), blank);
        for (int k = 0; k < n; ++k)
            plan(i, first + k, rects[k][0], rects[k][1], rects[k][2], rects[k][3]);
    };
    std::vector<int> roots;
    for (int i = 0; i < env.images(); ++i) {
        roots.push_back(int(top.size()));
        top.push_back(blank);
        plan(i, roots.back(), 0, 0, env.image_width(i), env.image_height(i));
    }
    std::size_t total = top.size(), texels = 0;
    for (Task& t : tasks) {
        const std::size_t below = t.first;
        t.first                 = total;
        total += below;
        t.texel_first = texels;
        texels += std::size_t(t.x1 - t.x0) * std::size_t(t.y1 - t.y0);
    }
    geometry_.reset(new float[4 * texels]);
    // Not zeroed here: every node is written by its task or below (the
    // pages are first touched by the threads that fill them).
    nodes_.reset(new Node[total]);
    radiance_.reset(new Moments[total * std::size_t(channels_)]);
    std::unique_ptr<Scratch[]> scratch(new Scratch[total]);
    std::copy(top.begin(), top.end(), nodes_.get());
    parallel_for(0, int64_t(tasks.size()), [&](int64_t b, int64_t e) {
        for (int64_t k = b; k < e; ++k) {
            const Task& t    = tasks[std::size_t(k)];
            std::size_t next = t.first, texel = t.texel_first;
            build(t.image, t.root, t.x0, t.y0, t.x1, t.y1, next, texel, scratch.get());
        }
    });
    for (std::size_t id = top.size(); id-- > 0;)
        if (top[id].first >= 0) // above the subtrees (the rest are their roots)
            finish(int(id), nullptr, 0, scratch.get());
    for (int root : roots) {
        const Node& nd = nodes_[std::size_t(root)];
        if (nd.count > 0) {
            roots_.push_back(root);
            omega_total_ += nd.omega.m[0];
            mass_total_ += nd.mass[0];
        }
    }
}

namespace {

// A texel's L omega per channel (into lw) and its mass, omega sum |L|, in
// float as the tree keeps them.
float texel_terms(float omega, const float* v, int nc, float* lw)
{
    double mass = 0;
    for (int c = 0; c < nc; ++c) {
        const double x = double(omega) * v[c];
        lw[c]          = float(x);
        mass += std::abs(x);
    }
    return float(mass);
}

} // namespace

int LobeTree::leaf_texels(const Node& nd, float* out) const
{
    const int nc = channels_;
    int n        = 0;
    for (int k = 0; k < nd.w * nd.h; ++k) {
        const float* g = &geometry_[4 * (std::size_t(nd.texel_at) + std::size_t(k))];
        if (g[3] == 0)
            continue;
        const float* v = env_->value(nd.image, nd.x0 + k % nd.w, nd.y0 + k / nd.w);
        float* o       = out + std::size_t(n++) * std::size_t(5 + nc);
        o[0] = g[0], o[1] = g[1], o[2] = g[2], o[3] = g[3];
        o[4] = texel_terms(g[3], v, nc, o + 5);
    }
    return n;
}

// Node `id` (allocated): texels [x0, x1) x [y0, y1) of the image, a leaf
// when at most leaf_side square, else split_rect's parts, allocated side
// by side from `next` on.
void LobeTree::build(int image, int id, int x0, int y0, int x1, int y1, std::size_t& next,
                     std::size_t& texel, Scratch* scratch)
{
    Node& nd = nodes_[std::size_t(id)];
    if (is_leaf(x0, y0, x1, y1)) {
        nd.first = -1, nd.children = 0;
        nd.x0 = x0, nd.y0 = y0, nd.w = uint8_t(x1 - x0), nd.h = uint8_t(y1 - y0);
        nd.image    = uint8_t(image);
        nd.texel_at = texel;
        for (int y = y0; y < y1; ++y) // (trigonometry: once, not per split)
            for (int x = x0; x < x1; ++x, ++texel) {
                const Environment::Texel t = env_->texel(image, x, y);
                float* g                   = &geometry_[4 * texel];
                g[0] = t.dir.x, g[1] = t.dir.y, g[2] = t.dir.z, g[3] = float(t.omega);
            }
        thread_local std::vector<float> texels;
        texels.resize(leaf_side * leaf_side * std::size_t(5 + channels_));
        finish(id, texels.data(), leaf_texels(nd, texels.data()), scratch);
        return;
    }
    int rects[4][4];
    const int n     = split_rect(x0, y0, x1, y1, rects);
    const int first = int(next);
    next += std::size_t(n);
    nd.first = first, nd.children = n;
    nd.x0 = nd.y0 = 0, nd.w = nd.h = nd.image = 0;
    for (int k = 0; k < n; ++k)
        build(image, first + k, rects[k][0], rects[k][1], rects[k][2], rects[k][3], next, texel,
              scratch);
    finish(id, nullptr, 0, scratch);
}

// Node id's centre, cone and moments: of a leaf from its texels (n of them,
// as leaf_texels writes them), else from its children's.
void LobeTree::finish(int id, const float* texels, int n, Scratch* scratch)
{
    const int nc         = channels_;
    const std::size_t ts = 5 + std::size_t(nc);
    Node nd              = nodes_[std::size_t(id)];
    const int first = nd.first, children = nd.children;
    double cx = 0, cy = 0, cz = 0, rad = 0;
    Vec3 fallback {};
    if (first < 0) {
        for (int k = 0; k < n; ++k) {
            const float* t = texels + std::size_t(k) * ts;
            cx += double(t[3]) * t[0], cy += double(t[3]) * t[1], cz += double(t[3]) * t[2];
        }
        nd.count = uint32_t(n);
        if (n > 0)
            fallback = { texels[0], texels[1], texels[2] };
    } else {
        nd.count = 0;
        for (int k = children - 1; k >= 0; --k) { // the children's sums of omega d
            const Node& c = nodes_[std::size_t(first + k)];
            if (c.count == 0)
                continue;
            cx += double(c.omega.m[1]) + double(c.omega.m[0]) * c.centre.x;
            cy += double(c.omega.m[2]) + double(c.omega.m[0]) * c.centre.y;
            cz += double(c.omega.m[3]) + double(c.omega.m[0]) * c.centre.z;
            nd.count += c.count;
            fallback = c.centre;
        }
    }
    if (nd.count == 0) {
        nodes_[std::size_t(id)] = nd;
        return;
    }
    const double len = std::sqrt(cx * cx + cy * cy + cz * cz);
    nd.centre = len > 0 ? Vec3 { float(cx / len), float(cy / len), float(cz / len) } : fallback;
    const Vec3 o = nd.centre;
    // One scratch for every node (a node's sums are made after its
    // children's): no allocation per node.
    thread_local std::vector<Sums> sums;
    sums.assign(std::size_t(nc), Sums {});
    Sums om, ms;
    if (first < 0) {
        double min_cos = 1;
        for (int k = 0; k < n; ++k) {
            const float* t  = texels + std::size_t(k) * ts;
            const double dx = double(t[0]) - o.x, dy = double(t[1]) - o.y,
                         dz = double(t[2]) - o.z;
            double mono[35]; // the texel's monomials of d - centre, once for every sum
            monomials(dx, dy, dz, mono);
            for (int c = 0; c < nc; ++c)
                sums[std::size_t(c)].add(t[5 + c], mono, 20);
            om.add(t[3], mono, 35);
            ms.add(t[4], mono, 35);
            min_cos = std::min(min_cos, double(dot(o, { t[0], t[1], t[2] })));
        }
        rad = std::acos(std::clamp(min_cos, -1.0, 1.0));
    } else {
        for (int k = 0; k < children; ++k) {
            const int child = first + k;
            const Node& c   = nodes_[std::size_t(child)];
            if (c.count == 0)
                continue;
            const double dx = double(c.centre.x) - o.x, dy = double(c.centre.y) - o.y,
                         dz = double(c.centre.z) - o.z;
            for (int ch = 0; ch < nc; ++ch)
                sums[std::size_t(ch)].add_shifted(
                    radiance_[std::size_t(child) * std::size_t(nc) + std::size_t(ch)].m, dx, dy,
                    dz);
            float om4[35], ms4[35]; // the child's, up to the fourth
            std::copy_n(c.omega.m, 20, om4), std::copy_n(c.omega4, 15, om4 + 20);
            std::copy_n(c.mass, 10, ms4),
                std::copy_n(scratch[std::size_t(child)].mass3, 10, ms4 + 10);
            std::copy_n(c.mass4, 15, ms4 + 20);
            om.add_shifted(om4, dx, dy, dz, 35);
            ms.add_shifted(ms4, dx, dy, dz, 35);
            rad = std::max(rad, std::acos(std::clamp(double(dot(o, c.centre)), -1.0, 1.0))
                                    + scratch[std::size_t(child)].radius);
        }
    }
    for (int c = 0; c < nc; ++c)
        sums[std::size_t(c)].store(
            radiance_[std::size_t(id) * std::size_t(nc) + std::size_t(c)].m);
    om.store(nd.omega.m);
    ms.store(nd.mass, 10);
    for (int i = 0; i < 15; ++i)
        nd.omega4[i] = float(om.m[20 + i]), nd.mass4[i] = float(ms.m[20 + i]);
    nd.omega4[15] = nd.mass4[15] = 0;
    for (int i = 0; i < 10; ++i)
        scratch[std::size_t(id)].mass3[i] = float(ms.m[10 + i]);
    rad = std::min(M_PI, rad + 1e-5); // a margin for the float directions
    scratch[std::size_t(id)].radius = float(rad);
    nd.cos_r                        = float(std::cos(rad));
    nd.sin_r                        = float(std::sin(rad));
    nodes_[std::size_t(id)]         = nd;
}

template <class Weight>
void LobeTree::lobe(Vec3 r, const Weight& w, double tolerance, double* sum, double* wsum) const
{
    const int nc    = channels_;
    const double rx = r.x, ry = r.y, rz = r.z;
    lobe_visits = lobe_texels = 0;
    // The monomials of r that turn a node's moments into the sums of
    // m (c - c0)^p, c - c0 = r . (d - centre), in Moments' order.
    const double xx = rx * rx, yy = ry * ry, zz = rz * rz;
    const double mono[20] = {
        1,           rx,          ry,          rz,          xx,
        2 * rx * ry, 2 * rx * rz, yy,          2 * ry * rz, zz,
        xx * rx,     3 * xx * ry, 3 * xx * rz, 3 * rx * yy, 6 * rx * ry * rz,
        3 * rx * zz, yy * ry,     3 * yy * rz, 3 * ry * zz, zz * rz
    };
    // And the fourth degree's: a node's sum of m (c - c0)^4 is the sum of
    // its fourth moments times these (the multinomial coefficients times
    // r's monomials).
    double mono4[15];
    for (int q = 0; q < 15; ++q) {
        int count[3] = {};
        double p     = 1;
        for (int b = 0; b < 4; ++b)
            ++count[quads[q][b]], p *= (quads[q][b] == 0 ? rx : quads[q][b] == 1 ? ry : rz);
        static constexpr double factorial[5] = { 1, 1, 2, 6, 24 };
        mono4[q] = 24 / (factorial[count[0]] * factorial[count[1]] * factorial[count[2]]) * p;
    }
    // The cubic Taylor polynomial T of the weight about a node's centre
    // integrated over the node: the sum of mom[i] * q[i], q[i] the monomial
    // times T's coefficient of its degree (k: w's derivatives over the
    // factorials), in floats four at a time (the moments are floats; each
    // product's rounding, 6e-8 of it, is far below the bounds).
    typedef float v4f __attribute__((vector_size(16)));
    auto load = [](const float* p) {
        v4f v;
        __builtin_memcpy(&v, p, 16);
        return v;
    };
    auto total = [](v4f x) { // the four lanes' sum, in double
        return (double(x[0]) + double(x[1])) + (double(x[2]) + double(x[3]));
    };
    v4f monof[5], mono4f[4];
    for (int i = 0; i < 20; ++i)
        monof[i / 4][i % 4] = float(mono[i]);
    for (int q = 0; q < 16; ++q)
        mono4f[q / 4][q % 4] = q < 15 ? float(mono4[q]) : 0.0f;
    typedef double v2d __attribute__((vector_size(16)));
    const double half_a2 = (w.A + w.B) / 2;
    struct Weights {
        v4f q[5];
    };
    auto taylor_weights = [&](const double(&k)[4]) {
        const float k0 = float(k[0]), k1 = float(k[1]), k2 = float(k[2]), k3 = float(k[3]);
        Weights w;
        w.q[0] = v4f { k0, k1, k1, k1 } * monof[0];
        w.q[1] = k2 * monof[1];
        w.q[2] = v4f { k2, k2, k3, k3 } * monof[2];
        w.q[3] = k3 * monof[3];
        w.q[4] = k3 * monof[4];
        return w;
    };
    auto integrate = [&](const float* mom, const Weights& w) {
        const v4f s = (load(mom) * w.q[0] + load(mom + 4) * w.q[1])
                      + (load(mom + 8) * w.q[2] + load(mom + 12) * w.q[3])
                      + load(mom + 16) * w.q[4];
        return total(s);
    };
    // A node under consideration: its approximations of the weight and
    // mass sums and the bounds of their errors, and T's coefficients (the
    // radiance is summed only over the nodes kept, at the end).
    struct Open {
        int node;
        float den, mass, e_den, e_sum;
        double k[4];
    };
    const double inv_mass  = mass_total_ > 0 ? 1 / mass_total_ : 0;
    const double inv_omega = omega_total_ > 0 ? 1 / omega_total_ : 0;
    // The remainder w - T is >= 0, grows away from c0, and is at most
    // K (c - c0)^4 (GgxWeight::remainder_factor): over the node, at most
    // the smaller of its value at the extreme cosines times the node's sum
    // of m and K times its sum of m (c - c0)^4 (by its fourth moments).
    // Up to four nodes at once (a split's children): one node's bounds are
    // a chain of dependent roots and divisions, and four of them side by
    // side in loops of fixed length run in parallel. ok[l] false: an empty
    // node, or one wholly below the horizon.
    auto evaluate = [&](const int* ids, int n, Open* o, bool* ok) {
        const Node* nd[4];
        double ca[4], cmax[4], cmin[4], wd[4][4], gap[4], K[4], top[4];
        for (int l = 0; l < 4; ++l) {
            nd[l] = &nodes_[std::size_t(ids[std::min(l, n - 1)])];
            ca[l] =
                std::clamp(rx * nd[l]->centre.x + ry * nd[l]->centre.y + rz * nd[l]->centre.z,
                           -1.0, 1.0);
        }
        for (int l = 0; l < 4; ++l) {
            const double cr = nd[l]->cos_r, sr = nd[l]->sin_r;
            const double sa = std::sqrt(1 - ca[l] * ca[l]);
            cmax[l]         = ca[l] >= cr ? 1.0 : ca[l] * cr + sa * sr;
            cmin[l]         = ca[l] <= -cr ? -1.0 : ca[l] * cr - sa * sr;
        }
        // (For every lane, used or not: the weight is finite on [-1, 1].)
        for (int l = 0; l < 4; ++l)
            w.taylor_and_remainder(ca[l], cmin[l], cmax[l], wd[l], &gap[l], &K[l], &top[l]);
        auto fourth = [&](const float* m4) { // the sum of m (c - c0)^4
            const v4f s = (load(m4) * mono4f[0] + load(m4 + 4) * mono4f[1])
                          + (load(m4 + 8) * mono4f[2] + load(m4 + 12) * mono4f[3]);
            return std::max(0.0, total(s));
        };
        for (int l = 0; l < n; ++l) {
            ok[l] = nd[l]->count > 0 && cmax[l] > 0;
            if (!ok[l])
                continue;
            Open& x = o[l];
            x.node  = ids[l];
            if (cmin[l] <= 0) { // the horizon crosses it: left out, at most this much
                x.den = x.mass = 0;
                x.e_sum        = float(top[l] * nd[l]->mass[0]);
                x.e_den        = float(top[l] * nd[l]->omega.m[0]);
                continue;
            }
            x.k[0] = wd[l][0], x.k[1] = wd[l][1], x.k[2] = wd[l][2] / 2, x.k[3] = wd[l][3] / 6;
            const Weights q  = taylor_weights(x.k);
            const float* m   = nd[l]->omega.m;
            const double den = integrate(m, q);
            const float* ms  = nd[l]->mass;
            x.den            = float(den);
            x.e_den          = float(std::min(gap[l] * m[0], K[l] * fourth(nd[l]->omega4)));
            x.mass           = float(den * ms[0] / m[0]); // at the node's mean radiance
            x.e_sum          = float(std::min(gap[l] * ms[0], K[l] * fourth(nd[l]->mass4)));
        }
        lobe_visits += std::size_t(n);
    };
    // The nodes that may be split, by the binary exponent of their bounds'
    // share of the sphere's totals, each bucket a stack: the next split is
    // within a factor of two of the largest bound (a heap's exact order
    // cost more than the splits it saved).
    constexpr int n_buckets = 128;
    thread_local std::vector<int> open[n_buckets];
    int top     = -1; // no bucket above this is occupied
    auto bucket = [](float share) {
        uint32_t bits; // share >= 0: its binary exponent, as frexp's, from its bits
        std::memcpy(&bits, &share, 4);
        return std::clamp(int(bits >> 23) - 126 + 120, 0, n_buckets - 1);
    };
    thread_local std::vector<Open> records; // every node looked at
    thread_local std::vector<int> kept;     // those kept whole, and at the end all
    records.clear(), kept.clear();
    std::fill_n(sum, nc, 0.0);
    double den = 0, mass = 0, err_sum = 0, err_den = 0;
    // Up to four nodes (the roots, or a split's children) evaluated and
    // filed.
    auto consider = [&](const int* ids, int n) {
        Open o[4];
        bool ok[4];
        evaluate(ids, n, o, ok);
        for (int l = 0; l < n; ++l) {
            if (!ok[l])
                continue;
            den += o[l].den, mass += o[l].mass, err_sum += o[l].e_sum, err_den += o[l].e_den;
            const float share = float(o[l].e_sum * inv_mass + o[l].e_den * inv_omega);
            records.push_back(o[l]);
            if (share > 0) {
                const Node& nd = nodes_[std::size_t(o[l].node)];
                if (nd.first >= 0) // likely to be split: its children's memory
                    __builtin_prefetch(&nodes_[std::size_t(nd.first)]);
                const int b = bucket(share);
                open[b].push_back(int(records.size()) - 1);
                top = std::max(top, b);
            } else {
                kept.push_back(int(records.size()) - 1); // exact as it is
            }
        }
    };
    for (std::size_t i = 0; i < roots_.size(); i += 4)
        consider(&roots_[i], int(std::min<std::size_t>(4, roots_.size() - i)));
    const double mean = omega_total_ > 0 ? mass_total_ / omega_total_ : 0;
    for (;;) {
        while (top >= 0 && open[top].empty())
            --top;
        if (top < 0
            || (err_sum <= tolerance * std::max(mass, 1e-3 * mean * den)
                && err_den <= tolerance * den))
            break;
        const Open o = records[std::size_t(open[top].back())];
        open[top].pop_back();
        den -= o.den, mass -= o.mass, err_sum -= o.e_sum, err_den -= o.e_den;
        const Node& nd = nodes_[std::size_t(o.node)];
        if (nd.first >= 0) {
            const int ids[4] = { nd.first, nd.first + 1, nd.first + 2, nd.first + 3 };
            consider(ids, nd.children);
            continue;
        }
        // A leaf: its texels one by one, four side by side: c and w in
        // double pairs (near a narrow lobe's peak 1 - c sets w's scale, and
        // q = ((1 - c) + alpha^2 (1 + c)) / 2 does not cancel where A + B c
        // would), the products and sums in floats.
        const float* g                         = &geometry_[4 * nd.texel_at];
        const int n                            = nd.w * nd.h;
        static const float zeros[max_channels] = {};
        v4f acc[max_channels + 2] = {}; // per channel, then the weight and the mass
        for (int k0 = 0; k0 < n; k0 += 4) {
            v4f cx, cy, cz, om;
            const float* v[4];
            for (int j = 0; j < 4; ++j) {
                const int k   = k0 + j;
                const bool in = k < n && g[4 * k + 3] != 0;
                lobe_visits += in, lobe_texels += in;
                const float* t = in ? g + 4 * k : zeros;
                cx[j] = t[0], cy[j] = t[1], cz[j] = t[2], om[j] = t[3];
                v[j] = in ? env_->value(nd.image, nd.x0 + k % nd.w, nd.y0 + k / nd.w) : zeros;
            }
            v4f wo;
            for (int p = 0; p < 4; p += 2) { // c in double: 1 - c is w's scale near the peak
                const v2d x = { cx[p], cx[p + 1] }, y = { cy[p], cy[p + 1] },
                          z = { cz[p], cz[p + 1] };
                const v2d c = rx * x + ry * y + rz * z;
                const v2d q = 0.5 * (1.0 - c) + half_a2 * (1.0 + c);
                const v2d u = c > 0.0 ? w.k * c / (q * q) : 0.0 * c;
                wo[p] = float(u[0]), wo[p + 1] = float(u[1]);
            }
            wo *= om;
            v4f absum = {};
            for (int ch = 0; ch < nc; ++ch) {
                v4f x;
                for (int j = 0; j < 4; ++j)
                    x[j] = v[j][ch];
                acc[ch] += wo * x;
                absum += x < 0.0f ? -x : x;
            }
            acc[nc] += wo, acc[nc + 1] += wo * absum;
        }
        for (int ch = 0; ch < nc; ++ch)
            sum[ch] += total(acc[ch]);
        den += total(acc[nc]), mass += total(acc[nc + 1]);
    }
    // The radiance over the nodes kept (those the horizon crosses add 0).
    for (int b = 0; b <= top; ++b) {
        kept.insert(kept.end(), open[b].begin(), open[b].end());
        open[b].clear();
    }
    for (int at : kept) {
        const Open& o = records[std::size_t(at)];
        if (o.den == 0)
            continue;
        const Weights q   = taylor_weights(o.k);
        const Moments* rm = &radiance_[std::size_t(o.node) * std::size_t(nc)];
        for (int c = 0; c < nc; ++c)
            sum[c] += integrate(rm[c].m, q);
    }
    *wsum = den;
}

void LobeTree::ggx(Vec3 r, double alpha, double tolerance, double* out) const
{
    double wsum;
    lobe(r, GgxWeight(alpha), tolerance, out, &wsum);
    for (int c = 0; c < channels_; ++c)
        out[c] = wsum > 0 ? out[c] / wsum : 0;
}

void LobeTree::irradiance(Vec3 n, double tolerance, double* out) const
{
    double wsum;
    lobe(n, GgxWeight(1.0), tolerance, out, &wsum); // sum of L omega max(0, c) / pi
    for (int c = 0; c < channels_; ++c)
        out[c] *= M_PI;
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
