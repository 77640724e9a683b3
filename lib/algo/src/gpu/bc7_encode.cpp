// BC7 encoding: modes 6 and 1, and at best effort all eight; see
// texkit/algo/gpu/bc_encode.h.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <vector>

#include "texkit/algo/gpu/bc_encode.h"

#include "bc7_tables.h"
#include "bc_line_fit.h"

namespace texkit {

using bc::fit_line;
using bc::get_bits;
using bc::nearest_on_line;
using bc::partition_estimate;
using bc::put_bits;
using bc::refit_ends;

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

// ---- Every mode, for --quality best ----------------------------------------
//
// A block as its fields (ends as stored, p-bits, indices), packed by the
// mode table the decoder reads (bc7::modes); one end fit for every line:
// a subset's colour (or RGBA) line, or modes 4 and 5's separate scalar.

struct Bc7Fields {
    int mode = 0, part = 0, rotation = 0, selector = 0;
    int q[6][4]     = {}; // ends as stored, without their p-bits
    int p[6]        = {}; // each end's p-bit (shared ones: both ends of a subset)
    uint8_t idx[16] = {}, idx2[16] = {};
};

int subset_of(const bc7::Mode& m, int part, int t)
{
    return m.subsets == 1   ? 0
           : m.subsets == 2 ? bc7::partitions2[part] >> t & 1
                            : int(bc7::partitions3[part] >> (2 * t) & 3);
}

int anchor_of(const bc7::Mode& m, int part, int subset)
{
    return subset == 0      ? 0
           : m.subsets == 2 ? bc7::anchors2[part]
           : subset == 1    ? bc7::anchors3a[part]
                            : bc7::anchors3b[part];
}

// Swaps ends where an anchor's index has its top bit set (the block
// stores it a bit short), then writes the fields in the mode's order.
void pack_bc7(Bc7Fields f, uint8_t out[16])
{
    const bc7::Mode& m = bc7::modes[f.mode];
    const int top      = 1 << (m.index_bits - 1),
              top2     = m.index2_bits ? 1 << (m.index2_bits - 1) : 0;
    if (m.index2_bits) { // modes 4 and 5: colour and alpha ends apart, anchor texel 0
        if (f.idx[0] & top) {
            for (int c = 0; c < 4; ++c)
                if ((c < 3) != bool(f.selector))
                    std::swap(f.q[0][c], f.q[1][c]);
            for (uint8_t& k : f.idx)
                k = uint8_t(2 * top - 1 - k);
        }
        if (f.idx2[0] & top2) {
            for (int c = 0; c < 4; ++c)
                if ((c == 3) != bool(f.selector))
                    std::swap(f.q[0][c], f.q[1][c]);
            for (uint8_t& k : f.idx2)
                k = uint8_t(2 * top2 - 1 - k);
        }
    } else {
        for (int s = 0; s < m.subsets; ++s) {
            if (!(f.idx[anchor_of(m, f.part, s)] & top))
                continue;
            std::swap(f.q[2 * s], f.q[2 * s + 1]);
            std::swap(f.p[2 * s], f.p[2 * s + 1]);
            for (int t = 0; t < 16; ++t)
                if (subset_of(m, f.part, t) == s)
                    f.idx[t] = uint8_t(2 * top - 1 - f.idx[t]);
        }
    }
    std::memset(out, 0, 16);
    int at = 0;
    put_bits(out, at, 1u << f.mode, f.mode + 1);
    put_bits(out, at, uint32_t(f.part), m.partition_bits);
    put_bits(out, at, uint32_t(f.rotation), m.rotation_bits);
    put_bits(out, at, uint32_t(f.selector), m.selector_bits);
    const int ends = 2 * m.subsets;
    for (int c = 0; c < 3; ++c)
        for (int i = 0; i < ends; ++i)
            put_bits(out, at, uint32_t(f.q[i][c]), m.colour_bits);
    for (int i = 0; m.alpha_bits && i < ends; ++i)
        put_bits(out, at, uint32_t(f.q[i][3]), m.alpha_bits);
    for (int i = 0; m.end_pbits && i < ends; ++i)
        put_bits(out, at, uint32_t(f.p[i]), 1);
    for (int s = 0; m.shared_pbits && s < m.subsets; ++s)
        put_bits(out, at, uint32_t(f.p[2 * s]), 1);
    auto anchor = [&](int t) {
        for (int s = 0; s < m.subsets; ++s)
            if (t == anchor_of(m, f.part, s))
                return true;
        return false;
    };
    for (int t = 0; t < 16; ++t)
        put_bits(out, at, f.idx[t], m.index_bits - (anchor(t) ? 1 : 0));
    for (int t = 0; m.index2_bits && t < 16; ++t)
        put_bits(out, at, f.idx2[t], m.index2_bits - (t == 0 ? 1 : 0));
}

// How a line's ends are stored: `bits` per channel, then a p-bit per end
// (pbits 2), one per pair (1) or none (0); `index_bits` per texel.
struct LineFormat {
    int bits, pbits, index_bits;
    bool opaque; // p-bits 1 only: the end's alpha stays 255
};

int decoded_end(int q, int p, const LineFormat& lf)
{
    int v = q, nb = lf.bits;
    if (lf.pbits)
        v = v << 1 | p, ++nb;
    v <<= 8 - nb;
    return v | v >> nb;
}

int quantised_end(float v, int p, const LineFormat& lf)
{
    const int nb = lf.bits + (lf.pbits ? 1 : 0), top = (1 << lf.bits) - 1;
    const float x = std::clamp(v, 0.0f, 255.0f) * float((1 << nb) - 1) / 255.0f;
    return std::clamp(int(std::lround(lf.pbits ? (x - p) / 2 : x)), 0, top);
}

template <int C, int N>
float assign_n(const float* px, const int* texels, int n, const int (&e)[2][C],
               const int* weights, uint8_t* idx)
{
    float pal[N][C];
    for (int k = 0; k < N; ++k)
        for (int c = 0; c < C; ++c)
            pal[k][c] = float(((64 - weights[k]) * e[0][c] + weights[k] * e[1][c] + 32) >> 6);
    return nearest_on_line(pal, px, 4, texels, n, idx);
}

template <int C>
float assign_line(const float* px, const int* texels, int n, const int (&q)[2][C],
                  const int (&p)[2], const LineFormat& lf, uint8_t* idx)
{
    int e[2][C];
    for (int end = 0; end < 2; ++end)
        for (int c = 0; c < C; ++c)
            e[end][c] = decoded_end(q[end][c], p[end], lf);
    switch (lf.index_bits) {
    case 2: return assign_n<C, 4>(px, texels, n, e, bc7::weights2, idx);
    case 3: return assign_n<C, 8>(px, texels, n, e, bc7::weights3, idx);
    default: return assign_n<C, 16>(px, texels, n, e, bc7::weights4, idx);
    }
}

// One line's ends: the principal axis, then for each p-bit choice the
// quantised ends and least-squares refits while they help. px: C
// channels, 4 floats a texel; fills q, p and the listed texels' indices;
// returns the error.
template <int C>
float fit_line_ends(const float* px, const int* texels, int n, const LineFormat& lf,
                    int refinements, int (&q)[2][C], int (&p)[2], uint8_t* idx)
{
    const int* weights = lf.index_bits == 2   ? bc7::weights2
                         : lf.index_bits == 3 ? bc7::weights3
                                              : bc7::weights4;
    float axis[C], line[2][C];
    std::fill_n(axis, C, 1.0f);
    fit_line(px, 4, texels, n, axis, 6, line);
    float best = 1e30f;
    uint8_t tmp[16];
    std::memset(q, 0, sizeof q);
    p[0] = p[1]       = 0;
    const int choices = lf.pbits == 2 ? 4 : lf.pbits == 1 ? 2 : 1;
    for (int pc = lf.opaque ? choices - 1 : 0; pc < choices; ++pc) {
        const int pp[2] = { lf.pbits == 2 ? pc >> 1 : pc & 1, pc & 1 };
        float ends[2][C];
        std::memcpy(ends, line, sizeof ends);
        for (int it = 0; it <= refinements; ++it) {
            int qq[2][C];
            for (int end = 0; end < 2; ++end)
                for (int c = 0; c < C; ++c)
                    qq[end][c] = quantised_end(ends[end][c], pp[end], lf);
            const float err   = assign_line(px, texels, n, qq, pp, lf, tmp);
            const bool better = err < best;
            if (better) {
                best = err, p[0] = pp[0], p[1] = pp[1];
                std::memcpy(q, qq, sizeof qq);
                for (int j = 0; j < n; ++j)
                    idx[texels[j]] = tmp[texels[j]];
            }
            if (!better || best == 0 || it == refinements
                || !refit_ends(px, 4, texels, n, weights, tmp, ends))
                break;
        }
    }
    return best;
}

// Moves each stored channel of the ends by one step while that lowers
// the line's error `best`; returns the error.
template <int C>
float polish_line_ends(const float* px, const int* texels, int n, const LineFormat& lf,
                       int refinements, int (&q)[2][C], const int (&p)[2], uint8_t* idx,
                       float best)
{
    uint8_t tmp[16];
    const int top = (1 << lf.bits) - 1;
    for (int pass = 0; pass < (refinements + 3) / 4 && best > 0; ++pass) {
        bool better = false;
        for (int end = 0; end < 2; ++end)
            for (int c = 0; c < C; ++c)
                for (int step : { -1, 1 }) {
                    int qq[2][C];
                    std::memcpy(qq, q, sizeof qq);
                    qq[end][c] += step;
                    if (qq[end][c] < 0 || qq[end][c] > top)
                        continue;
                    const float err = assign_line(px, texels, n, qq, p, lf, tmp);
                    if (err < best) {
                        best = err, better = true;
                        std::memcpy(q, qq, sizeof qq);
                        for (int j = 0; j < n; ++j)
                            idx[texels[j]] = tmp[texels[j]];
                    }
                }
        if (!better)
            break;
    }
    return best;
}

// Each texel's channels and their products (the covariance's upper
// triangle), summed per subset for a partition's estimate.
template <int C> struct TexelMoments {
    static constexpr int K = C + C * (C + 1) / 2;
    float v[16][K], total[K] = {};
    explicit TexelMoments(const float* px)
    {
        for (int t = 0; t < 16; ++t) {
            int k = 0;
            for (int a = 0; a < C; ++a)
                v[t][k++] = px[4 * t + a];
            for (int a = 0; a < C; ++a)
                for (int b = a; b < C; ++b)
                    v[t][k++] = px[4 * t + a] * px[4 * t + b];
            for (int j = 0; j < K; ++j)
                total[j] += v[t][j];
        }
    }
};

// What is left off one subset's principal line: its covariance's trace
// less its largest eigenvalue (power iteration), from the subset's sums.
template <int C> float off_line(const float* m, int n)
{
    if (n < 2)
        return 0;
    float cov[C][C], trace = 0;
    int k = C;
    for (int a = 0; a < C; ++a)
        for (int b = a; b < C; ++b, ++k)
            cov[a][b] = cov[b][a] = m[k] - m[a] * m[b] / float(n);
    for (int a = 0; a < C; ++a)
        trace += cov[a][a];
    // Three power steps from (1, ..., 1), rescaled once (no roots), then
    // the Rayleigh quotient of the fourth.
    float v[C];
    std::fill_n(v, C, 1.0f);
    for (int it = 0;; ++it) {
        float w[C] = {}, top = 0;
        for (int a = 0; a < C; ++a) {
            for (int b = 0; b < C; ++b)
                w[a] += cov[a][b] * v[b];
            top = std::max(top, std::abs(w[a]));
        }
        if (top <= 0)
            return trace;
        if (it == 3) {
            float vw = 0, vv = 0;
            for (int a = 0; a < C; ++a)
                vw += v[a] * w[a], vv += v[a] * v[a];
            return trace - vw / vv;
        }
        for (int a = 0; a < C; ++a)
            v[a] = it == 1 ? w[a] / top : w[a];
    }
}

// Every partition of `subsets` (2 or 3) subsets with an estimate of
// its error as bc::partition_estimate makes it: what is left off each
// subset's principal line, C channels. Subset 0's sums are the block's
// less the others'.
template <int C>
void estimate_partitions(const TexelMoments<C>& tm, int subsets,
                         std::pair<float, int> (&out)[64])
{
    constexpr int K    = TexelMoments<C>::K;
    const bc7::Mode& m = bc7::modes[subsets == 2 ? 1 : 2];
    for (int part = 0; part < 64; ++part) {
        float sum[3][K] = {};
        int n[3]        = { 16, 0, 0 };
        for (int t = 0; t < 16; ++t) {
            const int s = subset_of(m, part, t);
            if (s == 0)
                continue;
            ++n[s], --n[0];
            for (int j = 0; j < K; ++j)
                sum[s][j] += tm.v[t][j];
        }
        for (int j = 0; j < K; ++j)
            sum[0][j] = tm.total[j] - sum[1][j] - sum[2][j];
        float e = 0;
        for (int s = 0; s < subsets; ++s)
            e += off_line<C>(sum[s], n[s]);
        out[part] = { e, part };
    }
}

// A subset's texels, in order.
int subset_texels(const bc7::Mode& m, int part, int s, int* texels)
{
    int n = 0;
    for (int t = 0; t < 16; ++t)
        if (subset_of(m, part, t) == s)
            texels[n++] = t;
    return n;
}

// Modes 0, 1, 2, 3 (RGB) and 7 (RGBA): each partition among the `tries`
// with the lowest estimates, each subset's line fitted; the two closest
// then have their ends polished. Returns the error, `bound` if none is
// below it.
template <int C>
float encode_partitioned(const float rgba[64], const std::pair<float, int> (&estimates)[64],
                         int mode, int refinements, int tries, bool opaque, float bound,
                         Bc7Fields& out)
{
    const bc7::Mode& m = bc7::modes[mode];
    const int parts    = 1 << m.partition_bits;
    std::pair<float, int> est[64]; // the mode's first `parts`, best `tries` first
    std::copy_n(estimates, parts, est);
    const int count = std::min(tries, parts);
    std::partial_sort(est, est + count, est + parts);
    const LineFormat lf { m.colour_bits,
                          m.end_pbits      ? 2
                          : m.shared_pbits ? 1
                                           : 0,
                          m.index_bits, opaque && m.alpha_bits > 0 };
    // Each partition's fit, stopped once a quarter past the best so far;
    // the closest `polished` then have their ends polished.
    struct Fit {
        float err, sub[3];
        Bc7Fields f;
    };
    Fit fits[64];
    int fitted  = 0;
    float limit = bound * 1.25f;
    for (int t = 0; t < count; ++t) {
        Fit& fit   = fits[fitted];
        fit.f      = Bc7Fields {};
        fit.f.mode = mode, fit.f.part = est[t].second;
        fit.err = 0;
        for (int s = 0; s < m.subsets && fit.err < limit; ++s) {
            int texels[16], q[2][C], p[2];
            const int n = subset_texels(m, fit.f.part, s, texels);
            fit.sub[s]  = fit_line_ends<C>(rgba, texels, n, lf, refinements, q, p, fit.f.idx);
            fit.err += fit.sub[s];
            for (int end = 0; end < 2; ++end) {
                for (int c = 0; c < C; ++c)
                    fit.f.q[2 * s + end][c] = q[end][c];
                if (C == 3 && m.alpha_bits) // opaque: alpha at its top, p-bits 1
                    fit.f.q[2 * s + end][3] = (1 << m.alpha_bits) - 1;
                fit.f.p[2 * s + end] = p[end];
            }
        }
        if (fit.err < limit)
            limit = std::min(limit, fit.err * 1.25f), ++fitted;
    }
    std::stable_sort(fits, fits + fitted,
                     [](const Fit& x, const Fit& y) { return x.err < y.err; });
    float best = bound;
    for (int k = 0; k < std::min(fitted, 2); ++k) {
        Fit& fit  = fits[k];
        float err = 0;
        for (int s = 0; s < m.subsets; ++s) {
            int texels[16], q[2][C];
            const int n    = subset_texels(m, fit.f.part, s, texels);
            const int p[2] = { fit.f.p[2 * s], fit.f.p[2 * s + 1] };
            for (int end = 0; end < 2; ++end)
                for (int c = 0; c < C; ++c)
                    q[end][c] = fit.f.q[2 * s + end][c];
            err += polish_line_ends<C>(rgba, texels, n, lf, refinements, q, p, fit.f.idx,
                                       fit.sub[s]);
            for (int end = 0; end < 2; ++end)
                for (int c = 0; c < C; ++c)
                    fit.f.q[2 * s + end][c] = q[end][c];
        }
        if (err < best)
            best = err, out = fit.f;
    }
    return best;
}

// Modes 4 and 5: the colour line and a scalar line apart, each with its
// own indices; `rotation` swaps one colour channel into the scalar's
// place (1 red, 2 green, 3 blue), mode 4's `selector` gives the colour the
// 3-bit indices. `polish`: also move the ends by single steps.
float encode_separate(const float rgba[64], int mode, int rotation, int selector,
                      int refinements, bool polish, Bc7Fields& out)
{
    const bc7::Mode& m = bc7::modes[mode];
    float px[64];
    std::memcpy(px, rgba, sizeof px);
    if (rotation)
        for (int t = 0; t < 16; ++t)
            std::swap(px[4 * t + 3], px[4 * t + rotation - 1]);
    static constexpr int all[16] = { 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15 };
    const LineFormat colour { m.colour_bits, 0, selector ? m.index2_bits : m.index_bits,
                              false };
    const LineFormat scalar { m.alpha_bits, 0, selector ? m.index_bits : m.index2_bits, false };
    Bc7Fields f;
    f.mode = mode, f.rotation = rotation, f.selector = selector;
    int qc[2][3], qa[2][1], p[2];
    uint8_t ic[16], ia[16];
    float ec = fit_line_ends<3>(px, all, 16, colour, refinements, qc, p, ic);
    float ea = fit_line_ends<1>(px + 3, all, 16, scalar, refinements, qa, p, ia);
    if (polish) {
        ec = polish_line_ends<3>(px, all, 16, colour, refinements, qc, p, ic, ec);
        ea = polish_line_ends<1>(px + 3, all, 16, scalar, refinements, qa, p, ia, ea);
    }
    for (int end = 0; end < 2; ++end) {
        for (int c = 0; c < 3; ++c)
            f.q[end][c] = qc[end][c];
        f.q[end][3] = qa[end][0];
    }
    std::memcpy(selector ? f.idx2 : f.idx, ic, 16);
    std::memcpy(selector ? f.idx : f.idx2, ia, 16);
    out = f;
    return ec + ea;
}

// Squared error of a packed block as the decoder reads it (RGB, or RGBA
// when the block has alpha).
float decoded_error(const float rgba[64], const uint8_t block[16], bool opaque)
{
    uint8_t dec[64];
    decode_bc7_block(block, dec);
    float err = 0;
    for (int i = 0; i < 64; ++i)
        if (!opaque || i % 4 != 3) {
            const float d = rgba[i] - dec[i];
            err += d * d;
        }
    return err;
}

// Packs f and keeps it in `out` where it decodes closer than `err`.
void keep_if_closer(const float rgba[64], const Bc7Fields& f, bool opaque, uint8_t out[16],
                    float& err)
{
    uint8_t block[16];
    pack_bc7(f, block);
    const float e = decoded_error(rgba, block, opaque);
    if (e < err)
        err = e, std::memcpy(out, block, 16);
}

// --quality best: every mode that can serve the block, the closest kept
// (six partitions a partitioned mode, every rotation, mode 4's index
// selection; for alpha the closest of modes 4 and 5's unpolished fits
// polished).
void encode_bc7_best(const float rgba[64], int refinements, bool opaque,
                     const std::pair<float, int> (&rgba_two)[64], uint8_t out[16], float err)
{
    auto consider = [&](const Bc7Fields& f) { keep_if_closer(rgba, f, opaque, out, err); };
    Bc7Fields f;
    if (opaque) {
        const TexelMoments<3> tm3(rgba);
        std::pair<float, int> two[64], three[64];
        estimate_partitions(tm3, 2, two);
        estimate_partitions(tm3, 3, three);
        for (int mode : { 3, 0, 2 })
            if (encode_partitioned<3>(rgba, mode == 3 ? two : three, mode, refinements, 6, true,
                                      err, f)
                < err)
                consider(f);
        for (int rotation = 1; rotation <= 3; ++rotation)
            if (encode_separate(rgba, 5, rotation, 0, refinements, true, f) < err)
                consider(f);
    } else {
        if (encode_partitioned<4>(rgba, rgba_two, 7, refinements, 6, false, err, f) < err)
            consider(f);
        int best_mode = -1, best_rotation = 0, best_selector = 0;
        float best_sep = err;
        for (int mode : { 5, 4 })
            for (int rotation = 0; rotation <= 3; ++rotation)
                for (int selector = 0; selector <= (mode == 4); ++selector) {
                    const float e =
                        encode_separate(rgba, mode, rotation, selector, refinements, false, f);
                    if (e < best_sep)
                        best_sep = e, best_mode = mode, best_rotation = rotation,
                        best_selector = selector;
                }
        if (best_mode > 0) {
            encode_separate(rgba, best_mode, best_rotation, best_selector, refinements, true,
                            f);
            consider(f);
        }
    }
}

// Normal effort for a block with alpha that mode 6's one RGBA line does
// not fit: mode 5 (colour and alpha lines apart) and mode 7 (two RGBA
// subsets) on its two closest partitions; returns the block's error.
float encode_bc7_alpha(const float rgba[64], int refinements,
                       const std::pair<float, int> (&rgba_two)[64], uint8_t out[16], float err)
{
    auto consider = [&](const Bc7Fields& f) { keep_if_closer(rgba, f, false, out, err); };
    Bc7Fields f;
    if (encode_separate(rgba, 5, 0, 0, refinements, true, f) < err)
        consider(f);
    if (encode_partitioned<4>(rgba, rgba_two, 7, refinements, 2, false, err, f) < err)
        consider(f);
    return err;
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
    if (opaque && err > 16 * 2.0f) {
        uint8_t two[16];
        const float e1 = encode_bc7_mode1(rgba, refinements, refinements >= 4 ? 4 : 1, two);
        if (e1 < err)
            err = e1, std::memcpy(out, two, 16);
    }
    // With alpha, where mode 6's one RGBA line leaves as much; both passes
    // rank mode 7's partitions by the same estimates, made once.
    const bool alpha_pass = !opaque && refinements >= 4 && err > 16 * 2.0f;
    const bool best_pass  = refinements >= 8 && err > 0;
    std::pair<float, int> rgba_two[64];
    if (!opaque && (alpha_pass || best_pass))
        estimate_partitions(TexelMoments<4>(rgba), 2, rgba_two);
    if (alpha_pass)
        err = encode_bc7_alpha(rgba, refinements, rgba_two, out, err);
    if (refinements >= 8 && err > 0)
        encode_bc7_best(rgba, refinements, opaque, rgba_two, out, err);
}

} // namespace texkit
