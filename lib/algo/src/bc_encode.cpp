#include "texkit/algo/bc_encode.h"

#include "bc7_tables.h"

#include "texkit/algo/gpu_format.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <vector>

namespace texkit {

namespace {

int expand5(int v)
{
    return (v << 3) | (v >> 2);
}
int expand6(int v)
{
    return (v << 2) | (v >> 4);
}

// For every 8-bit value, the (high, low) pair of 5- or 6-bit endpoints whose
// 2/3 : 1/3 mix is nearest to it: constant blocks then use index 2.
struct SingleColour {
    uint8_t hi[256], lo[256];
    explicit SingleColour(int bits)
    {
        const int n = 1 << bits;
        for (int v = 0; v < 256; ++v) {
            double best = 1e9;
            for (int a = 0; a < n; ++a)
                for (int b = 0; b < n; ++b) {
                    double ea = bits == 5 ? expand5(a) : expand6(a);
                    double eb = bits == 5 ? expand5(b) : expand6(b);
                    double e  = std::abs((2 * ea + eb) / 3 - v);
                    // Ties go to the pair with the smaller endpoint spread
                    // (a == b when it is exact).
                    if (e < best - 1e-9
                        || (e < best + 1e-9 && std::abs(a - b) < std::abs(hi[v] - lo[v]))) {
                        best  = e;
                        hi[v] = uint8_t(a);
                        lo[v] = uint8_t(b);
                    }
                }
        }
    }
};

const SingleColour& single5()
{
    static const SingleColour t(5);
    return t;
}
const SingleColour& single6()
{
    static const SingleColour t(6);
    return t;
}

struct Vec {
    float r, g, b;
};
Vec operator-(Vec a, Vec b)
{
    return { a.r - b.r, a.g - b.g, a.b - b.b };
}
Vec operator+(Vec a, Vec b)
{
    return { a.r + b.r, a.g + b.g, a.b + b.b };
}
Vec operator*(float s, Vec a)
{
    return { s * a.r, s * a.g, s * a.b };
}
float dot(Vec a, Vec b)
{
    return a.r * b.r + a.g * b.g + a.b * b.b;
}

uint16_t pack565(Vec c)
{
    auto q = [](float v, int max) {
        return std::clamp(int(std::lround(v * max / 255.0f)), 0, max);
    };
    return uint16_t(q(c.r, 31) << 11 | q(c.g, 63) << 5 | q(c.b, 31));
}
Vec unpack565(uint16_t c)
{
    return { float(expand5(c >> 11)), float(expand6((c >> 5) & 63)), float(expand5(c & 31)) };
}

// The four-colour block for endpoints c0, c1: each texel's nearest colour;
// returns the squared error, fills the indices (palette order 0, 1, 2, 3).
float assign4(const Vec* px, uint16_t c0, uint16_t c1, uint8_t* idx)
{
    Vec p[4];
    p[0] = unpack565(c0);
    p[1] = unpack565(c1);
    p[2] = (1.0f / 3.0f) * (2.0f * p[0] + p[1]);
    p[3] = (1.0f / 3.0f) * (p[0] + 2.0f * p[1]);
    // The four colours lie evenly on the segment p0 -> p1, so the nearest
    // is the one nearest the texel's projection on it.
    static const uint8_t at_step[4] = { 0, 2, 3, 1 }; // palette index of step 0..3
    const Vec d                     = p[1] - p[0];
    const float dd                  = dot(d, d);
    const float s                   = dd > 0 ? 3.0f / dd : 0.0f;
    float total                     = 0;
    for (int i = 0; i < 16; ++i) {
        int step = std::clamp(int(dot(px[i] - p[0], d) * s + 0.5f), 0, 3);
        idx[i]   = at_step[step];
        Vec e    = px[i] - p[idx[i]];
        total += dot(e, e);
    }
    return total;
}

void write_bc1(uint16_t c0, uint16_t c1, const uint8_t* idx, uint8_t* out)
{
    // Four-colour mode needs c0 > c1: swap the ends (and 0<->1, 2<->3).
    uint8_t map[4] = { 0, 1, 2, 3 };
    if (c0 < c1) {
        std::swap(c0, c1);
        map[0] = 1, map[1] = 0, map[2] = 3, map[3] = 2;
    } else if (c0 == c1) {
        map[1] = map[2] = map[3] = 0; // one colour: every index reads c0
    }
    out[0] = uint8_t(c0), out[1] = uint8_t(c0 >> 8);
    out[2] = uint8_t(c1), out[3] = uint8_t(c1 >> 8);
    uint32_t bits = 0;
    for (int i = 0; i < 16; ++i)
        bits |= uint32_t(map[idx[i]]) << (2 * i);
    for (int k = 0; k < 4; ++k)
        out[4 + k] = uint8_t(bits >> (8 * k));
}

} // namespace

void bc4_palette(int r0, int r1, float pal[8])
{
    pal[0] = float(r0), pal[1] = float(r1);
    if (r0 > r1) {
        for (int i = 1; i < 7; ++i)
            pal[i + 1] = (float(7 - i) * r0 + float(i) * r1) / 7.0f;
    } else {
        for (int i = 1; i < 5; ++i)
            pal[i + 1] = (float(5 - i) * r0 + float(i) * r1) / 5.0f;
        pal[6] = 0.0f;
        pal[7] = 255.0f;
    }
}

namespace {

float bc4_assign(const float* v, int r0, int r1, uint8_t* idx)
{
    float pal[8];
    bc4_palette(r0, r1, pal);
    // The interpolated values are evenly spaced from r1 to r0: the nearest
    // is found by rounding; the six-value mode also weighs its 0 and 255.
    const bool eight  = r0 > r1;
    const int steps   = eight ? 7 : 5;
    const float span  = float(r0 - r1);
    const float scale = span != 0 ? steps / span : 0.0f;
    float total       = 0;
    for (int i = 0; i < 16; ++i) {
        int step = std::clamp(int((v[i] - r1) * scale + 0.5f), 0, steps);
        int k    = span == 0 ? 0 : step == steps ? 0 : step == 0 ? 1 : (eight ? 8 : 6) - step;
        float e  = (v[i] - pal[k]) * (v[i] - pal[k]);
        if (!eight)
            for (int f = 6; f < 8; ++f) {
                float ef = (v[i] - pal[f]) * (v[i] - pal[f]);
                if (ef < e)
                    e = ef, k = f;
            }
        idx[i] = uint8_t(k);
        total += e;
    }
    return total;
}

// The weight of end r0 in palette entry k.
float bc4_weight(int r0, int r1, int k)
{
    if (k == 0)
        return 1;
    if (k == 1)
        return 0;
    if (r0 > r1)
        return float(8 - k) / 7.0f;
    return k >= 6 ? -1 : float(6 - k) / 5.0f; // -1: the fixed 0 or 255
}

} // namespace

void encode_bc1_block(const float rgb[48], int refinements, uint8_t out[8])
{
    Vec px[16];
    Vec lo { 255, 255, 255 }, hi { 0, 0, 0 }, mean { 0, 0, 0 };
    for (int i = 0; i < 16; ++i) {
        px[i] = { rgb[3 * i], rgb[3 * i + 1], rgb[3 * i + 2] };
        lo    = { std::min(lo.r, px[i].r), std::min(lo.g, px[i].g), std::min(lo.b, px[i].b) };
        hi    = { std::max(hi.r, px[i].r), std::max(hi.g, px[i].g), std::max(hi.b, px[i].b) };
        mean  = mean + (1.0f / 16.0f) * px[i];
    }
    uint8_t idx[16], best_idx[16];
    if (hi.r - lo.r < 0.5f && hi.g - lo.g < 0.5f && hi.b - lo.b < 0.5f) {
        // One colour: the best pair for each channel, every texel index 2.
        int r       = std::clamp(int(std::lround(mean.r)), 0, 255);
        int g       = std::clamp(int(std::lround(mean.g)), 0, 255);
        int b       = std::clamp(int(std::lround(mean.b)), 0, 255);
        uint16_t c0 = uint16_t(single5().hi[r] << 11 | single6().hi[g] << 5 | single5().hi[b]);
        uint16_t c1 = uint16_t(single5().lo[r] << 11 | single6().lo[g] << 5 | single5().lo[b]);
        std::fill_n(idx, 16, uint8_t(c0 == c1 ? 0 : 2));
        write_bc1(c0, c1, idx, out);
        return;
    }
    // Principal axis of the colours (power iteration on the covariance).
    float cov[6] = {};
    for (int i = 0; i < 16; ++i) {
        Vec d = px[i] - mean;
        cov[0] += d.r * d.r, cov[1] += d.r * d.g, cov[2] += d.r * d.b;
        cov[3] += d.g * d.g, cov[4] += d.g * d.b, cov[5] += d.b * d.b;
    }
    Vec axis = hi - lo;
    for (int it = 0; it < 8; ++it) {
        Vec n   = { cov[0] * axis.r + cov[1] * axis.g + cov[2] * axis.b,
                    cov[1] * axis.r + cov[3] * axis.g + cov[4] * axis.b,
                    cov[2] * axis.r + cov[4] * axis.g + cov[5] * axis.b };
        float m = std::max({ std::abs(n.r), std::abs(n.g), std::abs(n.b) });
        if (m <= 0)
            break;
        axis = (1.0f / m) * n;
    }
    float l2 = dot(axis, axis);
    if (l2 <= 0)
        axis = { 1, 1, 1 }, l2 = 3;
    float tmin = 1e30f, tmax = -1e30f;
    for (int i = 0; i < 16; ++i) {
        float t = dot(px[i] - mean, axis) / l2;
        tmin    = std::min(tmin, t);
        tmax    = std::max(tmax, t);
    }
    Vec e0 = mean + tmax * axis, e1 = mean + tmin * axis;
    uint16_t best0 = pack565(e0), best1 = pack565(e1);
    float best_err = assign4(px, best0, best1, best_idx);
    std::memcpy(idx, best_idx, 16);
    // Refit the ends to the texels' choices by least squares, re-choose.
    static const float w0[4] = { 1.0f, 0.0f, 2.0f / 3.0f, 1.0f / 3.0f };
    for (int it = 0; it < refinements; ++it) {
        float aa = 0, ab = 0, bb = 0;
        Vec ac { 0, 0, 0 }, bc { 0, 0, 0 };
        for (int i = 0; i < 16; ++i) {
            float a = w0[idx[i]], b = 1 - a;
            aa += a * a, ab += a * b, bb += b * b;
            ac = ac + a * px[i];
            bc = bc + b * px[i];
        }
        float det = aa * bb - ab * ab;
        if (std::abs(det) < 1e-6f)
            break;
        e0          = (1 / det) * (bb * ac - ab * bc);
        e1          = (1 / det) * (aa * bc - ab * ac);
        uint16_t c0 = pack565(e0), c1 = pack565(e1);
        float err = assign4(px, c0, c1, idx);
        if (err < best_err) {
            best_err = err, best0 = c0, best1 = c1;
            std::memcpy(best_idx, idx, 16);
        } else {
            break;
        }
    }
    // Rounding the ends to 5:6:5 loses most where gradients are smooth:
    // step each end's channels by one unit while that lowers the error.
    for (int pass = 0; pass < refinements; ++pass) {
        bool better = false;
        for (int end = 0; end < 2; ++end)
            for (int ch = 0; ch < 3; ++ch)
                for (int step : { -1, 1 }) {
                    uint16_t c[2]   = { best0, best1 };
                    const int shift = ch == 0 ? 11 : ch == 1 ? 5 : 0;
                    const int max   = ch == 1 ? 63 : 31;
                    const int v     = (c[end] >> shift & max) + step;
                    if (v < 0 || v > max)
                        continue;
                    c[end]    = uint16_t((c[end] & ~(max << shift)) | v << shift);
                    float err = assign4(px, c[0], c[1], idx);
                    if (err < best_err) {
                        best_err = err, best0 = c[0], best1 = c[1];
                        std::memcpy(best_idx, idx, 16);
                        better = true;
                    }
                }
        if (!better)
            break;
    }
    write_bc1(best0, best1, best_idx, out);
}

void encode_bc4_block(const float values[16], int refinements, uint8_t out[8])
{
    float lo = 255, hi = 0;
    for (int i = 0; i < 16; ++i)
        lo = std::min(lo, values[i]), hi = std::max(hi, values[i]);
    int r_lo = std::clamp(int(std::lround(lo)), 0, 255);
    int r_hi = std::clamp(int(std::lround(hi)), 0, 255);
    uint8_t idx[16], best_idx[16];
    int best0 = r_hi, best1 = r_lo;
    float best_err = 1e30f;
    auto consider  = [&](int r0, int r1) {
        float e = bc4_assign(values, r0, r1, idx);
        if (e < best_err) {
            best_err = e, best0 = r0, best1 = r1;
            std::memcpy(best_idx, idx, 16);
        }
        return e;
    };
    // Eight values over the range (r0 > r1); one value is exact at index 0.
    consider(r_hi, r_lo);
    for (int mode = 0; mode < 2; ++mode) {
        // mode 0: eight values; mode 1: six values between the inner texels,
        // 0 and 255 for the others.
        int r0 = best0, r1 = best1;
        if (mode == 1 && lo > 0.5f && hi < 254.5f)
            break; // the six-value mode pays only when 0 or 255 is wanted
        if (mode == 1) {
            float in_lo = 255, in_hi = 0;
            for (int i = 0; i < 16; ++i)
                if (values[i] > 0.5f && values[i] < 254.5f)
                    in_lo = std::min(in_lo, values[i]), in_hi = std::max(in_hi, values[i]);
            if (in_lo > in_hi)
                continue;
            r0 = std::clamp(int(std::lround(in_lo)), 0, 255);
            r1 = std::clamp(int(std::lround(in_hi)), 0, 255);
            consider(r0, r1);
        }
        for (int it = 0; it < std::min(refinements, 2); ++it) {
            bc4_assign(values, r0, r1, idx);
            float aa = 0, ab = 0, bb = 0, av = 0, bv = 0;
            for (int i = 0; i < 16; ++i) {
                float a = bc4_weight(r0, r1, idx[i]);
                if (a < 0)
                    continue; // a fixed end
                float b = 1 - a;
                aa += a * a, ab += a * b, bb += b * b, av += a * values[i], bv += b * values[i];
            }
            float det = aa * bb - ab * ab;
            if (std::abs(det) < 1e-6f)
                break;
            int n0 = std::clamp(int(std::lround((bb * av - ab * bv) / det)), 0, 255);
            int n1 = std::clamp(int(std::lround((aa * bv - ab * av) / det)), 0, 255);
            if (mode == 0 && n0 <= n1) // keep the eight-value order
                std::swap(n0, n1);
            if (mode == 0 && n0 == n1)
                n0 = std::min(255, n0 + 1), n1 = n0 - 1;
            if (mode == 1 && n0 > n1)
                std::swap(n0, n1);
            if (n0 == r0 && n1 == r1)
                break;
            r0 = n0, r1 = n1;
            consider(r0, r1);
        }
    }
    out[0] = uint8_t(best0), out[1] = uint8_t(best1);
    uint64_t bits = 0;
    for (int i = 0; i < 16; ++i)
        bits |= uint64_t(best_idx[i]) << (3 * i);
    for (int k = 0; k < 6; ++k)
        out[2 + k] = uint8_t(bits >> (8 * k));
}

} // namespace texkit

