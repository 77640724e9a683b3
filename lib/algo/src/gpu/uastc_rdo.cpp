// UASTC rate-distortion for an LZ coder (KTX2's zstd): a run of a block's
// weight bytes made those of a block a little before it, or the whole
// block a copy of one, when the error this adds costs less than the bits
// the repeat saves (the idea of bc7enc_rdo's ERT and of Basis's UASTC
// RDO; texkit's own code). After a run the ends are refitted to the new
// weights where that lowers the error, and the transcoders' hints made
// again for the texels as they now are.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <vector>

#include "texkit/algo/gpu/uastc.h"

#include "uastc_format.h"

namespace texkit {

namespace {

using namespace uastc;

// The shortest run worth a match, and zstd's costs as the RDO estimates
// them: a literal byte, and a match's length and offset codes.
constexpr int min_match      = 3;
constexpr float literal_bits = 13.0f;
// How far back a whole block is looked for (besides the three above).
constexpr int whole_window = 8;
constexpr int max_window   = 64;

float length_bits(int len)
{
    return float(len >= 12 ? 9 : len >= 8 ? 8 : len >= 6 ? 7 : 6);
}
float offset_bits(int dist)
{
    int log2 = 0;
    while ((dist >> (log2 + 1)) > 0)
        ++log2;
    return float(4 + log2);
}

// Where each weight lies in the block's bits, in the order they are stored.
struct Layout {
    int count = 0;
    int pos[32], width[32];
    // Per byte boundary B (0 to 16): the first weight that starts at or
    // after bit 8B, and the weight across bit 8B (-1: none).
    int first_at[17], across[17];
};

Layout weight_layout(const Block& b)
{
    const Mode& m      = modes[b.mode];
    int count          = 0;
    const Partition* p = mode_partitions(b.mode, count);
    p                  = p ? &p[b.partition] : nullptr;
    Layout l;
    int at = weights_start(b.mode);
    for (int i = 0; i < 16; ++i)
        for (int plane = 0; plane < m.planes; ++plane) {
            const bool anchor  = p ? p->anchor[p->subset[i]] == i : i == 0;
            l.pos[l.count]     = at;
            l.width[l.count++] = m.weight_bits - anchor;
            at += m.weight_bits - anchor;
        }
    for (int B = 0; B <= 16; ++B) {
        l.first_at[B] = l.count;
        l.across[B]   = -1;
        for (int k = l.count - 1; k >= 0; --k) {
            if (l.pos[k] >= 8 * B)
                l.first_at[B] = k;
            else if (l.pos[k] + l.width[k] > 8 * B)
                l.across[B] = k;
        }
    }
    return l;
}

// The `width` (at most 5) bits at bit `pos` of a block.
uint32_t bits_at(const uint8_t* block, int pos, int width)
{
    const int byte = pos >> 3;
    uint32_t v     = block[byte];
    if (byte < 15)
        v |= uint32_t(block[byte + 1]) << 8;
    return v >> (pos & 7) & ((1u << width) - 1);
}

// The error of the channels weight k governs, for each value v the weight
// can take (the ends fixed): the UASTC texels' plus `bc7` times those of
// the BC7 transcode. Channels the weights do not change (an RGB mode's
// alpha) are left out.
void weight_errors(const Block& b, const uint8_t* rgba, const float (&cw)[4], float bc7,
                   float (&e)[32][32])
{
    const Mode& m       = modes[b.mode];
    const Tables& t     = tables();
    int count           = 0;
    const Partition* ps = mode_partitions(b.mode, count);
    int lo7[3][4], hi7[3][4];
    for (int s = 0; s < m.subsets; ++s)
        bc7_ends(b, s, lo7[s], hi7[s]);
    const bool bc7_alpha = !(m.comps == 3 && bc7_target(b.mode) != 6);
    const int levels     = 1 << m.weight_bits;
    for (int k = 0; k < 16 * m.planes; ++k)
        std::fill(e[k], e[k] + levels, 0.0f);
    for (int i = 0; i < 16; ++i) {
        const int s = ps ? ps[b.partition].subset[i] : 0;
        for (int c = 0; c < 4; ++c) {
            if (cw[c] == 0)
                continue;
            const int plane  = m.planes == 2 && c == (m.comps == 2 ? 3 : b.ccs);
            float* ek        = e[i * m.planes + plane];
            const bool own   = !(m.comps == 3 && c == 3);
            const bool trans = bc7 > 0 && (c < 3 || bc7_alpha);
            const uint8_t* q = &b.ends[(s * m.comps + (m.comps == 2 ? (c == 3) : c)) * 2];
            const int lo = t.unquant[m.range][q[0]], hi = t.unquant[m.range][q[1]];
            const float x = float(rgba[4 * i + c]);
            for (int v = 0; v < levels; ++v) {
                float err = 0;
                if (own) {
                    const float d =
                        float(interpolate(lo, hi, t.weight64[m.weight_bits][v], false)) - x;
                    err += d * d;
                }
                if (trans) {
                    const int w   = bc7_weight(b.mode, v);
                    const float d = float(((64 - w) * lo7[s][c] + w * hi7[s][c] + 32) >> 6) - x;
                    err += bc7 * d * d;
                }
                ek[v] += cw[c] * err;
            }
        }
    }
}

// The same error over the whole block, every channel, from its texels
// decoded (`u`) and transcoded to BC7 (`v`).
float texels_error(const uint8_t* u, const uint8_t* v, const uint8_t* rgba,
                   const float (&cw)[4], float bc7)
{
    float e = 0;
    for (int k = 0; k < 64; ++k) {
        const float x = float(u[k]) - float(rgba[k]), y = float(v[k]) - float(rgba[k]);
        e += cw[k % 4] * (x * x + bc7 * y * y);
    }
    return e;
}

float block_error(const Block& b, const uint8_t* rgba, const float (&cw)[4], float bc7)
{
    uint8_t u[64], v[64];
    decode(b, false, u);
    decode_as_bc7(b, v);
    return texels_error(u, v, rgba, cw, bc7);
}

// Least-squares ends for the block's weights as they are (the UASTC
// texels' error), rounded to the mode's range. L of a luminance mode is
// fitted to the channels it shows as (R, G and B by their weights).
void refit_ends(Block& b, const uint8_t* rgba, const float (&cw)[4])
{
    const Mode& m       = modes[b.mode];
    const Tables& t     = tables();
    int count           = 0;
    const Partition* ps = mode_partitions(b.mode, count);
    for (int s = 0; s < m.subsets; ++s)
        for (int k = 0; k < m.comps; ++k) {
            const int c0 = m.comps == 2 ? (k == 0 ? 0 : 3) : k;
            const int c1 = m.comps == 2 && k == 0 ? 3 : c0 + 1; // the channels k shows as
            float cws    = 0;
            for (int c = c0; c < c1; ++c)
                cws += cw[c];
            if (cws <= 0)
                continue;
            const int plane = m.planes == 2 && c0 == (m.comps == 2 ? 3 : b.ccs);
            double A = 0, B = 0, C = 0, X = 0, Y = 0;
            for (int i = 0; i < 16; ++i) {
                if (ps && ps[b.partition].subset[i] != s)
                    continue;
                double target = 0;
                for (int c = c0; c < c1; ++c)
                    target += cw[c] * rgba[4 * i + c];
                target /= cws;
                const double w =
                    t.weight64[m.weight_bits][b.weights[i * m.planes + plane]] / 64.0;
                A += (1 - w) * (1 - w), B += w * w, C += w * (1 - w);
                X += (1 - w) * target, Y += w * target;
            }
            const double det = A * B - C * C;
            if (std::fabs(det) < 1e-9)
                continue;
            auto nearest = [&](double v) {
                return t.nearest[m.range][int(std::lround(std::clamp(v, 0.0, 255.0)))];
            };
            b.ends[(s * m.comps + k) * 2]     = nearest((B * X - C * Y) / det);
            b.ends[(s * m.comps + k) * 2 + 1] = nearest((A * Y - C * X) / det);
        }
}

// How much more error counts on a smooth block (where it shows), up to
// `most` for a flat one: as bc7enc_rdo and Basis scale it, by the largest
// standard deviation of the block's channels against 18 code values.
float smooth_scale(const uint8_t* rgba)
{
    constexpr float most = 10.0f, smooth_deviation = 18.0f;
    float sd = 0;
    for (int c = 0; c < 4; ++c) {
        float mean = 0, sq = 0;
        for (int i = 0; i < 16; ++i) {
            mean += rgba[4 * i + c];
            sq += float(rgba[4 * i + c]) * rgba[4 * i + c];
        }
        mean /= 16, sq /= 16;
        sd = std::max(sd, std::sqrt(std::max(0.0f, sq - mean * mean)));
    }
    float y = std::min(1.0f, sd / smooth_deviation);
    y *= y;
    return most + (1.0f - most) * y;
}

} // namespace

void uastc_rdo_rows(uint8_t* blocks, const uint8_t* rgba, int across, int down, float lambda,
                    bool normal_map, int window)
{
    const int count   = across * down;
    window            = std::clamp(window, 0, max_window);
    const float cw[4] = { 1.0f, normal_map ? 0.0f : 1.0f, normal_map ? 0.0f : 1.0f, 1.0f };
    const float bc7   = 0.5f; // the BC7 transcode's error weighs as in the encoder's best
    // Error (squared, per channel value) a saved bit is worth. Measured on
    // Colobot's back01 (2048x512): lambda 1 takes 1.5 dB for 23% less zstd.
    const float per_bit = 0.2f * lambda;
    float e[32][32];
    // Each block's texels, decoded and as BC7 (its error; then the whole
    // block repeats after it), and whether it decodes at all.
    std::vector<uint8_t> seen(std::size_t(count) * 128);
    std::vector<char> valid(std::size_t(count), 0);
    auto remember = [&](int b, const Block& blk) {
        decode(blk, false, &seen[128 * std::size_t(b)]);
        decode_as_bc7(blk, &seen[128 * std::size_t(b) + 64]);
    };
    // Whether block b changed.
    auto improve = [&](int b, const Block& blk) {
        uint8_t* cur         = blocks + 16 * std::size_t(b);
        const uint8_t* texel = rgba + 64 * std::size_t(b);
        if (blk.mode == solid_mode)
            return false;
        const int first_byte = (weights_start(blk.mode) + 7) / 8;
        if (first_byte > 16 - min_match)
            return false;
        const Layout l = weight_layout(blk);
        weight_errors(blk, texel, cw, bc7, e);
        float now[32];
        for (int k = 0; k < l.count; ++k)
            now[k] = e[k][blk.weights[k]];
        const float err   = texels_error(&seen[128 * std::size_t(b)],
                                         &seen[128 * std::size_t(b) + 64], texel, cw, bc7);
        const float scale = smooth_scale(texel) / 48.0f; // per channel value
        float best        = err * scale + per_bit * literal_bits * 16;
        int best_j = -1, best_s = 0, best_e = 0;
        // The blocks before on its row, nearest first, and the three above.
        int earlier[max_window + 3], n = 0;
        const int x = b % across;
        for (int j = b - 1; j >= b - std::min(x, window); --j)
            earlier[n++] = j;
        const int on_row = n;
        if (b >= across)
            for (int dx = -1; dx <= 1; ++dx)
                if (x + dx >= 0 && x + dx < across)
                    earlier[n++] = b - across + dx;
        for (int jj = 0; jj < n; ++jj) {
            const int j         = earlier[jj];
            const uint8_t* prev = blocks + 16 * std::size_t(j);
            // The error each weight would have with the earlier block's bits,
            // summed from the first: a run of whole weights is two lookups.
            float gain[33];
            gain[0] = 0;
            for (int k = 0; k < l.count; ++k)
                gain[k + 1] = gain[k] + e[k][bits_at(prev, l.pos[k], l.width[k])] - now[k];
            // A weight across the run's first or last bit takes the bits
            // inside the run from the earlier block.
            auto part = [&](int k, int cut, bool from_prev_below) {
                const uint32_t below = (1u << (cut - l.pos[k])) - 1;
                const uint32_t c = blk.weights[k], p = bits_at(prev, l.pos[k], l.width[k]);
                const uint32_t v =
                    from_prev_below ? (p & below) | (c & ~below) : (c & below) | (p & ~below);
                return e[k][v & ((1u << l.width[k]) - 1)] - now[k];
            };
            const float offset = offset_bits(16 * (b - j));
            for (int s = first_byte; s <= 16 - min_match; ++s) {
                const int k0     = l.first_at[s];
                const float head = l.across[s] >= 0 ? part(l.across[s], 8 * s, false) : 0.0f;
                for (int end = s + min_match; end <= 16; ++end) {
                    if (cur[end - 1] == prev[end - 1]
                        && std::memcmp(cur + s, prev + s, std::size_t(end - s)) == 0)
                        continue; // already the same bytes
                    const int k1 = l.across[end] >= 0 ? l.across[end] : l.first_at[end];
                    const float tail =
                        l.across[end] >= 0 ? part(l.across[end], 8 * end, true) : 0.0f;
                    const float d = err + gain[k1] - gain[k0] + head + tail;
                    const int len = end - s;
                    const float bits =
                        literal_bits * float(16 - len) + length_bits(len) + offset;
                    const float cost = d * scale + per_bit * bits;
                    if (cost < best)
                        best = cost, best_j = j, best_s = s, best_e = end;
                }
            }
        }
        // A whole earlier block, ends and all (a flat run repeats).
        int whole = -1;
        for (int jj = 0; jj < n; ++jj) {
            const int j = earlier[jj];
            if ((jj >= whole_window && jj < on_row) || !valid[std::size_t(j)]
                || std::memcmp(blocks + 16 * std::size_t(j), cur, 16) == 0)
                continue;
            const uint8_t* other = &seen[128 * std::size_t(j)];
            const float cost     = texels_error(other, other + 64, texel, cw, bc7) * scale
                               + per_bit * (length_bits(16) + offset_bits(16 * (b - j)));
            if (cost < best)
                best = cost, whole = j;
        }
        if (whole >= 0) {
            std::memcpy(cur, blocks + 16 * std::size_t(whole), 16);
            return true;
        }
        if (best_j < 0)
            return false;
        uint8_t copy[16];
        std::memcpy(copy, cur, 16);
        std::memcpy(copy + best_s, blocks + 16 * std::size_t(best_j) + best_s,
                    std::size_t(best_e - best_s));
        Block chosen;
        unpack(copy, chosen);
        Block refit = chosen;
        refit_ends(refit, texel, cw);
        if (block_error(refit, texel, cw, bc7) < block_error(chosen, texel, cw, bc7))
            chosen = refit;
        pack(chosen, cur); // the hints remade for the texels as they now are
        return true;
    };
    for (int b = 0; b < count; ++b) {
        Block blk;
        if (!unpack(blocks + 16 * std::size_t(b), blk))
            continue; // left as it is, and never repeated
        valid[std::size_t(b)] = 1;
        remember(b, blk);
        if (improve(b, blk)) {
            unpack(blocks + 16 * std::size_t(b), blk);
            remember(b, blk);
        }
    }
}

} // namespace texkit
