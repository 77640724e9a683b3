// The DFG table against two independent integrations of the same BRDF:
// importance sampling of D over Hammersley points (as Filament's cmgen
// does it, in double, with 64 times its samples), and a plain midpoint
// sum over the light direction's own angles.
#include <cmath>
#include <cstdint>

#include <gtest/gtest.h>

#include "texkit/algo/ibl/dfg.h"

using namespace texkit;
using namespace texkit::env;

namespace {

double visibility_filament(double nov, double nol, double a)
{
    const double a2 = a * a;
    return 0.5
           / (nov * std::sqrt(nol * nol * (1 - a2) + a2)
              + nol * std::sqrt(nov * nov * (1 - a2) + a2));
}
double g_schlick_smith(double nov, double nol, double alpha)
{
    const double k = alpha / 2;
    return nov / (nov * (1 - k) + k) * nol / (nol * (1 - k) + k);
}
double ggx_d(double noh, double alpha)
{
    const double a2 = alpha * alpha, f = noh * noh * (a2 - 1) + 1;
    return a2 / (M_PI * f * f);
}
// f(l) n.l / F for each model, split into its two terms by Fc.
void brdf_terms(DfgModel m, double nov, double nol, double noh, double voh, double alpha,
                double* out)
{
    const double fc = std::pow(1 - voh, 5);
    const double d  = ggx_d(noh, alpha);
    const double g  = m == DfgModel::karis ? d * g_schlick_smith(nov, nol, alpha) / (4 * nov)
                                           : d * visibility_filament(nov, nol, alpha) * nol;
    if (m == DfgModel::filament_multiscatter) {
        out[0] = g * fc;
        out[1] = g;
    } else {
        out[0] = g * (1 - fc);
        out[1] = g * fc;
    }
}

// Monte Carlo over h ~ D n.h with 65536 Hammersley points.
std::array<double, 2> importance_sampled(DfgModel m, double nov, double alpha)
{
    const int n     = 1 << 16;
    double s[2]     = { 0, 0 };
    const double sv = std::sqrt(1 - nov * nov);
    for (int i = 0; i < n; ++i) {
        uint32_t bits   = uint32_t(i);
        bits            = (bits << 16) | (bits >> 16);
        bits            = ((bits & 0x55555555u) << 1) | ((bits & 0xAAAAAAAAu) >> 1);
        bits            = ((bits & 0x33333333u) << 2) | ((bits & 0xCCCCCCCCu) >> 2);
        bits            = ((bits & 0x0F0F0F0Fu) << 4) | ((bits & 0xF0F0F0F0u) >> 4);
        bits            = ((bits & 0x00FF00FFu) << 8) | ((bits & 0xFF00FF00u) >> 8);
        const double u1 = (i + 0.5) / n, u2 = (bits + 0.5) / 4294967296.0;
        const double phi = 2 * M_PI * u1;
        const double c2  = (1 - u2) / (1 + (alpha * alpha - 1) * u2);
        const double c = std::sqrt(c2), sn = std::sqrt(1 - c2);
        const double hx = sn * std::cos(phi), hz = c;
        const double voh = sv * hx + nov * hz;
        const double nol = 2 * voh * hz - nov;
        if (nol <= 0 || voh <= 0)
            continue;
        double t[2];
        brdf_terms(m, nov, nol, c, voh, alpha, t);
        // pdf of l: D n.h / (4 v.h)
        const double pdf = ggx_d(c, alpha) * c / (4 * voh);
        s[0] += t[0] / pdf;
        s[1] += t[1] / pdf;
    }
    return { s[0] / n, s[1] / n };
}

// A midpoint sum over (theta_l, phi_l) on the upper hemisphere.
std::array<double, 2> over_l(DfgModel m, double nov, double alpha)
{
    const int nt = 600, np = 1200;
    const double sv = std::sqrt(1 - nov * nov);
    double s[2]     = { 0, 0 };
    for (int i = 0; i < nt; ++i) {
        const double th = (i + 0.5) * (M_PI / 2) / nt, st = std::sin(th), ct = std::cos(th);
        for (int j = 0; j < np; ++j) {
            const double ph = (j + 0.5) * 2 * M_PI / np;
            const double lx = st * std::cos(ph), ly = st * std::sin(ph), lz = ct;
            double hx = lx + sv, hy = ly, hz = lz + nov;
            const double len = std::sqrt(hx * hx + hy * hy + hz * hz);
            hx /= len;
            hy /= len;
            hz /= len;
            const double voh = sv * hx + nov * hz;
            double t[2];
            brdf_terms(m, nov, ct, hz, voh, alpha, t);
            const double dw = st * (M_PI / 2 / nt) * (2 * M_PI / np);
            s[0] += t[0] * dw;
            s[1] += t[1] * dw;
        }
    }
    return { s[0], s[1] };
}

const DfgModel models[] = { DfgModel::karis, DfgModel::filament,
                            DfgModel::filament_multiscatter };

} // namespace