namespace texkit {

namespace {

struct Bc7Ends {
    int e[2][4]; // 8-bit endpoint values as decoded: (7-bit << 1) | p
};

// An 8-bit end from its 7 bits and p-bit.
int bc7_value(float v, int p)
{
    int q = std::clamp(int(std::lround((v - p) / 2.0f)), 0, 127);
    return q << 1 | p;
}

// The line through the listed texels (all 16 when `texels` is null), C
// channels each, `stride` floats apart: their mean, the principal axis
// (power iteration on the covariance, starting from `axis`) and, as its
// ends, the texels' extreme projections on it.
template <int C>
void fit_line(const float* px, int stride, const int* texels, int count, float (&axis)[C],
              int iterations, float (&ends)[2][C])
{
    auto texel    = [&](int j) { return px + stride * (texels ? texels[j] : j); };
    float mean[C] = {}, cov[C][C] = {};
    for (int j = 0; j < count; ++j)
        for (int c = 0; c < C; ++c)
            mean[c] += texel(j)[c] / float(count);
    for (int j = 0; j < count; ++j)
        for (int a = 0; a < C; ++a)
            for (int b = 0; b < C; ++b)
                cov[a][b] += (texel(j)[a] - mean[a]) * (texel(j)[b] - mean[b]);
    for (int it = 0; it < iterations; ++it) {
        float n[C] = {}, m = 0;
        for (int a = 0; a < C; ++a) {
            for (int b = 0; b < C; ++b)
                n[a] += cov[a][b] * axis[b];
            m = std::max(m, std::abs(n[a]));
        }
        if (m <= 0)
            break;
        for (int c = 0; c < C; ++c)
            axis[c] = n[c] / m;
    }
    float l2 = 0;
    for (float a : axis)
        l2 += a * a;
    float tmin = 0, tmax = 0;
    if (l2 > 0)
        for (int j = 0; j < count; ++j) {
            float t = 0;
            for (int c = 0; c < C; ++c)
                t += (texel(j)[c] - mean[c]) * axis[c];
            tmin = std::min(tmin, t / l2), tmax = std::max(tmax, t / l2);
        }
    for (int c = 0; c < C; ++c) {
        ends[0][c] = mean[c] + tmin * axis[c];
        ends[1][c] = mean[c] + tmax * axis[c];
    }
}

// Least squares for a line's two ends given each listed texel's palette
// index (its weight of the second end: weights64[index] / 64); false when
// the weights cannot tell the ends apart.
template <int C>
bool refit_ends(const float* px, int stride, const int* texels, int count, const int* weights64,
                const uint8_t* idx, float (&ends)[2][C])
{
    float aa = 0, ab = 0, bb = 0, av[C] = {}, bv[C] = {};
    for (int j = 0; j < count; ++j) {
        const int i    = texels ? texels[j] : j;
        const float* p = px + stride * i;
        float b = weights64[idx[i]] / 64.0f, a = 1 - b;
        aa += a * a, ab += a * b, bb += b * b;
        for (int c = 0; c < C; ++c)
            av[c] += a * p[c], bv[c] += b * p[c];
    }
    const float det = aa * bb - ab * ab;
    if (std::abs(det) < 1e-6f)
        return false;
    for (int c = 0; c < C; ++c) {
        ends[0][c] = (bb * av[c] - ab * bv[c]) / det;
        ends[1][c] = (aa * bv[c] - ab * av[c]) / det;
    }
    return true;
}

// For each listed texel, the nearest of a palette of N colours along one
// line (pal[0] and pal[N-1] its ends, nearly evenly spaced between: the
// nearest is one of the two steps around the texel's projection). Fills
// the texels' indices; returns their squared error.
template <int C, int N>
float nearest_on_line(const float (&pal)[N][C], const float* px, int stride, const int* texels,
                      int count, uint8_t* idx)
{
    float d[C], dd = 0;
    for (int c = 0; c < C; ++c) {
        d[c] = pal[N - 1][c] - pal[0][c];
        dd += d[c] * d[c];
    }
    const float scale = dd > 0 ? float(N - 1) / dd : 0.0f;
    float total       = 0;
    for (int j = 0; j < count; ++j) {
        const int i    = texels ? texels[j] : j;
        const float* p = px + stride * i;
        float t        = 0;
        for (int c = 0; c < C; ++c)
            t += (p[c] - pal[0][c]) * d[c];
        const int k0 = std::clamp(int(t * scale), 0, N - 2);
        float e0 = 0, e1 = 0;
        for (int c = 0; c < C; ++c) {
            float a = p[c] - pal[k0][c], b = p[c] - pal[k0 + 1][c];
            e0 += a * a, e1 += b * b;
        }
        idx[i] = uint8_t(k0 + (e1 < e0));
        total += std::min(e0, e1);
    }
    return total;
}

// Each texel's nearest of the 16 colours between the ends; C = 3 leaves
// alpha out (opaque blocks, whose alpha ends are both 255).
template <int C> float bc7_assign(const float* px, const Bc7Ends& ends, uint8_t* idx)
{
    float pal[16][C];
    for (int k = 0; k < 16; ++k)
        for (int c = 0; c < C; ++c)
            pal[k][c] = float(
                ((64 - bc7::weights4[k]) * ends.e[0][c] + bc7::weights4[k] * ends.e[1][c] + 32)
                >> 6);
    return nearest_on_line(pal, px, 4, nullptr, 16, idx);
}

float bc7_assign(const float* px, const Bc7Ends& ends, bool opaque, uint8_t* idx)
{
    return opaque ? bc7_assign<3>(px, ends, idx) : bc7_assign<4>(px, ends, idx);
}

// Quantises float ends to 7 bits and p-bits, trying the four p-bit pairs;
// opaque blocks keep both p-bits 1, so that alpha stays 255 exactly.
float bc7_quantise(const float* px, const float e0[4], const float e1[4], bool opaque,
                   Bc7Ends& out, uint8_t* idx)
{
    float best = 1e30f;
    uint8_t tmp[16];
    for (int p0 = opaque; p0 < 2; ++p0)
        for (int p1 = opaque; p1 < 2; ++p1) {
            Bc7Ends e;
            for (int c = 0; c < 4; ++c) {
                e.e[0][c] = bc7_value(opaque && c == 3 ? 255.0f : e0[c], p0);
                e.e[1][c] = bc7_value(opaque && c == 3 ? 255.0f : e1[c], p1);
            }
            float err = bc7_assign(px, e, opaque, tmp);
            if (err < best) {
                best = err, out = e;
                std::memcpy(idx, tmp, 16);
            }
        }
    return best;
}

void put_bits(uint8_t* out, int& at, uint32_t value, int bits)
{
    for (int b = 0; b < bits; ++b, ++at)
        if (value >> b & 1)
            out[at >> 3] |= uint8_t(1 << (at & 7));
}

uint32_t get_bits(const uint8_t* in, int& at, int bits)
{
    uint32_t v = 0;
    for (int b = 0; b < bits; ++b, ++at)
        v |= uint32_t(in[at >> 3] >> (at & 7) & 1) << b;
    return v;
}

} // namespace

namespace {

// BC7 mode 6 for the block; returns its squared error.
float encode_bc7_mode6(const float rgba[64], int refinements, uint8_t out[16])
{
    float lo[4] = { 255, 255, 255, 255 }, hi[4] = {};
    for (int i = 0; i < 16; ++i)
        for (int c = 0; c < 4; ++c) {
            lo[c] = std::min(lo[c], rgba[4 * i + c]);
            hi[c] = std::max(hi[c], rgba[4 * i + c]);
        }
    const bool opaque = lo[3] == 255.0f;
    float axis[4], ends[2][4];
    for (int c = 0; c < 4; ++c)
        axis[c] = hi[c] - lo[c];
    fit_line(rgba, 4, nullptr, 16, axis, 8, ends);
    Bc7Ends best;
    uint8_t best_idx[16], idx[16];
    float best_err = bc7_quantise(rgba, ends[0], ends[1], opaque, best, best_idx);
    std::memcpy(idx, best_idx, 16);
    for (int it = 0; it < (refinements + 1) / 2 && best_err > 0; ++it) {
        if (!refit_ends(rgba, 4, nullptr, 16, bc7::weights4, idx, ends))
            break;
        Bc7Ends e;
        float err = bc7_quantise(rgba, ends[0], ends[1], opaque, e, idx);
        if (err >= best_err)
            break;
        best_err = err, best = e;
        std::memcpy(best_idx, idx, 16);
    }
    // Step each end's 7-bit channels by one while that lowers the error
    // (alpha only where it varies).
    const int channels = lo[3] == hi[3] ? 3 : 4;
    for (int pass = 0; pass < (refinements + 3) / 4 && best_err > 0; ++pass) {
        bool better = false;
        for (int end = 0; end < 2; ++end)
            for (int c = 0; c < channels; ++c)
                for (int step : { -2, 2 }) {
                    Bc7Ends e = best;
                    int v     = e.e[end][c] + step;
                    if (v < 0 || v > 255)
                        continue;
                    e.e[end][c] = v;
                    float err   = bc7_assign(rgba, e, opaque, idx);
                    if (err < best_err) {
                        best_err = err, best = e, better = true;
                        std::memcpy(best_idx, idx, 16);
                    }
                }
        if (!better)
            break;
    }
    // Texel 0's index is stored in 3 bits: its top bit must be 0, else the
    // ends swap and every index reverses.
    if (best_idx[0] & 8) {
        std::swap(best.e[0], best.e[1]);
        for (uint8_t& k : best_idx)
            k = uint8_t(15 - k);
    }
    std::memset(out, 0, 16);
    int at = 0;
    put_bits(out, at, 1u << 6, 7); // mode 6
    for (int c = 0; c < 4; ++c)
        for (int end = 0; end < 2; ++end)
            put_bits(out, at, uint32_t(best.e[end][c] >> 1), 7);
    put_bits(out, at, uint32_t(best.e[0][0] & 1), 1);
    put_bits(out, at, uint32_t(best.e[1][0] & 1), 1);
    for (int i = 0; i < 16; ++i)
        put_bits(out, at, best_idx[i], i == 0 ? 3 : 4);
    return best_err;
}

// BC7 mode 1: two subsets (bc7::partitions2), each an RGB line of 6-bit
// ends with a p-bit shared by its two ends, 3-bit indices.

int expand7(int v)
{
    return (v << 1) | (v >> 6);
}

// One subset of mode 1: its texels, ends (6-bit values and the p-bit) and
// indices.
struct Bc7Subset {
    int n = 0;
    int texel[16];
    int q[2][3] = {}; // 6-bit ends
    int p       = 0;
    uint8_t idx[16]; // per texel of the block
    float err = 0;
};

float subset_assign(const float* px, Bc7Subset& s, const int q[2][3], int p, uint8_t* idx)
{
    int e[2][3];
    float pal[8][3];
    for (int end = 0; end < 2; ++end)
        for (int c = 0; c < 3; ++c)
            e[end][c] = expand7(q[end][c] << 1 | p);
    for (int k = 0; k < 8; ++k)
        for (int c = 0; c < 3; ++c)
            pal[k][c] = float(
                ((64 - bc7::weights3[k]) * e[0][c] + bc7::weights3[k] * e[1][c] + 32) >> 6);
    return nearest_on_line(pal, px, 4, s.texel, s.n, idx);
}

// Fits one subset: principal axis, then refits; keeps the best ends.
void fit_subset(const float* px, Bc7Subset& s, int refinements)
{
    float axis[3] = { 1, 1, 1 }, ends[2][3];
    fit_line(px, 4, s.texel, s.n, axis, 6, ends);
    s.err = 1e30f;
    uint8_t idx[16];
    for (int it = 0; it <= refinements; ++it) {
        // Quantise (both p-bits), keep the better.
        bool improved = false;
        for (int p = 0; p < 2; ++p) {
            int q[2][3];
            for (int end = 0; end < 2; ++end)
                for (int c = 0; c < 3; ++c)
                    q[end][c] = std::clamp(int(std::lround((ends[end][c] * 127.0f / 255.0f - p)
                                                           / 2.0f)),
                                           0, 63);
            float err = subset_assign(px, s, q, p, idx);
            if (err < s.err) {
                s.err = err, s.p = p, improved = true;
                std::memcpy(s.q, q, sizeof q);
                for (int j = 0; j < s.n; ++j)
                    s.idx[s.texel[j]] = idx[s.texel[j]];
            }
        }
        if (!improved || it == refinements
            || !refit_ends(px, 4, s.texel, s.n, bc7::weights3, s.idx, ends))
            break;
    }
}

// An estimate of a partition's error: what is left off each subset's
// principal line (the covariance's trace less its largest eigenvalue).
float partition_estimate(const float* px, int stride, uint16_t mask)
{
    float total = 0;
    for (int sub = 0; sub < 2; ++sub) {
        float sum[3] = {}, sq[6] = {};
        int n = 0;
        for (int i = 0; i < 16; ++i) {
            if (((mask >> i) & 1) != sub)
                continue;
            const float* c = px + stride * i;
            ++n;
            for (int k = 0; k < 3; ++k)
                sum[k] += c[k];
            sq[0] += c[0] * c[0], sq[1] += c[0] * c[1], sq[2] += c[0] * c[2];
            sq[3] += c[1] * c[1], sq[4] += c[1] * c[2], sq[5] += c[2] * c[2];
        }
        if (n < 2)
            continue;
        const float inv = 1.0f / float(n);
        float cov[6]    = { sq[0] - sum[0] * sum[0] * inv, sq[1] - sum[0] * sum[1] * inv,
                            sq[2] - sum[0] * sum[2] * inv, sq[3] - sum[1] * sum[1] * inv,
                            sq[4] - sum[1] * sum[2] * inv, sq[5] - sum[2] * sum[2] * inv };
        float v[3] = { 1, 1, 1 }, lambda = 0;
        for (int it = 0; it < 4; ++it) {
            float w[3] = { cov[0] * v[0] + cov[1] * v[1] + cov[2] * v[2],
                           cov[1] * v[0] + cov[3] * v[1] + cov[4] * v[2],
                           cov[2] * v[0] + cov[4] * v[1] + cov[5] * v[2] };
            float l    = std::sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]);
            if (l <= 0)
                break;
            lambda = l / std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
            for (int k = 0; k < 3; ++k)
                v[k] = w[k] / l;
        }
        total += cov[0] + cov[3] + cov[5] - lambda;
    }
    return total;
}

