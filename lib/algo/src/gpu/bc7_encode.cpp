// BC7 encoding in modes 6 and 1: see texkit/algo/gpu/bc_encode.h.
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
