// BC1 and BC4 block encoding (BC3 and BC5 are made of them): see
// texkit/algo/gpu/bc_encode.h for the method.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <vector>

#include "texkit/algo/gpu/bc_encode.h"
#include "texkit/core/math.h"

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

using Vec = Vec3f; // 8-bit-scale colours (x, y, z: red, green, blue)

uint16_t pack565(Vec c)
{
    auto q = [](float v, int max) {
        return std::clamp(int(std::lround(v * max / 255.0f)), 0, max);
    };
    return uint16_t(q(c.x, 31) << 11 | q(c.y, 63) << 5 | q(c.z, 31));
}
Vec unpack565(uint16_t c)
{
    return { float(expand5(c >> 11)), float(expand6((c >> 5) & 63)), float(expand5(c & 31)) };
}

// The principal axis of the texels about their mean: power iteration on
// their covariance from `start` (scaled to a largest component of 1).
Vec principal_axis(const Vec* px, Vec mean, Vec start)
{
    float cov[6] = {};
    for (int i = 0; i < 16; ++i) {
        const Vec d = px[i] - mean;
        cov[0] += d.x * d.x, cov[1] += d.x * d.y, cov[2] += d.x * d.z;
        cov[3] += d.y * d.y, cov[4] += d.y * d.z, cov[5] += d.z * d.z;
    }
    Vec axis = start;
    for (int it = 0; it < 8; ++it) {
        const Vec n   = { cov[0] * axis.x + cov[1] * axis.y + cov[2] * axis.z,
                          cov[1] * axis.x + cov[3] * axis.y + cov[4] * axis.z,
                          cov[2] * axis.x + cov[4] * axis.y + cov[5] * axis.z };
        const float m = std::max({ std::abs(n.x), std::abs(n.y), std::abs(n.z) });
        if (m <= 0)
            break;
        axis = (1.0f / m) * n;
    }
    return axis;
}

// The first end's weight in each palette entry: four colours, or three.
const float four_weights[4]  = { 1.0f, 0.0f, 2.0f / 3.0f, 1.0f / 3.0f };
const float three_weights[4] = { 1.0f, 0.0f, 0.5f, 0.0f };