// BC7 mode 1 for an opaque block, trying the `tries` partitions with the
// lowest estimates; returns its squared error (alpha is 255 exactly).
float encode_bc7_mode1(const float rgba[64], int refinements, int tries, uint8_t out[16])
{
    std::pair<float, int> est[64];
    for (int p = 0; p < 64; ++p)
        est[p] = { partition_estimate(rgba, 4, bc7::partitions2[p]), p };
    std::partial_sort(est, est + tries, est + 64);
    float best_err = 1e30f;
    int best_part  = 0;
    Bc7Subset best[2];
    for (int t = 0; t < tries; ++t) {
        const int part = est[t].second;
        Bc7Subset s[2];
        for (int i = 0; i < 16; ++i) {
            Bc7Subset& sub     = s[(bc7::partitions2[part] >> i) & 1];
            sub.texel[sub.n++] = i;
        }
        float err = 0;
        for (Bc7Subset& sub : s) {
            fit_subset(rgba, sub, refinements);
            err += sub.err;
        }
        if (err < best_err) {
            best_err = err, best_part = part;
            best[0] = s[0], best[1] = s[1];
        }
    }
    // Each subset's anchor index has its top bit 0: else swap its ends.
    uint8_t idx[16];
    for (int sub = 0; sub < 2; ++sub) {
        Bc7Subset& s     = best[sub];
        const int anchor = sub == 0 ? 0 : bc7::anchors2[best_part];
        const bool flip  = s.idx[anchor] & 4;
        if (flip)
            for (int c = 0; c < 3; ++c)
                std::swap(s.q[0][c], s.q[1][c]);
        for (int j = 0; j < s.n; ++j)
            idx[s.texel[j]] = uint8_t(flip ? 7 - s.idx[s.texel[j]] : s.idx[s.texel[j]]);
    }
    std::memset(out, 0, 16);
    int at = 0;
    put_bits(out, at, 2, 2); // mode 1
    put_bits(out, at, uint32_t(best_part), 6);
    for (int c = 0; c < 3; ++c)
        for (int sub = 0; sub < 2; ++sub)
            for (int end = 0; end < 2; ++end)
                put_bits(out, at, uint32_t(best[sub].q[end][c]), 6);
    put_bits(out, at, uint32_t(best[0].p), 1);
    put_bits(out, at, uint32_t(best[1].p), 1);
    for (int i = 0; i < 16; ++i)
        put_bits(out, at, idx[i], i == 0 || i == bc7::anchors2[best_part] ? 2 : 3);
    return best_err;
}

} // namespace

