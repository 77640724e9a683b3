#include "texkit/algo/ibl/dfg.h"

#include <algorithm>
#include <cmath>

#include "texkit/algo/ibl/irradiance.h"
#include "texkit/core/parallel.h"

namespace texkit::env {

namespace {

// The integrand over (u, phi), D(h) n.h dh = du dphi / (2 pi) taken out:
// the BRDF times n.l times the Jacobian 4 v.h of l = reflect(-v, h),
// divided by D n.h.
struct Terms {
    double a, b;
};
Terms integrand(DfgModel model, double nov, double noh, double voh, double nol, double alpha)
{
    const double m = 1 - voh, m2 = m * m, fc = m2 * m2 * m;
    double g;
    if (model == DfgModel::karis) {
        // D G F / (4 n.l n.v) n.l 4 v.h / (D n.h), G Schlick-Smith k = alpha/2.
        const double k = alpha / 2;
        auto g1        = [k](double x) { return x / (x * (1 - k) + k); };
        g              = g1(nol) * g1(nov) * voh / (nov * noh);
    } else {
        // D V F n.l 4 v.h / (D n.h), V height-correlated Smith (Heitz 2014).
        const double a2 = alpha * alpha;
        const double v  = 0.5
                         / (nov * std::sqrt(nol * nol * (1 - a2) + a2)
                            + nol * std::sqrt(nov * nov * (1 - a2) + a2));
        g = 4 * v * nol * voh / noh;
    }
    if (model == DfgModel::filament_multiscatter)
        return { g * fc, g };
    return { g * (1 - fc), g * fc };
}

} // namespace

std::array<double, 2> dfg_terms(DfgModel model, double nov, double alpha)
{
    nov   = std::clamp(nov, 1e-9, 1.0);
    alpha = std::clamp(alpha, 0.0, 1.0);
    if (alpha < 1e-7) { // a mirror: h = n, l the reflection of v
        const Terms t = integrand(model, nov, 1, nov, nov, 0);
        return { t.a, t.b };
    }
    static const Quadrature q = gauss_legendre(8);
    // Gauss-Legendre on [t0, t1] in panels that halve towards the ends
    // the flag asks for, down to `finest`: where the integrand turns
    // sharply (n.l's cut, sqrt-like at the ends of the partial range).
    auto integrate = [&](double t0, double t1, bool grade_lo, bool grade_hi, double finest,
                         auto&& f) {
        double breaks[64];
        int n          = 0;
        const double w = t1 - t0;
        breaks[n++]    = t0;
        if (!grade_lo && !grade_hi) { // uniform panels of about `finest`
            const int panels = std::clamp(int(std::lround(w / finest)), 1, 32);
            for (int k = 1; k <= panels; ++k)
                breaks[n++] = t0 + w * k / panels;
        } else {
            int depth = 0;
            while (depth < 24 && w * std::ldexp(1.0, -depth - 1) > finest)
                ++depth;
            if (grade_lo)
                for (int k = depth; k >= 1; --k)
                    breaks[n++] = t0 + w * std::ldexp(1.0, -k - (grade_hi ? 1 : 0));
            breaks[n++] = t0 + w / 2;
            if (grade_hi)
                for (int k = 1; k <= depth; ++k)
                    breaks[n++] = t1 - w * std::ldexp(1.0, -k - (grade_lo ? 1 : 0));
            if (breaks[n - 1] != t1)
                breaks[n++] = t1;
        }
        for (int p = 0; p + 1 < n; ++p) {
            const double a = breaks[p], b = breaks[p + 1];
            for (std::size_t i = 0; i < q.x.size(); ++i)
                f(a + (b - a) * 0.5 * (q.x[i] + 1), (b - a) * 0.5 * q.w[i]);
        }
    };
    const double theta_v = std::acos(nov), sin_v = std::sqrt(std::max(0.0, 1 - nov * nov));
    // n.l > 0 for every phi while theta_h < (pi/2 - theta_v)/2, for none
    // past (pi/2 + theta_v)/2; between, for cos(phi) > c*. In tau, u =
    // sin^2 tau and tan theta_h = alpha tan tau: smooth where u is not.
    const double tau_full = std::atan(std::tan((M_PI / 2 - theta_v) / 2) / alpha);
    const double tau_none =
        std::atan(std::tan(std::min((M_PI / 2 + theta_v) / 2, M_PI / 2 - 1e-12)) / alpha);
    // The sharpest turn near n.l = 0: Schlick-Smith's G1 rises over n.l ~ k,
    // the height-correlated V n.l over n.l ~ n.v.
    const double feature = model == DfgModel::karis ? std::min(nov, alpha / 2) : nov;
    double sum_a = 0, sum_b = 0;
    auto at_tau = [&](double tau, double wt) {
        wt *= std::sin(2 * tau);                  // du
        const double t   = alpha * std::tan(tau); // tan theta_h
        const double noh = 1 / std::sqrt(1 + t * t), sin_h = t * noh;
        // phi in [0, phi_max], twice (v lies in the xz plane).
        double phi_max = M_PI;
        if (sin_v * sin_h > 0) {
            const double c = nov * (1 - 2 * noh * noh) / (2 * sin_v * sin_h * noh);
            if (c >= 1)
                return;
            phi_max = c <= -1 ? M_PI : std::acos(c);
        } else if (2 * noh * noh - 1 <= 0) {
            return;
        }
        // n.l = A cos(phi) + B: near phi_max it moves A sin(phi_max) per radian.
        const double slope = 2 * sin_v * sin_h * noh * std::max(std::sin(phi_max), 1e-3);
        const bool cut     = phi_max < M_PI;
        double pa = 0, pb = 0;
        integrate(0, phi_max, false, cut, cut ? 4 * feature / std::max(slope, 1e-12) : M_PI,
                  [&](double phi, double wp) {
                      const double voh = sin_v * sin_h * std::cos(phi) + nov * noh;
                      const double nol = 2 * voh * noh - nov;
                      if (nol <= 0 || voh <= 0)
                          return;
                      const Terms f = integrand(model, nov, noh, voh, nol, alpha);
                      pa += wp * f.a;
                      pb += wp * f.b;
                  });
        // (1 / 2 pi) * 2 * the integral over [0, phi_max].
        sum_a += wt * pa / M_PI;
        sum_b += wt * pb / M_PI;
    };
    integrate(0, tau_full, false, true, tau_full / 32, at_tau);
    integrate(tau_full, tau_none, true, true, 1e-2 * (tau_none - tau_full), at_tau);
    return { sum_a, sum_b };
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
