// texkit's UASTC encoder: every mode that can hold a block fitted (principal
// lines, ends quantised to the mode's ASTC range, refits and steps of the
// ends), the closest kept; the format itself is uastc_format.cpp's.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#include "texkit/algo/gpu/uastc.h"

#include "uastc_format.h"

namespace texkit {

namespace {

using namespace uastc;

// One line of a block: the texels of one subset, the channels of one plane
// (in the mode's channel order: R G B A, or L A), fitted with ends of the
// mode's range and weights of its bits.
struct Group {
    int texels[16];
    int count = 0;
    int chans[4];
    int nchans = 0;
};

// The block's texels in the mode's channels and each channel's weight in
// the error (L counts for R, G and B).
struct Texels {
    float v[16][4];
    float cw[4];
    // The principal lines already fitted (several modes share a subset
    // and channels): key texel mask | channel mask << 16, the line's ends.
    mutable uint32_t line_key[8];
    mutable float line_ends[8][2][4];
    mutable int lines = 0;
};

// The largest eigenvalue of a symmetric C x C matrix (power iteration
// from the column of its largest diagonal entry, then the Rayleigh
// quotient), and its vector in `axis`.
float largest_eigen(const float (&cov)[4][4], int C, float (&axis)[4])
{
    int widest = 0;
    for (int c = 1; c < C; ++c)
        if (cov[c][c] > cov[widest][widest])
            widest = c;
    for (int c = 0; c < C; ++c)
        axis[c] = cov[widest][c];
    for (int it = 0; it < 4; ++it) {
        float n[4] = {}, mx = 0;
        for (int a = 0; a < C; ++a) {
            for (int b = 0; b < C; ++b)
                n[a] += cov[a][b] * axis[b];
            mx = std::max(mx, std::abs(n[a]));
        }
        if (mx <= 0)
            return 0;
        for (int c = 0; c < C; ++c)
            axis[c] = n[c] / mx;
    }
    float num = 0, den = 0;
    for (int a = 0; a < C; ++a) {
        float row = 0;
        for (int b = 0; b < C; ++b)
            row += cov[a][b] * axis[b];
        num += axis[a] * row, den += axis[a] * axis[a];
    }
    return den > 0 ? num / den : 0;
}

// Least squares for a group's ends given its texels' weights (idx in the
// group's order); false when the weights cannot tell the ends apart.
bool least_squares_ends(const Texels& tx, const Group& g, const int* w64, const uint8_t* idx,
                        float (&fends)[2][4])
{
    float aa = 0, ab = 0, bb = 0, av[4] = {}, bv[4] = {};
    for (int j = 0; j < g.count; ++j) {
        const float b = float(w64[idx[j]]) / 64.0f, a = 1 - b;
        aa += a * a, ab += a * b, bb += b * b;
        for (int c = 0; c < g.nchans; ++c) {
            const float p = tx.v[g.texels[j]][g.chans[c]];
            av[c] += a * p, bv[c] += b * p;
        }
    }
    const float det = aa * bb - ab * ab;
    if (std::abs(det) < 1e-6f)
        return false;
    for (int c = 0; c < g.nchans; ++c) {
        fends[0][c] = (bb * av[c] - ab * bv[c]) / det;
        fends[1][c] = (aa * bv[c] - ab * av[c]) / det;
    }
    return true;
}

// Each channel's ends (encoded, in q) stepped through the range's values
// within `reach` of them, by their exact error for the weights idx; the
// channels' errors are apart for fixed weights. Returns the group's error.
float step_ends_exactly(const Texels& tx, const Group& g, const Mode& m, const uint8_t* idx,
                        int reach, uint8_t (&q)[4][2])
{
    const Tables& t   = tables();
    const int* w64    = t.weight64[m.weight_bits];
    const uint8_t* uq = t.unquant[m.range];
    const int lv      = t.levels[m.range];
    float total       = 0;
    for (int c = 0; c < g.nchans; ++c) {
        auto exact = [&](int e0, int e1) {
            float sum = 0;
            for (int j = 0; j < g.count; ++j) {
                const float x = float(interpolate(uq[e0], uq[e1], w64[idx[j]], false))
                                - tx.v[g.texels[j]][g.chans[c]];
                sum += x * x;
            }
            return sum * tx.cw[g.chans[c]];
        };
        const int r0 = t.rank[m.range][q[c][0]], r1 = t.rank[m.range][q[c][1]];
        float cbest = exact(q[c][0], q[c][1]);
        for (int k0 = std::max(0, r0 - reach); k0 <= std::min(lv - 1, r0 + reach); ++k0)
            for (int k1 = std::max(0, r1 - reach); k1 <= std::min(lv - 1, r1 + reach); ++k1) {
                const int e0 = t.sorted[m.range][k0], e1 = t.sorted[m.range][k1];
                const float e = exact(e0, e1);
                if (e < cbest)
                    cbest = e, q[c][0] = uint8_t(e0), q[c][1] = uint8_t(e1);
            }
        total += cbest;
    }
    return total;
}

// Fits one group: ends (encoded, per listed channel) and weights (per
// texel, in `w`), returning its squared error as decoded.
float fit_group(const Texels& tx, const Group& g, const Mode& m, int rounds, int window,
                int polish, uint8_t ends[4][2], uint8_t* w, int stride)
{
    const Tables& t   = tables();
    const int levels  = 1 << m.weight_bits;
    const int* w64    = t.weight64[m.weight_bits];
    const uint8_t* uq = t.unquant[m.range];
    const int nc      = g.nchans;
    uint32_t key      = 0;
    for (int j = 0; j < g.count; ++j)
        key |= 1u << g.texels[j];
    for (int c = 0; c < nc; ++c)
        key |= 1u << (16 + g.chans[c]);
    float fends[2][4];
    int cached = 0;
    while (cached < tx.lines && tx.line_key[cached] != key)
        ++cached;
    if (cached < tx.lines) {
        std::memcpy(fends, tx.line_ends[cached], sizeof fends);
    } else {
        float mean[4] = {}, cov[4][4] = {};
        for (int j = 0; j < g.count; ++j)
            for (int c = 0; c < nc; ++c)
                mean[c] += tx.v[g.texels[j]][g.chans[c]] / float(g.count);
        for (int j = 0; j < g.count; ++j) {
            const float* p = tx.v[g.texels[j]];
            for (int a = 0; a < nc; ++a)
                for (int b = 0; b < nc; ++b)
                    cov[a][b] += (p[g.chans[a]] - mean[a]) * (p[g.chans[b]] - mean[b]);
        }
        float axis[4] = { 1, 1, 1, 1 };
        largest_eigen(cov, nc, axis);
        float l2 = 0;
        for (int c = 0; c < nc; ++c)
            l2 += axis[c] * axis[c];
        float tmin = 0, tmax = 0;
        if (l2 > 0)
            for (int j = 0; j < g.count; ++j) {
                float d = 0;
                for (int c = 0; c < nc; ++c)
                    d += (tx.v[g.texels[j]][g.chans[c]] - mean[c]) * axis[c];
                tmin = std::min(tmin, d / l2), tmax = std::max(tmax, d / l2);
            }
        for (int c = 0; c < nc; ++c) {
            fends[0][c] = mean[c] + tmin * axis[c];
            fends[1][c] = mean[c] + tmax * axis[c];
        }
        if (tx.lines < 8) {
            tx.line_key[tx.lines] = key;
            std::memcpy(tx.line_ends[tx.lines++], fends, sizeof fends);
        }
    }

    uint8_t q[4][2], idx[16];
    float best = std::numeric_limits<float>::max();
    // The weights for ends q: each texel's nearest of the palette.
    auto assign = [&](const uint8_t(&e)[4][2], uint8_t* out_idx) {
        int pal[32][4];
        float dir[4], dd = 0;
        for (int c = 0; c < nc; ++c) {
            for (int l = 0; l < levels; ++l)
                pal[l][c] = interpolate(uq[e[c][0]], uq[e[c][1]], w64[l], false);
            dir[c] = float(pal[levels - 1][c] - pal[0][c]) * tx.cw[g.chans[c]];
            dd += dir[c] * float(pal[levels - 1][c] - pal[0][c]);
        }
        // The palette lies on a line (rounded): the texel's projection
        // gives the nearest entry, give or take one.
        const float scale = dd > 0 ? float(levels - 1) / dd : 0.0f;
        float total       = 0;
        for (int j = 0; j < g.count; ++j) {
            const float* p = tx.v[g.texels[j]];
            float proj     = 0;
            for (int c = 0; c < nc; ++c)
                proj += (p[g.chans[c]] - float(pal[0][c])) * dir[c];
            const int k = std::clamp(int(proj * scale + 0.5f), 0, levels - 1);
            float tb    = std::numeric_limits<float>::max();
            int bl      = k;
            for (int l = std::max(0, k - 1); l <= std::min(levels - 1, k + 1); ++l) {
                float d = 0;
                for (int c = 0; c < nc; ++c) {
                    const float x = float(pal[l][c]) - p[g.chans[c]];
                    d += tx.cw[g.chans[c]] * x * x;
                }
                if (d < tb)
                    tb = d, bl = l;
            }
            out_idx[j] = uint8_t(bl);
            total += tb;
        }
        return total;
    };
    uint8_t best_q[4][2] = {}, best_idx[16] = {};
    for (int round = 0; round < rounds; ++round) {
        for (int c = 0; c < nc; ++c)
            for (int k = 0; k < 2; ++k)
                q[c][k] = t.nearest[m.range][std::clamp(int(std::lround(fends[k][c])), 0, 255)];
        assign(q, idx);
        // With the weights fixed the channels are apart: each channel's
        // ends stepped through the range's values nearby, judged by the
        // error's quadratic form in the two ends (the interpolation
        // without its rounding; the weights are refitted exactly after).
        float saa = 0, sab = 0, sbb = 0;
        for (int j = 0; j < g.count; ++j) {
            const float b = float(w64[idx[j]]) / 64.0f, a = 1 - b;
            saa += a * a, sab += a * b, sbb += b * b;
        }
        for (int c = 0; c < nc; ++c) {
            float sap = 0, sbp = 0;
            for (int j = 0; j < g.count; ++j) {
                // The decoder's value is about the line's * 257/256 less a
                // half (ASTC widens the ends to 16 bits and truncates).
                const float b = float(w64[idx[j]]) / 64.0f;
                const float p = (tx.v[g.texels[j]][g.chans[c]] + 0.5f) * (256.0f / 257.0f);
                sap += (1 - b) * p, sbp += b * p;
            }
            auto quad = [&](int e0, int e1) {
                const float l = uq[e0], h = uq[e1];
                return l * l * saa + 2 * l * h * sab + h * h * sbb - 2 * l * sap - 2 * h * sbp;
            };
            const int r0 = t.rank[m.range][q[c][0]], r1 = t.rank[m.range][q[c][1]];
            const int lv = t.levels[m.range];
            float cbest  = quad(q[c][0], q[c][1]);
            int b0 = q[c][0], b1 = q[c][1];
            for (int k0 = std::max(0, r0 - window); k0 <= std::min(lv - 1, r0 + window); ++k0)
                for (int k1 = std::max(0, r1 - window); k1 <= std::min(lv - 1, r1 + window);
                     ++k1) {
                    const int e0 = t.sorted[m.range][k0], e1 = t.sorted[m.range][k1];
                    const float e = quad(e0, e1);
                    if (e < cbest)
                        cbest = e, b0 = e0, b1 = e1;
                }
            q[c][0] = uint8_t(b0), q[c][1] = uint8_t(b1);
        }
        const float err = assign(q, idx);
        if (err < best) {
            best = err;
            std::memcpy(best_q, q, sizeof q);
            std::memcpy(best_idx, idx, sizeof idx);
        }
        if (round + 1 == rounds || best == 0)
            break;
        if (!least_squares_ends(tx, g, w64, idx, fends))
            break;
    }
    // Polish: each channel's ends stepped (by `polish` of the range's
    // values) by their exact error for the weights as they are, then the
    // weights again, while it gains (twice at most).
    for (int pass = 0; polish > 0 && pass < 2 && best > 0; ++pass) {
        std::memcpy(q, best_q, sizeof q);
        step_ends_exactly(tx, g, m, best_idx, polish, q);
        const float err = assign(q, idx);
        if (!(err < best))
            break;
        best = err;
        std::memcpy(best_q, q, sizeof q);
        std::memcpy(best_idx, idx, sizeof idx);
    }
    // The anchor (the group's first texel) stores its weight a bit short:
    // when it is in the upper half, the ends swap and the weights mirror
    // (ASTC's weights are symmetric, so the texels stay as they are).
    if (best_idx[0] >= levels / 2) {
        for (int c = 0; c < nc; ++c)
            std::swap(best_q[c][0], best_q[c][1]);
        for (int j = 0; j < g.count; ++j)
            best_idx[j] = uint8_t(levels - 1 - best_idx[j]);
    }
    std::memcpy(ends, best_q, sizeof best_q);
    for (int j = 0; j < g.count; ++j)
        w[g.texels[j] * stride] = best_idx[j];
    return best;
}

struct Analysis {
    bool opaque, grey, solid;
};

Analysis analyse(const uint8_t rgba[64])
{
    Analysis a { true, true, true };
    for (int i = 0; i < 16; ++i) {
        const uint8_t* p = rgba + 4 * i;
        a.opaque &= p[3] == 255;
        a.grey &= p[0] == p[1] && p[1] == p[2];
        a.solid &= std::memcmp(p, rgba, 4) == 0;
    }
    return a;
}

void texels_for(const uint8_t rgba[64], const Mode& m, Texels& tx)
{
    for (int i = 0; i < 16; ++i)
        for (int c = 0; c < 4; ++c) {
            const int src = m.comps == 2 ? (c == 1 ? 3 : 0) : c;
            tx.v[i][c]    = rgba[4 * i + src];
        }
    if (m.comps == 2)
        tx.cw[0] = 3, tx.cw[1] = 1, tx.cw[2] = tx.cw[3] = 0;
    else
        tx.cw[0] = tx.cw[1] = tx.cw[2] = tx.cw[3] = 1;
}

// Fits the block in mode `mode` on `partition` with second plane `ccs`
// (a channel of the mode's order; ignored for one plane); returns the
// squared error.
// The groups of a block in its mode: each subset's texels, each plane's
// channels (the second plane's: b.ccs; LA's is A). Calls fit(g, s, plane).
template <typename Fit> float for_each_group(const Block& b, Fit fit)
{
    const Mode& m          = modes[b.mode];
    int count              = 0;
    const Partition* parts = mode_partitions(b.mode, count);
    const int plane_chan   = m.comps == 2 ? 1 : b.ccs;
    float total            = 0;
    for (int s = 0; s < m.subsets; ++s)
        for (int plane = 0; plane < m.planes; ++plane) {
            Group g;
            for (int i = 0; i < 16; ++i)
                if (!parts || parts[b.partition].subset[i] == s)
                    g.texels[g.count++] = i;
            for (int c = 0; c < m.comps; ++c)
                if (m.planes == 1 || (c == plane_chan) == (plane == 1))
                    g.chans[g.nchans++] = c;
            total += fit(g, s, plane);
        }
    return total;
}

// Stores a group's ends (per listed channel) in the block.
void put_ends(Block& b, const Group& g, int s, const uint8_t (&ends)[4][2])
{
    const int comps = modes[b.mode].comps;
    for (int k = 0; k < g.nchans; ++k) {
        b.ends[(s * comps + g.chans[k]) * 2]     = ends[k][0];
        b.ends[(s * comps + g.chans[k]) * 2 + 1] = ends[k][1];
    }
}

float fit_mode(const Texels& tx, int mode, int partition, int ccs, int rounds, int window,
               int polish, Block& b)
{
    const Mode& m = modes[mode];
    b.mode        = mode;
    b.partition   = partition;
    b.ccs         = m.comps == 2 && m.planes == 2 ? 3 : ccs;
    return for_each_group(b, [&](const Group& g, int s, int plane) {
        uint8_t ends[4][2];
        const float e =
            fit_group(tx, g, m, rounds, window, polish, ends, b.weights + plane, m.planes);
        put_ends(b, g, s, ends);
        return e;
    });
}

// The squared error of a block's texels (RGBA, or RGB for opaque
// blocks) against the source.
float block_error(const Block& b, const uint8_t rgba[64])
{
    uint8_t d[64];
    decode(b, false, d);
    float e = 0;
    for (int k = 0; k < 64; ++k) {
        const float x = float(d[k]) - float(rgba[k]);
        e += x * x;
    }
    return e;
}

// The squared error of the block's UASTC texels plus `bc7` times that of
// the texels its BC7 transcode gives.
float combined_error(const Block& b, const uint8_t rgba[64], float bc7)
{
    uint8_t u[64], v[64];
    decode(b, false, u);
    decode_as_bc7(b, v);
    float eu = 0, ev = 0;
    for (int k = 0; k < 64; ++k) {
        const float x = float(u[k]) - float(rgba[k]), y = float(v[k]) - float(rgba[k]);
        eu += x * x;
        ev += y * y;
    }
    return eu + bc7 * ev;
}

// The anchor rule (each group's first texel stores its weight a bit
// short, so in the lower half): a group whose anchor is in the upper half
// has its ends swapped and its weights mirrored, which changes no texel
// of the block nor of its BC7 transcode (both weight tables and the p-bit
// choice are symmetric).
void keep_anchors_low(Block& b)
{
    const Mode& m    = modes[b.mode];
    const int levels = 1 << m.weight_bits;
    for_each_group(b, [&](const Group& g, int s, int plane) {
        uint8_t* w = b.weights + plane;
        if (w[g.texels[0] * m.planes] < levels / 2)
            return 0.0f;
        for (int j = 0; j < g.count; ++j)
            w[g.texels[j] * m.planes] = uint8_t(levels - 1 - w[g.texels[j] * m.planes]);
        for (int k = 0; k < g.nchans; ++k)
            std::swap(b.ends[(s * m.comps + g.chans[k]) * 2],
                      b.ends[(s * m.comps + g.chans[k]) * 2 + 1]);
        return 0.0f;
    });
}

// The block made good for its BC7 transcode too, as Basis Universal's
// encoder weighs it (at half the UASTC error): each end stepped to its
// range's neighbouring values, then each texel's weights chosen again, by
// the UASTC error plus `bc7` times the BC7 transcode's; up to `passes`
// times while that changes the block (a second pass at normal gains 0.03
// dB on the forest photo for 15% more time).
// The BC7 transcode keeps the UASTC weights and requantises the ends to
// BC7's bits and p-bits, so ends whose channels round alike there cost
// nothing in either. An end moves one subset's texels only: each trial
// counts that subset's error.
void polish_for_bc7(Block& b, const uint8_t rgba[64], float bc7, int passes)
{
    if (b.mode == solid_mode)
        return;
    const Mode& m       = modes[b.mode];
    const Tables& t     = tables();
    const int levels    = 1 << m.weight_bits;
    const int values    = t.levels[m.range];
    int count           = 0;
    const Partition* ps = mode_partitions(b.mode, count);
    int subset[16], wu[32], wb[32];
    for (int i = 0; i < 16; ++i)
        subset[i] = ps ? ps[b.partition].subset[i] : 0;
    for (int v = 0; v < levels; ++v)
        wu[v] = t.weight64[m.weight_bits][v], wb[v] = bc7_weight(b.mode, v);
    const int channels = m.comps == 3 ? 3 : 4; // RGBA's that count
    int end_of[4], plane_of[4];
    for (int c = 0; c < 4; ++c) {
        end_of[c]   = m.comps == 2 ? (c == 3) : c;
        plane_of[c] = m.planes == 2 && c == (m.comps == 2 ? 3 : b.ccs) ? 1 : 0;
    }
    // Channel c of subset s: each weight's texel value in UASTC and in the
    // BC7 transcode (ends lo, hi), and the error of both kinds.
    auto palettes = [&](const Block& x, int s, int c, int lo, int hi, int(&u)[32],
                        int(&y)[32]) {
        const uint8_t* q = &x.ends[(s * m.comps + end_of[c]) * 2];
        const int ul = t.unquant[m.range][q[0]], uh = t.unquant[m.range][q[1]];
        for (int v = 0; v < levels; ++v) {
            u[v] = interpolate(ul, uh, wu[v], false);
            y[v] = ((64 - wb[v]) * lo + wb[v] * hi + 32) >> 6;
        }
    };
    auto channel_error = [&](const Block& x, int s, int c, int lo, int hi) {
        int u[32], y[32];
        palettes(x, s, c, lo, hi, u, y);
        float e = 0;
        for (int i = 0; i < 16; ++i)
            if (subset[i] == s) {
                const int v   = x.weights[i * m.planes + plane_of[c]];
                const float d = float(u[v] - rgba[4 * i + c]),
                            f = float(y[v] - rgba[4 * i + c]);
                e += d * d + bc7 * f * f;
            }
        return e;
    };
    int lo[3][4], hi[3][4];
    float err[3][4] = {};
    auto refresh    = [&]() {
        float total = 0;
        for (int s = 0; s < m.subsets; ++s) {
            bc7_ends(b, s, lo[s], hi[s]);
            for (int c = 0; c < channels; ++c)
                total += err[s][c] = channel_error(b, s, c, lo[s][c], hi[s][c]);
        }
        return total;
    };
    for (int pass = 0; pass < passes; ++pass) {
        const Block before = b;
        float best         = refresh();
        // Each end stepped: its channel's error changes, and every channel
        // whose BC7 end moves with it (a p-bit is shared by an end's channels).
        for (int e = 0; e < m.subsets * m.comps * 2 && best > 0; ++e)
            for (int step = -1; step <= 1; step += 2) {
                const int r = t.rank[m.range][b.ends[e]] + step;
                if (r < 0 || r >= values)
                    continue;
                const int s = e / (m.comps * 2), k = e / 2 % m.comps;
                Block trial   = b;
                trial.ends[e] = t.sorted[m.range][r];
                int nl[4], nh[4];
                bc7_ends(trial, s, nl, nh);
                float ne[4], delta = 0;
                for (int c = 0; c < channels; ++c) {
                    ne[c] = err[s][c];
                    if (end_of[c] == k || nl[c] != lo[s][c] || nh[c] != hi[s][c]) {
                        ne[c] = channel_error(trial, s, c, nl[c], nh[c]);
                        delta += ne[c] - err[s][c];
                    }
                }
                if (delta < 0) {
                    b = trial;
                    best += delta;
                    std::copy(nl, nl + 4, lo[s]);
                    std::copy(nh, nh + 4, hi[s]);
                    std::copy(ne, ne + channels, err[s]);
                }
            }
        // Each texel's weight per plane, by both errors of its plane's channels.
        int u[3][4][32], y[3][4][32];
        for (int s = 0; s < m.subsets; ++s)
            for (int c = 0; c < channels; ++c)
                palettes(b, s, c, lo[s][c], hi[s][c], u[s][c], y[s][c]);
        for (int i = 0; i < 16; ++i) {
            const int s = subset[i];
            for (int plane = 0; plane < m.planes; ++plane) {
                float best_w = std::numeric_limits<float>::max();
                int chosen   = b.weights[i * m.planes + plane];
                for (int v = 0; v < levels; ++v) {
                    float e = 0;
                    for (int c = 0; c < channels; ++c)
                        if (plane_of[c] == plane) {
                            const float d = float(u[s][c][v] - rgba[4 * i + c]);
                            const float f = float(y[s][c][v] - rgba[4 * i + c]);
                            e += d * d + bc7 * f * f;
                        }
                    if (e < best_w)
                        best_w = e, chosen = v;
                }
                b.weights[i * m.planes + plane] = uint8_t(chosen);
            }
        }
        if (std::memcmp(before.ends, b.ends, sizeof b.ends) == 0
            && std::memcmp(before.weights, b.weights, sizeof b.weights) == 0)
            break;
    }
    keep_anchors_low(b);
}

// The covariance of the listed subset's texels (C channels).
int subset_covariance(const Texels& tx, const uint8_t* subset, int s, int C, float (&cov)[4][4])
{
    float sum[4] = {}, sq[4][4] = {};
    int n = 0;
    for (int i = 0; i < 16; ++i) {
        if (subset && subset[i] != s)
            continue;
        ++n;
        for (int a = 0; a < C; ++a) {
            sum[a] += tx.v[i][a];
            for (int b = a; b < C; ++b)
                sq[a][b] += tx.v[i][a] * tx.v[i][b];
        }
    }
    for (int a = 0; a < C; ++a)
        for (int b = a; b < C; ++b)
            cov[a][b] = cov[b][a] = n ? sq[a][b] - sum[a] * sum[b] / float(n) : 0.0f;
    return n;
}

// The partitions of a mode ordered by the estimate of their error: what
// each subset leaves off its principal line (the covariance's trace less
// its largest eigenvalue).
int best_partitions(const Texels& tx, int mode, int* out, int want)
{
    int count              = 0;
    const Partition* parts = mode_partitions(mode, count);
    float score[30];
    const Mode& m = modes[mode];
    const int C   = m.comps == 2 ? 2 : m.comps;
    for (int p = 0; p < count; ++p) {
        score[p] = 0;
        for (int s = 0; s < m.subsets; ++s) {
            float cov[4][4], axis[4];
            if (subset_covariance(tx, parts[p].subset, s, C, cov) < 2)
                continue;
            float trace = 0;
            for (int c = 0; c < C; ++c)
                trace += cov[c][c];
            score[p] += trace - largest_eigen(cov, C, axis);
        }
    }
    int order[30];
    for (int p = 0; p < count; ++p)
        order[p] = p;
    want = std::min(want, count);
    std::partial_sort(order, order + want, order + count, [&](int a, int b) {
        return score[a] < score[b] || (score[a] == score[b] && a < b);
    });
    std::copy(order, order + want, out);
    return want;
}

// The channel a dual-plane mode's second plane is best given: the one the
// block's principal line explains least (its variance less its share of
// the line's).
int likely_ccs(const Texels& tx, int C)
{
    float cov[4][4], axis[4];
    subset_covariance(tx, nullptr, 0, C, cov);
    const float lambda = largest_eigen(cov, C, axis);
    float l2           = 0;
    for (int c = 0; c < C; ++c)
        l2 += axis[c] * axis[c];
    int best   = 0;
    float most = -1;
    for (int c = 0; c < C; ++c) {
        const float left = cov[c][c] - (l2 > 0 ? lambda * axis[c] * axis[c] / l2 : 0.0f);
        if (left > most)
            most = left, best = c;
    }
    return best;
}

} // namespace

bool encode_uastc_block_in_mode(const uint8_t rgba[64], int mode, uint8_t out[16])
{
    if (mode < 0 || mode > 18)
        return false;
    const Analysis a = analyse(rgba);
    const Mode& m    = modes[mode];
    if (mode == solid_mode) {
        if (!a.solid)
            return false;
        Block b;
        b.mode = solid_mode;
        std::memcpy(b.solid, rgba, 4);
        pack(b, out);
        return true;
    }
    if ((m.comps == 3 && !a.opaque) || (m.comps == 2 && !a.grey))
        return false;
    Texels tx;
    texels_for(rgba, m, tx);
    Block best;
    float best_err = std::numeric_limits<float>::max();
    int parts[30], n = 1;
    parts[0] = 0;
    if (m.subsets > 1)
        n = best_partitions(tx, mode, parts, 4);
    const int ccs_count = m.planes == 2 && m.comps != 2 ? m.comps : 1;
    for (int k = 0; k < n; ++k)
        for (int ccs = 0; ccs < ccs_count; ++ccs) {
            Block b;
            fit_mode(tx, mode, parts[k], ccs, 3, 2, 2, b);
            const float e = block_error(b, rgba);
            if (e < best_err)
                best_err = e, best = b;
        }
    pack(best, out);
    return true;
}

void encode_uastc_block(const uint8_t rgba[64], int effort, uint8_t out[16], bool normal_map)
{
    const Analysis a = analyse(rgba);
    if (a.solid) {
        encode_uastc_block_in_mode(rgba, solid_mode, out);
        return;
    }
    // The modes that can hold the block, and how many partitions each tries.
    // (Mode 1, four weights on 8-bit ends, wins too rarely to try but at
    // best: measured, 0.001 dB on a photo.)
    static constexpr int opaque_modes[] = { 0, 18, 5, 6, 2, 4, 7, 3, 1 };
    static constexpr int alpha_modes[]  = { 10, 12, 14, 11, 13, 9 };
    static constexpr int grey_modes[]   = { 15, 17, 16 };
    int list[20], n = 0;
    if (a.grey)
        for (int mode : grey_modes)
            list[n++] = mode;
    for (int mode : opaque_modes)
        if (a.opaque && (mode != 1 || effort >= 2) && !normal_map)
            list[n++] = mode;
    for (int mode : alpha_modes)
        if (!a.opaque && !(normal_map && a.grey))
            list[n++] = mode;
    // Every candidate (mode, partition, second plane's channel) fitted
    // once; the few closest fitted again with more rounds of refits.
    const int partitions = effort <= 0 ? 1 : effort == 1 ? 1 : 8;
    const int finalists  = effort <= 1 ? 1 : 8;
    const int rounds     = effort <= 0 ? 2 : effort == 1 ? 3 : 4;
    const int window     = effort <= 1 ? 1 : 2;
    const int polish     = effort <= 0 ? 0 : effort == 1 ? 1 : 2;
    // The squared error under which one line is kept without trying the
    // partitioned modes (about 6 per channel and texel at normal).
    const float subset_threshold = effort <= 0 ? 400.0f : effort == 1 ? 300.0f : 50.0f;
    struct Candidate {
        int mode, partition, ccs;
        float err;
    };
    Candidate cands[64];
    int nc = 0;
    Block best;
    float best_err = std::numeric_limits<float>::max();
    // The texels in each channel order (RGB, RGBA, LA), made once.
    Texels kinds[3];
    bool made[3]   = {};
    auto texels_of = [&](const Mode& m) -> const Texels& {
        const int kind = m.comps == 2 ? 2 : m.comps - 3;
        if (!made[kind]) {
            texels_for(rgba, m, kinds[kind]);
            if (normal_map && m.comps == 2)
                kinds[kind].cw[0] = 1; // X once, not as R, G and B
            made[kind] = true;
        }
        return kinds[kind];
    };
    for (int k = 0; k < n; ++k) {
        const int mode = list[k];
        const Mode& m  = modes[mode];
        // Partitioned modes only for blocks one line serves badly.
        if (m.subsets > 1 && best_err <= subset_threshold)
            continue;
        const Texels& tx = texels_of(m);
        int parts[30], np = 1;
        parts[0] = 0;
        if (m.subsets > 1)
            np = best_partitions(tx, mode, parts, partitions);
        // Dual planes: every channel as the second (fast: only the one
        // the block's line explains least).
        const bool dual     = m.planes == 2 && m.comps != 2;
        const int first_ccs = dual && effort < 1 ? likely_ccs(tx, m.comps) : 0;
        const int ccs_end   = !dual ? 1 : effort < 1 ? first_ccs + 1 : m.comps;
        for (int p = 0; p < np; ++p)
            for (int ccs = first_ccs; ccs < ccs_end; ++ccs) {
                Block b;
                const float e = fit_mode(tx, mode, parts[p], ccs, 1, 1, 0, b);
                cands[nc++]   = { mode, parts[p], ccs, e };
                if (e < best_err)
                    best_err = e, best = b;
            }
    }
    std::stable_sort(cands, cands + nc,
                     [](const Candidate& x, const Candidate& y) { return x.err < y.err; });
    // The BC7 transcode's error weighs in (polish_for_bc7): at normal the
    // closest block is polished with it counted alike; at best every
    // finalist is polished with it at half (as Basis's encoder counts it)
    // and the one of the least error of both kinds kept. Measured on the
    // forest photo (bench/gpu.sh): BC7 1.1 dB under the UASTC texels
    // without, 0.43 (normal) and 0.50 (best) with, for 0.18 and 0.11 dB
    // of UASTC's own PSNR.
    if (effort >= 2) {
        float best_both = std::numeric_limits<float>::max();
        Block chosen    = best;
        for (int k = -1; k < std::min(nc, finalists); ++k) {
            Block b = best; // k = -1: the first pass's closest
            if (k >= 0)
                fit_mode(texels_of(modes[cands[k].mode]), cands[k].mode, cands[k].partition,
                         cands[k].ccs, rounds, window, polish, b);
            polish_for_bc7(b, rgba, 0.5f, 3);
            const float both = combined_error(b, rgba, 0.5f);
            if (both < best_both)
                best_both = both, chosen = b;
        }
        best = chosen;
    } else {
        for (int k = 0; k < std::min(nc, finalists) && best_err > 0; ++k) {
            const Texels& tx = texels_of(modes[cands[k].mode]);
            Block b;
            const float e = fit_mode(tx, cands[k].mode, cands[k].partition, cands[k].ccs,
                                     rounds, window, polish, b);
            if (e < best_err)
                best_err = e, best = b;
        }
        if (effort == 1)
            polish_for_bc7(best, rgba, 1.0f, 1);
    }
    pack(best, out);
}

} // namespace texkit