void encode_bc7_block(const float rgba[64], int refinements, uint8_t out[16])
{
    float err   = encode_bc7_mode6(rgba, refinements, out);
    bool opaque = true;
    for (int i = 0; i < 16; ++i)
        opaque = opaque && rgba[4 * i + 3] == 255.0f;
    // Two subsets where one line leaves more than a code value or so a
    // texel (smooth blocks keep mode 6's 4-bit indices).
    if (!opaque || err <= 16 * 2.0f)
        return;
    uint8_t two[16];
    if (encode_bc7_mode1(rgba, refinements, refinements >= 4 ? 4 : 1, two) < err)
        std::memcpy(out, two, 16);
}

} // namespace texkit

namespace texkit {

namespace {

// BC6H's fourteen modes as the specification tables them (Microsoft's "BC6H
// format", from the D3D11 functional specification): the mode bits, the
// regions, the bits of the base end w and of the other ends' channels
// (deltas from w where `transformed`), and where each bit of each end sits,
// in the table's own notation after the mode bits: rw[9:0] is end w's red
// bits 0 to 9, read from the block lowest first; rw[10:15] runs backwards
// (the block's first bit is bit 15). Ends w, x are region 0's; y, z region 1's.
struct Bc6hModeSpec {
    int mode_bits, mode_value, regions, base, delta[3];
    bool transformed;
    const char* layout;
};
constexpr Bc6hModeSpec bc6h_mode_specs[14] = {
    { 2,
      0x00,
      2,
      10,
      { 5, 5, 5 },
      true,
      "gy[4] by[4] bz[4] rw[9:0] gw[9:0] bw[9:0] rx[4:0] gz[4] gy[3:0] gx[4:0] bz[0] gz[3:0] "
      "bx[4:0] bz[1] by[3:0] ry[4:0] bz[2] rz[4:0] bz[3]" },
    { 2,
      0x01,
      2,
      7,
      { 6, 6, 6 },
      true,
      "gy[5] gz[4] gz[5] rw[6:0] bz[0] bz[1] by[4] gw[6:0] by[5] bz[2] gy[4] bw[6:0] bz[3] "
      "bz[5] bz[4] rx[5:0] gy[3:0] gx[5:0] gz[3:0] bx[5:0] by[3:0] ry[5:0] rz[5:0]" },
    { 5,
      0x02,
      2,
      11,
      { 5, 4, 4 },
      true,
      "rw[9:0] gw[9:0] bw[9:0] rx[4:0] rw[10] gy[3:0] gx[3:0] gw[10] bz[0] gz[3:0] bx[3:0] "
      "bw[10] bz[1] by[3:0] ry[4:0] bz[2] rz[4:0] bz[3]" },
    { 5,
      0x06,
      2,
      11,
      { 4, 5, 4 },
      true,
      "rw[9:0] gw[9:0] bw[9:0] rx[3:0] rw[10] gz[4] gy[3:0] gx[4:0] gw[10] gz[3:0] bx[3:0] "
      "bw[10] bz[1] by[3:0] ry[3:0] bz[0] bz[2] rz[3:0] gy[4] bz[3]" },
    { 5,
      0x0A,
      2,
      11,
      { 4, 4, 5 },
      true,
      "rw[9:0] gw[9:0] bw[9:0] rx[3:0] rw[10] by[4] gy[3:0] gx[3:0] gw[10] bz[0] gz[3:0] "
      "bx[4:0] bw[10] by[3:0] ry[3:0] bz[1] bz[2] rz[3:0] bz[4] bz[3]" },
    { 5,
      0x0E,
      2,
      9,
      { 5, 5, 5 },
      true,
      "rw[8:0] by[4] gw[8:0] gy[4] bw[8:0] bz[4] rx[4:0] gz[4] gy[3:0] gx[4:0] bz[0] gz[3:0] "
      "bx[4:0] bz[1] by[3:0] ry[4:0] bz[2] rz[4:0] bz[3]" },
    { 5,
      0x12,
      2,
      8,
      { 6, 5, 5 },
      true,
      "rw[7:0] gz[4] by[4] gw[7:0] bz[2] gy[4] bw[7:0] bz[3] bz[4] rx[5:0] gy[3:0] gx[4:0] "
      "bz[0] gz[3:0] bx[4:0] bz[1] by[3:0] ry[5:0] rz[5:0]" },
    { 5,
      0x16,
      2,
      8,
      { 5, 6, 5 },
      true,
      "rw[7:0] bz[0] by[4] gw[7:0] gy[5] gy[4] bw[7:0] gz[5] bz[4] rx[4:0] gz[4] gy[3:0] "
      "gx[5:0] gz[3:0] bx[4:0] bz[1] by[3:0] ry[4:0] bz[2] rz[4:0] bz[3]" },
    { 5,
      0x1A,
      2,
      8,
      { 5, 5, 6 },
      true,
      "rw[7:0] bz[1] by[4] gw[7:0] by[5] gy[4] bw[7:0] bz[5] bz[4] rx[4:0] gz[4] gy[3:0] "
      "gx[4:0] bz[0] gz[3:0] bx[5:0] by[3:0] ry[4:0] bz[2] rz[4:0] bz[3]" },
    { 5,
      0x1E,
      2,
      6,
      { 6, 6, 6 },
      false,
      "rw[5:0] gz[4] bz[0] bz[1] by[4] gw[5:0] gy[5] by[5] bz[2] gy[4] bw[5:0] gz[5] bz[3] "
      "bz[5] bz[4] rx[5:0] gy[3:0] gx[5:0] gz[3:0] bx[5:0] by[3:0] ry[5:0] rz[5:0]" },
    { 5,
      0x03,
      1,
      10,
      { 10, 10, 10 },
      false,
      "rw[9:0] gw[9:0] bw[9:0] rx[9:0] gx[9:0] bx[9:0]" },
    { 5,
      0x07,
      1,
      11,
      { 9, 9, 9 },
      true,
      "rw[9:0] gw[9:0] bw[9:0] rx[8:0] rw[10] gx[8:0] gw[10] bx[8:0] bw[10]" },
    { 5,
      0x0B,
      1,
      12,
      { 8, 8, 8 },
      true,
      "rw[9:0] gw[9:0] bw[9:0] rx[7:0] rw[10:11] gx[7:0] gw[10:11] bx[7:0] bw[10:11]" },
    { 5,
      0x0F,
      1,
      16,
      { 4, 4, 4 },
      true,
      "rw[9:0] gw[9:0] bw[9:0] rx[3:0] rw[10:15] gx[3:0] gw[10:15] bx[3:0] bw[10:15]" },
};
constexpr int bc6h_mode11 = 10; // index of the one-region 10-bit mode

// A run of block bits into bits first, first +- 1, ... of one end's channel.
struct Bc6hRun {
    int end, channel, first, count, step;
};
struct Bc6hMode {
    Bc6hModeSpec spec;
    std::vector<Bc6hRun> runs;
};

std::vector<Bc6hRun> parse_bc6h_layout(const char* layout)
{
    std::vector<Bc6hRun> runs;
    for (const char* p = layout; *p;) {
        if (*p == ' ') {
            ++p;
            continue;
        }
        Bc6hRun r {};
        r.channel = p[0] == 'r' ? 0 : p[0] == 'g' ? 1 : 2;
        r.end     = p[1] - 'w';
        char* q   = nullptr;
        int a = int(std::strtol(p + 3, &q, 10)), b = a;
        if (*q == ':')
            b = int(std::strtol(q + 1, &q, 10));
        r.first = b, r.count = std::abs(a - b) + 1, r.step = a >= b ? 1 : -1;
        runs.push_back(r);
        p = q + 1; // past ']'
    }
    return runs;
}

const std::array<Bc6hMode, 14>& bc6h_modes()
{
    static const std::array<Bc6hMode, 14> modes = [] {
        std::array<Bc6hMode, 14> m;
        for (int i = 0; i < 14; ++i)
            m[std::size_t(i)] = { bc6h_mode_specs[i],
                                  parse_bc6h_layout(bc6h_mode_specs[i].layout) };
        return m;
    }();
    return modes;
}

int sign_extend(int v, int bits)
{
    const int m = 1 << (bits - 1);
    v &= (1 << bits) - 1;
    return (v ^ m) - m;
}

// BC6H's steps from an end of `bits` bits to the 16-bit value it
// interpolates, and from the interpolated value to the half float's bits
// (the specification's rules).
int bc6h_unquantize(int e, int bits, bool is_signed)
{
    if (!is_signed) {
        if (bits >= 15 || e == 0)
            return e;
        if (e == (1 << bits) - 1)
            return 0xFFFF;
        return ((e << 16) + 0x8000) >> bits;
    }
    if (bits >= 16)
        return e;
    const bool neg = e < 0;
    int m          = neg ? -e : e;
    if (m >= (1 << (bits - 1)) - 1)
        m = 0x7FFF;
    else if (m != 0)
        m = ((m << 15) + 0x4000) >> (bits - 1);
    return neg ? -m : m;
}

// The end of `bits` bits that unquantises nearest to u.
int bc6h_quantize(float u, int bits, bool is_signed)
{
    if (!is_signed) {
        const int max = (1 << bits) - 1;
        return std::clamp(int(std::lround(u * float(1 << bits) / 65536.0f - 0.5f)), 0, max);
    }
    const int max = (1 << (bits - 1)) - 1;
    const int m =
        std::clamp(int(std::lround(std::abs(u) * float(1 << (bits - 1)) / 32768.0f - 0.5f)), 0,
                   max);
    return u < 0 ? -m : m;
}

uint16_t bc6h_finish(int v, bool is_signed)
{
    if (!is_signed)
        return uint16_t((v * 31) >> 6);
    return v < 0 ? uint16_t(0x8000 | (((-v) * 31) >> 5)) : uint16_t((v * 31) >> 5);
}

// A texel channel in the interpolation's domain: the value whose finish
// gives the half float's bits.
float bc6h_target(float v, bool is_signed)
{
    if (!std::isfinite(v))
        v = 0;
    if (!is_signed)
        v = std::max(v, 0.0f);
    v                   = std::clamp(v, -65504.0f, 65504.0f);
    const uint16_t h    = float_to_half(v);
    const float mag     = float(h & 0x7FFF);
    const bool negative = (h & 0x8000) != 0;
    if (!is_signed)
        return mag * 64.0f / 31.0f;
    return (negative ? -mag : mag) * 32.0f / 31.0f;
}

// A block's ends as a mode stores them before its transform: region 0's
// w, x and region 1's y, z, each channel at the mode's base bits.
struct Bc6hEnds {
    int e[4][3] = {};
};

// The block's texels split into its regions.
struct Bc6hRegions {
    int count = 1, part = 0;
    int n[2] = { 16, 0 };
    int texel[2][16];
    int anchor[2] = { 0, 0 };
    explicit Bc6hRegions(int partition = -1)
    {
        if (partition < 0) {
            for (int i = 0; i < 16; ++i)
                texel[0][i] = i;
            return;
        }
        count = 2, part = partition, n[0] = 0;
        for (int i = 0; i < 16; ++i) {
            const int r      = (bc7::partitions2[partition] >> i) & 1;
            texel[r][n[r]++] = i;
        }
        anchor[1] = bc7::anchors2[partition];
    }
};

// Whether the mode can store the ends: the base in its bits, the others in
// their deltas' (or, untransformed, their own) bits.
bool bc6h_fits(const Bc6hModeSpec& m, bool is_signed, const Bc6hEnds& q)
{
    auto in = [&](int v, int bits, bool sign) {
        return sign ? v >= -(1 << (bits - 1)) && v < (1 << (bits - 1))
                    : v >= 0 && v < (1 << bits);
    };
    for (int c = 0; c < 3; ++c) {
        if (!in(q.e[0][c], m.base, is_signed))
            return false;
        for (int end = 1; end < 2 * m.regions; ++end) {
            if (!in(q.e[end][c], m.base, is_signed))
                return false;
            if (m.transformed ? !in(q.e[end][c] - q.e[0][c], m.delta[c], true)
                              : !in(q.e[end][c], m.delta[c], is_signed))
                return false;
        }
    }
    return true;
}

// Brings the ends within the mode's reach: each end's channels clamped to
// what its delta from w can say.
void bc6h_clamp(const Bc6hModeSpec& m, Bc6hEnds& q)
{
    if (!m.transformed)
        return;
    for (int end = 1; end < 2 * m.regions; ++end)
        for (int c = 0; c < 3; ++c) {
            const int d = 1 << (m.delta[c] - 1);
            q.e[end][c] = q.e[0][c] + std::clamp(q.e[end][c] - q.e[0][c], -d, d - 1);
        }
}

// Each texel's nearest palette entry for the ends (`u`: the texels in the
// interpolation's domain); the anchors' top index bits are made 0 by
// swapping their region's ends (the weights are symmetric: the error is the
// same). Returns the squared error, or infinity when the mode cannot store
// the ends (or, swapped, their deltas).
float bc6h_assign(const Bc6hModeSpec& m, const Bc6hRegions& rg, const float* u, bool is_signed,
                  Bc6hEnds& q, uint8_t idx[16])
{
    constexpr float none = std::numeric_limits<float>::infinity();
    if (!bc6h_fits(m, is_signed, q))
        return none;
    const int* weights = rg.count == 2 ? bc7::weights3 : bc7::weights4;
    const int top      = rg.count == 2 ? 4 : 8;
    float total        = 0;
    bool swapped       = false;
    for (int r = 0; r < rg.count; ++r) {
        int un[2][3];
        for (int end = 0; end < 2; ++end)
            for (int c = 0; c < 3; ++c)
                un[end][c] = bc6h_unquantize(q.e[2 * r + end][c], m.base, is_signed);
        auto palette = [&](auto& pal) {
            constexpr int N = int(sizeof pal / sizeof pal[0]);
            for (int k = 0; k < N; ++k)
                for (int c = 0; c < 3; ++c)
                    pal[k][c] =
                        float(((64 - weights[k]) * un[0][c] + weights[k] * un[1][c] + 32) >> 6);
            return nearest_on_line(pal, u, 3, rg.texel[r], rg.n[r], idx);
        };
        if (rg.count == 2) {
            float pal[8][3];
            total += palette(pal);
        } else {
            float pal[16][3];
            total += palette(pal);
        }
        if (idx[rg.anchor[r]] & top) {
            swapped = true;
            std::swap(q.e[2 * r], q.e[2 * r + 1]);
            for (int j = 0; j < rg.n[r]; ++j)
                idx[rg.texel[r][j]] = uint8_t(2 * top - 1 - idx[rg.texel[r][j]]);
        }
    }
    // A swap moves the base end of a transformed mode: the deltas again.
    return !swapped || bc6h_fits(m, is_signed, q) ? total : none;
}

void write_bc6h(const Bc6hMode& mode, const Bc6hRegions& rg, const Bc6hEnds& q,
                const uint8_t idx[16], uint8_t out[16])
{
    const Bc6hModeSpec& m = mode.spec;
    uint32_t stored[4][3] = {};
    for (int c = 0; c < 3; ++c) {
        stored[0][c] = uint32_t(q.e[0][c]) & ((1u << m.base) - 1);
        for (int end = 1; end < 2 * m.regions; ++end)
            stored[end][c] = uint32_t(m.transformed ? q.e[end][c] - q.e[0][c] : q.e[end][c])
                             & ((1u << m.delta[c]) - 1);
    }
    std::memset(out, 0, 16);
    int at = 0;
    put_bits(out, at, uint32_t(m.mode_value), m.mode_bits);
    for (const Bc6hRun& r : mode.runs)
        for (int k = 0; k < r.count; ++k)
            put_bits(out, at, stored[r.end][r.channel] >> (r.first + k * r.step) & 1, 1);
    if (m.regions == 2)
        put_bits(out, at, uint32_t(rg.part), 5);
    const int bits = m.regions == 2 ? 3 : 4;
    for (int i = 0; i < 16; ++i)
        put_bits(out, at, idx[i], i == rg.anchor[0] || i == rg.anchor[1] ? bits - 1 : bits);
}

// The best ends found for one mode and set of regions.
struct Bc6hFit {
    Bc6hEnds q;
    uint8_t idx[16];
    float err = std::numeric_limits<float>::infinity();
};

// Quantises float ends (in the interpolation's domain) for the mode and
// keeps them in `best` when they decode closer.
bool bc6h_try(const Bc6hModeSpec& m, const Bc6hRegions& rg, const float* u, bool is_signed,
              const float (&ends)[4][3], Bc6hFit& best)
{
    Bc6hFit f;
    for (int end = 0; end < 2 * rg.count; ++end)
        for (int c = 0; c < 3; ++c)
            f.q.e[end][c] = bc6h_quantize(ends[end][c], m.base, is_signed);
    bc6h_clamp(m, f.q);
    f.err = bc6h_assign(m, rg, u, is_signed, f.q, f.idx);
    if (f.err >= best.err)
        return false;
    best = f;
    return true;
}

// Least-squares refits of the ends to the best indices, then steps of one
// in each stored channel, while they lower the error.
void bc6h_refine(const Bc6hModeSpec& m, const Bc6hRegions& rg, const float* u, bool is_signed,
                 int refinements, Bc6hFit& best)
{
    const int* weights = rg.count == 2 ? bc7::weights3 : bc7::weights4;
    for (int it = 0; it < refinements && best.err > 0; ++it) {
        float ends[4][3];
        bool ok = true;
        for (int r = 0; r < rg.count && ok; ++r) {
            float two[2][3];
            ok = refit_ends(u, 3, rg.texel[r], rg.n[r], weights, best.idx, two);
            std::memcpy(ends[2 * r], two, sizeof two);
        }
        if (!ok || !bc6h_try(m, rg, u, is_signed, ends, best))
            break;
    }
    for (int pass = 0; pass < (refinements + 1) / 2 && best.err > 0; ++pass) {
        bool better = false;
        for (int end = 0; end < 2 * rg.count; ++end)
            for (int c = 0; c < 3; ++c)
                for (int step : { -1, 1 }) {
                    Bc6hFit f;
                    f.q = best.q;
                    f.q.e[end][c] += step;
                    f.err = bc6h_assign(m, rg, u, is_signed, f.q, f.idx);
                    if (f.err < best.err)
                        best = f, better = true;
                }
        if (!better)
            break;
    }
}

// Each region's principal line, its ends ordered so that the anchor texel
// lies nearer the first.
void bc6h_lines(const Bc6hRegions& rg, const float* u, float (&ends)[4][3])
{
    for (int r = 0; r < rg.count; ++r) {
        float axis[3] = { 1, 1, 1 }, two[2][3];
        fit_line(u, 3, rg.texel[r], rg.n[r], axis, 6, two);
        float d0 = 0, d1 = 0;
        for (int c = 0; c < 3; ++c) {
            const float a = u[3 * rg.anchor[r] + c];
            d0 += (a - two[0][c]) * (a - two[0][c]);
            d1 += (a - two[1][c]) * (a - two[1][c]);
        }
        if (d1 < d0)
            std::swap(two[0], two[1]);
        std::memcpy(ends[2 * r], two, sizeof two);
    }
}

} // namespace

void encode_bc6h_block(const float rgb[48], bool is_signed, int refinements, uint8_t out[16])
{
    const auto& modes = bc6h_modes();
    float u[48];
    for (int i = 0; i < 48; ++i)
        u[i] = bc6h_target(rgb[i], is_signed);
    // One region, 10-bit ends, 4-bit indices.
    const Bc6hRegions one;
    const Bc6hModeSpec& m11 = modes[bc6h_mode11].spec;
    float ends[4][3];
    bc6h_lines(one, u, ends);
    Bc6hFit best;
    bc6h_try(m11, one, u, is_signed, ends, best);
    bc6h_refine(m11, one, u, is_signed, refinements, best);
    const Bc6hMode* best_mode = &modes[bc6h_mode11];
    Bc6hRegions best_regions  = one;
    // Two regions (modes 1-10, 3-bit indices) where one line leaves more
    // than a quarter of a 10-bit step per texel channel: the partitions whose
    // regions lie closest to their own lines, each in every mode, the best
    // refined.
    if (best.err > 48 * 16.0f * 16.0f) {
        std::pair<float, int> est[32];
        for (int p = 0; p < 32; ++p)
            est[p] = { partition_estimate(u, 3, bc7::partitions2[p]), p };
        const int tries = refinements >= 4 ? 4 : 1;
        std::partial_sort(est, est + tries, est + 32);
        Bc6hFit two;
        int two_mode = 0, two_part = 0;
        for (int t = 0; t < tries; ++t) {
            const Bc6hRegions rg(est[t].second);
            bc6h_lines(rg, u, ends);
            for (int mi = 0; mi < 10; ++mi)
                if (bc6h_try(modes[std::size_t(mi)].spec, rg, u, is_signed, ends, two))
                    two_mode = mi, two_part = est[t].second;
        }
        const Bc6hRegions rg(two_part);
        if (two.err < best.err) {
            bc6h_refine(modes[std::size_t(two_mode)].spec, rg, u, is_signed, refinements, two);
            if (two.err < best.err)
                best = two, best_mode = &modes[std::size_t(two_mode)], best_regions = rg;
        }
    }
    write_bc6h(*best_mode, best_regions, best.q, best.idx, out);
}

bool decode_bc6h_block(const uint8_t block[16], bool is_signed, float rgb[48])
{
    int at         = 0;
    uint32_t value = get_bits(block, at, 2);
    if (value > 1)
        value |= get_bits(block, at, 3) << 2;
    const Bc6hMode* mode = nullptr;
    for (const Bc6hMode& m : bc6h_modes())
        if (uint32_t(m.spec.mode_value) == value)
            mode = &m;
    if (!mode)
        return false; // a reserved mode
    const Bc6hModeSpec& m = mode->spec;
    uint32_t stored[4][3] = {};
    for (const Bc6hRun& r : mode->runs)
        for (int k = 0; k < r.count; ++k)
            stored[r.end][r.channel] |= get_bits(block, at, 1) << (r.first + k * r.step);
    const Bc6hRegions rg(m.regions == 2 ? int(get_bits(block, at, 5)) : -1);
    int un[4][3];
    for (int c = 0; c < 3; ++c) {
        const int w = is_signed ? sign_extend(int(stored[0][c]), m.base) : int(stored[0][c]);
        un[0][c]    = bc6h_unquantize(w, m.base, is_signed);
        for (int end = 1; end < 2 * m.regions; ++end) {
            int v = int(stored[end][c]);
            if (m.transformed || is_signed)
                v = sign_extend(v, m.delta[c]);
            if (m.transformed) {
                v = (v + w) & ((1 << m.base) - 1);
                if (is_signed)
                    v = sign_extend(v, m.base);
            }
            un[end][c] = bc6h_unquantize(v, m.base, is_signed);
        }
    }
    const int bits     = m.regions == 2 ? 3 : 4;
    const int* weights = m.regions == 2 ? bc7::weights3 : bc7::weights4;
    for (int i = 0; i < 16; ++i) {
        const int r = m.regions == 2 ? (bc7::partitions2[rg.part] >> i) & 1 : 0;
        const int k =
            int(get_bits(block, at, i == rg.anchor[0] || i == rg.anchor[1] ? bits - 1 : bits));
        for (int c = 0; c < 3; ++c) {
            const int v =
                ((64 - weights[k]) * un[2 * r][c] + weights[k] * un[2 * r + 1][c] + 32) >> 6;
            rgb[3 * i + c] = half_to_float(bc6h_finish(v, is_signed));
        }
    }
    return true;
}

} // namespace texkit