TEST(Dfg, WithinOneThousandthOfImportanceSampling)
{
    for (DfgModel m : models)
        for (double nov : { 0.02, 0.1, 0.3, 0.5, 0.7, 0.9, 1.0 })
            for (double r : { 0.05, 0.1, 0.25, 0.5, 0.75, 1.0 }) {
                const auto got = dfg_terms(m, nov, r * r);
                const auto ref = importance_sampled(m, nov, r * r);
                EXPECT_NEAR(got[0], ref[0], 1e-3) << int(m) << " nov " << nov << " r " << r;
                EXPECT_NEAR(got[1], ref[1], 1e-3) << int(m) << " nov " << nov << " r " << r;
            }
}

TEST(Dfg, WithinOneThousandthOfASumOverTheLightDirection)
{
    // D is wide enough for a 600x1200 grid at these roughnesses.
    for (DfgModel m : models)
        for (double nov : { 0.05, 0.4, 0.8, 1.0 })
            for (double r : { 0.5, 0.7, 1.0 }) {
                const auto got = dfg_terms(m, nov, r * r);
                const auto ref = over_l(m, nov, r * r);
                EXPECT_NEAR(got[0], ref[0], 1e-3) << int(m) << " nov " << nov << " r " << r;
                EXPECT_NEAR(got[1], ref[1], 1e-3) << int(m) << " nov " << nov << " r " << r;
            }
}

TEST(Dfg, AMirrorReflectsEverythingAndScalePlusBiasIsTheAlbedo)
{
    for (DfgModel m : models) {
        // Roughness to 0 at n.v = 1: scale + bias (or the multiscatter's
        // second term) to 1, Fresnel's share (1 - n.v)^5 to 0.
        for (double r : { 0.02, 0.01, 0.0 }) {
            const auto t     = dfg_terms(m, 1.0, r * r);
            const double all = m == DfgModel::filament_multiscatter ? t[1] : t[0] + t[1];
            EXPECT_NEAR(all, 1.0, 2e-3) << int(m) << " r " << r;
        }
        // A mirror at any angle: Fc = (1 - n.v)^5 of everything.
        for (double nov : { 0.1, 0.5 }) {
            const auto t   = dfg_terms(m, nov, 0);
            const double f = std::pow(1 - nov, 5);
            if (m == DfgModel::filament_multiscatter) {
                EXPECT_NEAR(t[0], f, 1e-9);
                EXPECT_NEAR(t[1], 1, 1e-9);
            } else {
                EXPECT_NEAR(t[0], 1 - f, 1e-9);
                EXPECT_NEAR(t[1], f, 1e-9);
            }
        }
        // Rougher reflects less (single scattering loses energy).
        EXPECT_LT(dfg_terms(m, 0.5, 1.0)[0] + dfg_terms(m, 0.5, 1.0)[1],
                  dfg_terms(m, 0.5, 0.25)[0] + dfg_terms(m, 0.5, 0.25)[1]);
    }
}

TEST(Dfg, TableRowsAreTheConsumersRoughness)
{
    const int n = 16;
    for (DfgModel m : models) {
        const Image t = dfg_table(m, n);
        ASSERT_EQ(t.channels, 2);
        for (int y : { 0, 7, 15 })
            for (int x : { 0, 9, 15 }) {
                const double r =
                    m == DfgModel::karis ? (n - y - 0.5) / n : std::min(1.0, (n - y + 0.5) / n);
                const auto want = dfg_terms(m, (x + 0.5) / n, r * r);
                EXPECT_FLOAT_EQ(t.at(x, y)[0], float(want[0]));
                EXPECT_FLOAT_EQ(t.at(x, y)[1], float(want[1]));
            }
    }
}
