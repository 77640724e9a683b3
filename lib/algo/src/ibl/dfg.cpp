#include "texkit/algo/ibl/dfg.h"

#include <algorithm>
#include <cmath>

#include "texkit/algo/ibl/irradiance.h"
#include "texkit/core/math.h"
#include "texkit/core/parallel.h"
#include "texkit/core/simd.h"

namespace texkit::env {

namespace {

using simd::f4;

// Breaks on [t0, t1]: halves, then panels halving towards t1 down to
// `finest` (where the integrand turns sharply at t1); returns their count.
int graded_breaks(double t0, double t1, double finest, double* breaks)
{
    int depth      = 0;
    const double w = t1 - t0;
    while (depth < 24 && w * std::ldexp(1.0, -depth - 1) > finest)
        ++depth;
    int n       = 0;
    breaks[n++] = t0;
    breaks[n++] = t0 + w / 2;
    for (int k = 1; k <= depth; ++k)
        breaks[n++] = t1 - w * std::ldexp(1.0, -k);
    if (breaks[n - 1] != t1)
        breaks[n++] = t1;
    return n;
}

// The 8-point Gauss-Legendre rule on [-1, 1].
struct Rule8 {
    double x[8], w[8];
};
const Rule8& rule8()
{
    static const Rule8 r = [] {
        const Quadrature q = gauss_legendre(8);
        Rule8 out;
        for (int i = 0; i < 8; ++i)
            out.x[i] = q.x[i], out.w[i] = q.w[i];
        return out;
    }();
    return r;
}

// What the integrand needs of one (n.v, alpha), and of one half vector's
// polar angle: v.h = ca cos(phi) + cb, n.l = 2 v.h n.h - n.v.
struct Texel {
    float nov, k, a2, lv, g1v;
};
struct Ring {
    float ca, cb, noh;
};

// The integrand over (u, phi), D(h) n.h dh = du dphi / (2 pi) and the
// ring's 1 / n.h taken out: the BRDF times n.l times the Jacobian 4 v.h of
// l = reflect(-v, h), divided by D, at 8 nodes of phi (offsets from pi/2
// in x, weights in w), added to (a, b). In floats four at a time: each
// node's rounding (1e-7 of it) is far below the quadrature's 1.3e-5.
template <DfgModel M>
void add_nodes(const Texel& t, const Ring& r, const float* x, const float* w, double& a,
               double& b)
{
    for (int v = 0; v < 8; v += 4) {
        // cos(phi) = -sin(x), Taylor to x^13: below 1e-9 for |x| <= pi/2.
        const f4 xv = simd::load4(x + v), x2 = xv * xv;
        f4 s = 1 - x2 * (1.0f / 156);
        for (float c : { 1.0f / 110, 1.0f / 72, 1.0f / 42, 1.0f / 20, 1.0f / 6 })
            s = 1 - x2 * c * s;
        const f4 voh = r.cb - r.ca * xv * s;
        // >= 0 but for rounding at the cut, where the integrand is 0.
        const f4 nol = simd::max0(2 * voh * r.noh - t.nov);
        f4 g;
        if constexpr (M == DfgModel::karis) {
            // D G F / (4 n.l n.v) n.l 4 v.h / D, G Schlick-Smith k = alpha/2.
            g = t.g1v * nol / (nol * (1 - t.k) + t.k) * voh / t.nov;
        } else {
            // D V F n.l 4 v.h / D, V height-correlated Smith (Heitz 2014).
            g = 2 * nol * voh
                / (t.nov * simd::sqrt4(nol * nol * (1 - t.a2) + t.a2) + nol * t.lv);
        }
        const f4 m = 1 - voh, m2 = m * m, fc = m2 * m2 * m, gw = g * simd::load4(w + v);
        if constexpr (M == DfgModel::filament_multiscatter) {
            a += simd::total(gw * fc);
            b += simd::total(gw);
        } else {
            a += simd::total(gw - gw * fc);
            b += simd::total(gw * fc);
        }
    }
}

template <DfgModel M> std::array<double, 2> integrate(double nov, double alpha)
{
    const Rule8& q  = rule8();
    const double a2 = alpha * alpha, k = alpha / 2;
    const Texel t { float(nov), float(k), float(a2),
                    float(std::sqrt(nov * nov * (1 - a2) + a2)),
                    float(nov / (nov * (1 - k) + k)) };
    const double theta_v = std::acos(nov), sin_v = std::sqrt(std::max(0.0, 1 - nov * nov));
    // n.l > 0 for every phi while theta_h < (pi/2 - theta_v)/2, for none
    // past (pi/2 + theta_v)/2; between, for cos(phi) > c*. In tau, u =
    // sin^2 tau and tan theta_h = alpha tan tau: smooth where u is not.
    const double tau_full = std::atan(std::tan((pi / 2 - theta_v) / 2) / alpha);
    const double tau_none =
        std::atan(std::tan(std::min((pi / 2 + theta_v) / 2, pi / 2 - 1e-12)) / alpha);
    // The sharpest turn near n.l = 0: Schlick-Smith's G1 rises over n.l ~ k,
    // the height-correlated V n.l over n.l ~ n.v.
    const double feature = M == DfgModel::karis ? std::min(nov, alpha / 2) : nov;
    double sum_a = 0, sum_b = 0;
    auto at_tau = [&](double tau, double wt) {
        wt *= std::sin(2 * tau);                  // du
        const double tn  = alpha * std::tan(tau); // tan theta_h
        const double noh = 1 / std::sqrt(1 + tn * tn), sin_h = tn * noh;
        // phi in [0, phi_max], twice (v lies in the xz plane).
        double phi_max = pi;
        if (sin_v * sin_h > 0) {
            const double c = nov * (1 - 2 * noh * noh) / (2 * sin_v * sin_h * noh);
            if (c >= 1)
                return;
            phi_max = c <= -1 ? pi : std::acos(c);
        } else if (2 * noh * noh - 1 <= 0) {
            return;
        }
        // n.l = A cos(phi) + B: near phi_max it moves A sin(phi_max) per
        // radian; panels halve towards a cut down to the feature's width.
        double breaks[32] = { 0, pi };
        int n             = 2;
        if (phi_max < pi) {
            const double slope = 2 * sin_v * sin_h * noh * std::max(std::sin(phi_max), 1e-3);
            n = graded_breaks(0, phi_max, 4 * feature / std::max(slope, 1e-12), breaks);
        }
        const Ring ring { float(sin_v * sin_h), float(nov * noh), float(noh) };
        double pa = 0, pb = 0;
        for (int p = 0; p + 1 < n; ++p) {
            const double a = breaks[p], h = (breaks[p + 1] - a) / 2;
            alignas(16) float x[8], w[8];
            for (int i = 0; i < 8; ++i) {
                x[i] = float(a + h * (q.x[i] + 1) - pi / 2);
                w[i] = float(h * q.w[i]);
            }
            add_nodes<M>(t, ring, x, w, pa, pb);
        }
        // (1 / 2 pi) * 2 * the integral over [0, phi_max].
        sum_a += wt * pa / (pi * noh);
        sum_b += wt * pb / (pi * noh);
    };
    // [0, tau_full]: phi's whole range, panels halving towards tau_full.
    double breaks[32];
    const int n = graded_breaks(0, tau_full, tau_full / 16, breaks);
    for (int p = 0; p + 1 < n; ++p) {
        const double a = breaks[p], h = (breaks[p + 1] - a) / 2;
        for (int i = 0; i < 8; ++i)
            at_tau(a + h * (q.x[i] + 1), h * q.w[i]);
    }
    // [tau_full, tau_none], where phi is cut: the phi integral goes as a
    // 3/2 power at both ends (its range opens from pi, closes to 0), so
    // tau = tau_full + w (1 - cos(pi s)) / 2, smooth in s, uniform panels
    // in s; twice as many at grazing n.v, where the range spans most of
    // the lobe.
    const double w = tau_none - tau_full;
    if (w > 0) {
        const int panels = nov < 0.1 ? 10 : 5;
        const double h   = 0.5 / panels;
        for (int p = 0; p < panels; ++p)
            for (int i = 0; i < 8; ++i) {
                const double s = (2 * p + 1 + q.x[i]) * h;
                at_tau(tau_full + w * (1 - std::cos(pi * s)) / 2,
                       h * q.w[i] * w * pi / 2 * std::sin(pi * s));
            }
    }
    return { sum_a, sum_b };
}

} // namespace

// Each value is a tensor Gauss-Legendre quadrature over the half vector
// h, in the GGX sampling variables (u, phi) that make D(h) n.h dh uniform,
// phi cut exactly where n.l reaches 0, panels halving towards the cut
// (graded_breaks): at 128^2 and 256^2 within 1.3e-5 of the same integral
// done with 20-point rules on panels four times finer.
std::array<double, 2> dfg_terms(DfgModel model, double nov, double alpha)
{
    nov   = std::clamp(nov, 1e-9, 1.0);
    alpha = std::clamp(alpha, 0.0, 1.0);
    if (alpha < 1e-7) {
        // A mirror: h = n, l the reflection of v, v.h = n.l = n.v; both
        // models' G (or 4 V n.l n.v) are then 1, the albedo all of it.
        const double m = 1 - nov, fc = m * m * m * m * m;
        if (model == DfgModel::filament_multiscatter)
            return { fc, 1 };
        return { 1 - fc, fc };
    }
    switch (model) {
    case DfgModel::karis: return integrate<DfgModel::karis>(nov, alpha);
    case DfgModel::filament: return integrate<DfgModel::filament>(nov, alpha);
    case DfgModel::filament_multiscatter:
        return integrate<DfgModel::filament_multiscatter>(nov, alpha);
    }
    return { 0, 0 };
}

Image dfg_table(DfgModel model, int size)
{
    Image out(size, size, 2);
    out.channel_names = { "R", "G" };
    out.colorspace    = "data";
    parallel_for(0, size, [&](int64_t y0, int64_t y1) {
        for (int64_t y = y0; y < y1; ++y) {
            const double roughness = model == DfgModel::karis
                                         ? (size - double(y) - 0.5) / size
                                         : std::min(1.0, (size - double(y) + 0.5) / size);
            for (int x = 0; x < size; ++x) {
                const std::array<double, 2> t =
                    dfg_terms(model, (x + 0.5) / size, roughness * roughness);
                float* px = out.at(x, int(y));
                px[0]     = float(t[0]);
                px[1]     = float(t[1]);
            }
        }
    });
    return out;
}

} // namespace texkit::env