// The ends that fit the texels' choices `idx` best by least squares (each
// texel weight[idx] of e0 and the rest of e1); false when they do not pin
// both ends down.
bool fit_ends(const Vec* px, const uint8_t* idx, const float weight[4], Vec& e0, Vec& e1)
{
    float aa = 0, ab = 0, bb = 0;
    Vec ac { 0, 0, 0 }, bc { 0, 0, 0 };
    for (int i = 0; i < 16; ++i) {
        const float a = weight[idx[i]], b = 1 - a;
        aa += a * a, ab += a * b, bb += b * b;
        ac = ac + a * px[i];
        bc = bc + b * px[i];
    }
    const float det = aa * bb - ab * ab;
    if (std::abs(det) < 1e-6f)
        return false;
    e0 = (1 / det) * (bb * ac - ab * bc);
    e1 = (1 / det) * (aa * bc - ab * ac);
    return true;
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
        lo    = { std::min(lo.x, px[i].x), std::min(lo.y, px[i].y), std::min(lo.z, px[i].z) };
        hi    = { std::max(hi.x, px[i].x), std::max(hi.y, px[i].y), std::max(hi.z, px[i].z) };
        mean  = mean + (1.0f / 16.0f) * px[i];
    }
    uint8_t idx[16], best_idx[16];
    if (hi.x - lo.x < 0.5f && hi.y - lo.y < 0.5f && hi.z - lo.z < 0.5f) {
        // One colour: the best pair for each channel, every texel index 2.
        int r       = std::clamp(int(std::lround(mean.x)), 0, 255);
        int g       = std::clamp(int(std::lround(mean.y)), 0, 255);
        int b       = std::clamp(int(std::lround(mean.z)), 0, 255);
        uint16_t c0 = uint16_t(single5().hi[r] << 11 | single6().hi[g] << 5 | single5().hi[b]);
        uint16_t c1 = uint16_t(single5().lo[r] << 11 | single6().lo[g] << 5 | single5().lo[b]);
        std::fill_n(idx, 16, uint8_t(c0 == c1 ? 0 : 2));
        write_bc1(c0, c1, idx, out);
        return;
    }
    Vec axis = principal_axis(px, mean, hi - lo);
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
    for (int it = 0; it < refinements; ++it) {
        if (!fit_ends(px, idx, four_weights, e0, e1))
            break;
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

namespace {

// ---- BC1 at best: cluster fit, judged as decoders decode ---------------------

// Decoders differ in BC1's arithmetic. rgbcx's (the D3D10 rule) expands
// the ends by bit replication and truncates (2a + b) / 3 and (a + b) / 2;
// OpenImageIO's (bcdec) expands them rounded, v * 255 / 31 (or 63), and
// rounds (2a + b + 1) / 3 and (a + b + 1) / 2. Measured on every pair of
// ends: they part on a fifth of the interpolated colours and an eighth of
// the ends. A block is judged by the sum of both decoders' squared
// errors: for colours p and q, (v - p)^2 + (v - q)^2 is twice
// (v - (p + q) / 2)^2 + ((p - q) / 2)^2.
struct Palette {
    Vec mean[4];
    float spread[4]; // ((p - q) / 2)^2 over the channels
    int n;
};

Palette palette_of(uint16_t c0, uint16_t c1)
{
    Palette pal {};
    pal.n = c0 > c1 ? 4 : 3;
    float m[4][3], s[4] = {};
    for (int ch = 0; ch < 3; ++ch) {
        const int shift = ch == 0 ? 11 : ch == 1 ? 5 : 0, max = ch == 1 ? 63 : 31;
        const int q0 = c0 >> shift & max, q1 = c1 >> shift & max;
        const int a1 = ch == 1 ? expand6(q0) : expand5(q0),
                  b1 = ch == 1 ? expand6(q1) : expand5(q1);
        const int a2 = ch == 1 ? (q0 * 259 + 33) >> 6 : (q0 * 527 + 23) >> 6;
        const int b2 = ch == 1 ? (q1 * 259 + 33) >> 6 : (q1 * 527 + 23) >> 6;
        int p[4], q[4];
        p[0] = a1, p[1] = b1, q[0] = a2, q[1] = b2;
        if (pal.n == 4) {
            p[2] = (2 * a1 + b1) / 3, p[3] = (a1 + 2 * b1) / 3;
            q[2] = (2 * a2 + b2 + 1) / 3, q[3] = (a2 + 2 * b2 + 1) / 3;
        } else {
            p[2] = (a1 + b1) / 2, q[2] = (a2 + b2 + 1) / 2;
        }
        for (int k = 0; k < pal.n; ++k) {
            m[k][ch] = 0.5f * float(p[k] + q[k]);
            s[k] += 0.25f * float((p[k] - q[k]) * (p[k] - q[k]));
        }
    }
    for (int k = 0; k < pal.n; ++k)
        pal.mean[k] = { m[k][0], m[k][1], m[k][2] }, pal.spread[k] = s[k];
    return pal;
}

// Half the sum of both decoders' squared errors for the block stored as
// (c0, c1), each texel taking its best colour (never the three-colour
// mode's black, which is transparent where alpha is read); fills the
// indices. Stops as soon as the sum reaches `limit` (the block to beat).
float judge(const Vec* px, uint16_t c0, uint16_t c1, uint8_t* idx, float limit)
{
    const Palette pal = palette_of(c0, c1);
    float total       = 0;
    for (int i = 0; i < 16 && total < limit; ++i) {
        float best = std::numeric_limits<float>::max();
        for (int k = 0; k < pal.n; ++k) {
            const Vec d   = px[i] - pal.mean[k];
            const float e = dot(d, d) + pal.spread[k];
            if (e < best)
                best = e, idx[i] = uint8_t(k);
        }
        total += best;
    }
    return total;
}

struct Bc1Block {
    uint16_t c0 = 0, c1 = 0;
    uint8_t idx[16] = {};
    float error     = std::numeric_limits<float>::max();
};

// Takes the ends (any order) in the given mode, if they judge better.
void consider(const Vec* px, uint16_t a, uint16_t b, bool four, Bc1Block& best)
{
    uint16_t c0 = four ? std::max(a, b) : std::min(a, b);
    uint16_t c1 = four ? std::min(a, b) : std::max(a, b);
    if (four && c0 == c1) // equal ends read as three colours: c0 alone
        four = false;
    uint8_t idx[16];
    const float e = judge(px, c0, c1, idx, best.error);
    if (e < best.error) {
        best.c0 = c0, best.c1 = c1, best.error = e;
        std::memcpy(best.idx, idx, 16);
    }
}

// The ways of cutting 16 texels ordered along an axis into `n` runs (n = 4:
// weights 1, 2/3, 1/3, 0 of the first end; n = 3: 1, 1/2, 0), with the
// least-squares sums that depend on the runs' lengths alone.
struct Cut {
    uint8_t a, b, c;    // run k ends before texel a, b, c (c = 16 for three)
    float A, B, C, inv; // sum of w^2, (1-w)^2, w(1-w); 1 / (AB - C^2)
};
std::vector<Cut> make_cuts(int runs)
{
    std::vector<Cut> cuts;
    for (int a = 0; a <= 16; ++a)
        for (int b = a; b <= 16; ++b)
            for (int c = runs == 4 ? b : 16; c <= 16; ++c) {
                const float n0 = float(a), n1 = float(b - a), n2 = float(c - b),
                            n3 = float(16 - c);
                Cut k { uint8_t(a), uint8_t(b), uint8_t(c), 0, 0, 0, 0 };
                if (runs == 4) {
                    k.A = n0 + (4 * n1 + n2) / 9;
                    k.B = n3 + (4 * n2 + n1) / 9;
                    k.C = 2 * (n1 + n2) / 9;
                } else {
                    k.A = n0 + n1 / 4, k.B = n2 + n1 / 4, k.C = n1 / 4;
                }
                const float det = k.A * k.B - k.C * k.C;
                if (det < 1e-3f)
                    continue; // every texel on one end: no line to fit
                k.inv = 1 / det;
                cuts.push_back(k);
            }
    return cuts;
}
const std::vector<Cut>& cuts(int runs)
{
    static const std::vector<Cut> four = make_cuts(4), three = make_cuts(3);
    return runs == 4 ? four : three;
}

// Cluster fit: the texels ordered along `axis`, every cut into runs scored
// by the least-squares error of its unrounded ends (the total less
// (B|X|^2 - 2C X.Y + A|Y|^2) / det, X and Y the texels' weighted sums);
// the `keep` best rounded to 5:6:5 and judged. Returns the new axis (the
// best cut's ends).
Vec cluster_fit(const Vec* px, Vec axis, int runs, Bc1Block& best)
{
    int order[16];
    float t[16];
    for (int i = 0; i < 16; ++i)
        order[i] = i, t[i] = dot(px[i], axis);
    std::stable_sort(order, order + 16, [&](int x, int y) { return t[x] < t[y]; });
    // Sorted high to low: the first run is the first end's.
    Vec prefix[17];
    prefix[0] = { 0, 0, 0 };
    for (int i = 0; i < 16; ++i)
        prefix[i + 1] = prefix[i] + px[order[15 - i]];
    const Vec total    = prefix[16];
    constexpr int keep = 6;
    float score[keep];
    const Cut* kept[keep] = {};
    std::fill_n(score, keep, -1.0f);
    for (const Cut& k : cuts(runs)) {
        const Vec X   = runs == 4 ? (1.0f / 3.0f) * (prefix[k.a] + prefix[k.b] + prefix[k.c])
                                  : 0.5f * (prefix[k.a] + prefix[k.b]);
        const Vec Y   = total - X;
        const float s = (k.B * dot(X, X) - 2 * k.C * dot(X, Y) + k.A * dot(Y, Y)) * k.inv;
        if (s <= score[keep - 1])
            continue;
        int j = keep - 1;
        for (; j > 0 && score[j - 1] < s; --j)
            score[j] = score[j - 1], kept[j] = kept[j - 1];
        score[j] = s, kept[j] = &k;
    }
    Vec next = axis;
    for (int j = 0; j < keep && kept[j]; ++j) {
        const Cut& k = *kept[j];
        const Vec X  = runs == 4 ? (1.0f / 3.0f) * (prefix[k.a] + prefix[k.b] + prefix[k.c])
                                 : 0.5f * (prefix[k.a] + prefix[k.b]);
        const Vec Y  = total - X;
        const Vec e0 = k.inv * (k.B * X - k.C * Y), e1 = k.inv * (k.A * Y - k.C * X);
        if (j == 0)
            next = e0 - e1;
        consider(px, pack565(e0), pack565(e1), runs == 4, best);
    }
    return next;
}

// Refits the ends to the texels' choices by least squares while that
// judges better.
void refit(const Vec* px, Bc1Block& best)
{
    const bool four = best.c0 > best.c1;
    for (int it = 0; it < 4; ++it) {
        Vec e0, e1;
        if (!fit_ends(px, best.idx, four ? four_weights : three_weights, e0, e1))
            return;
        const float before = best.error;
        consider(px, pack565(e0), pack565(e1), four, best);
        if (!(best.error < before))
            return;
    }
}

// Steps the ends' channels by one 5:6:5 unit, one end or both (together or
// apart), while that judges better.
void polish(const Vec* px, Bc1Block& best)
{
    const bool four              = best.c0 > best.c1;
    static const int moves[8][2] = { { -1, 0 },  { 1, 0 }, { 0, -1 }, { 0, 1 },
                                     { -1, -1 }, { 1, 1 }, { -1, 1 }, { 1, -1 } };
    for (int pass = 0; pass < 8; ++pass) {
        const float before = best.error;
        for (int ch = 0; ch < 3; ++ch)
            for (const auto& m : moves) {
                uint16_t c[2]   = { best.c0, best.c1 };
                const int shift = ch == 0 ? 11 : ch == 1 ? 5 : 0;
                const int max   = ch == 1 ? 63 : 31;
                bool inside     = true;
                for (int end = 0; end < 2; ++end) {
                    const int v = (c[end] >> shift & max) + m[end];
                    inside      = inside && v >= 0 && v <= max;
                    c[end]      = uint16_t((c[end] & ~(max << shift)) | (v & max) << shift);
                }
                if (inside)
                    consider(px, c[0], c[1], four, best);
            }
        if (!(best.error < before))
            break;
    }
}

} // namespace

void encode_bc1_block_best(const float rgb[48], bool three_colour, uint8_t out[8])
{
    // texkit's normal encoding first: constant blocks end there.
    uint8_t normal[8];
    encode_bc1_block(rgb, 4, normal);
    Vec px[16], mean { 0, 0, 0 };
    for (int i = 0; i < 16; ++i) {
        px[i] = { rgb[3 * i], rgb[3 * i + 1], rgb[3 * i + 2] };
        mean  = mean + (1.0f / 16.0f) * px[i];
    }
    Bc1Block best;
    const uint16_t n0 = uint16_t(normal[0] | normal[1] << 8),
                   n1 = uint16_t(normal[2] | normal[3] << 8);
    consider(px, n0, n1, true, best);
    if (n0 != n1) {
        // The principal axis, then cluster fits along it and along the ends
        // each fit finds.
        Vec start = unpack565(n0) - unpack565(n1);
        if (dot(start, start) <= 0)
            start = { 1, 1, 1 };
        const Vec axis = principal_axis(px, mean, start);
        for (int runs : { 4, 3 }) {
            if (runs == 3 && !three_colour)
                break;
            Vec a = axis;
            for (int it = 0; it < 2; ++it)
                a = cluster_fit(px, a, runs, best);
        }
        refit(px, best);
        polish(px, best);
    }
    out[0] = uint8_t(best.c0), out[1] = uint8_t(best.c0 >> 8);
    out[2] = uint8_t(best.c1), out[3] = uint8_t(best.c1 >> 8);
    uint32_t bits = 0;
    for (int i = 0; i < 16; ++i)
        bits |= uint32_t(best.idx[i]) << (2 * i);
    for (int k = 0; k < 4; ++k)
        out[4 + k] = uint8_t(bits >> (8 * k));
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
