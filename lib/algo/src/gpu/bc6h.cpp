// BC6H encoding and decoding, every mode: see texkit/algo/gpu/bc_encode.h.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <vector>

#include "texkit/algo/gpu/bc_encode.h"
#include "texkit/core/math.h"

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

// What an encoding's error is measured in. In the interpolation's domain
// (about 1024 per octave, each sign apart) a signed block whose texels mix
// signs counts a near-zero value's sign as a jump of many octaves: fits
// there kept -0.002 against +0.002 and gave up 2.8 for 29.8. Such blocks
// are measured in linear light under asinh instead, g(v) = (1024 / ln 2)
// asinh(v / s), s a quarter of the block's largest magnitude: octaves far
// above s, linear below it, continuous through 0 (on Blender's forest
// HDRI - 0.5, s of 1/256 to 1 of the peak gave mixed blocks 17.0 to 21.7 dB
// against their own peak).
struct Bc6hMetric {
    bool linear = false; // false: the interpolation's domain (target = u)
    float s     = 1;
    // Linear: the block's range per channel in the interpolation's domain,
    // which fitted ends are kept within (an end past it gives palette
    // entries past every texel: -0.4 came back as -7.7).
    float lo[3] = {}, hi[3] = {};
    const float* target;                   // the texels in the metric's domain
    static constexpr float k = 1477.3197f; // 1024 / ln 2: 1024 a doubling far above s
    float of_value(float v) const { return k * std::asinh(v / s); }
    float value_of(float g) const { return s * std::sinh(g / k); }
};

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
float bc6h_assign(const Bc6hModeSpec& m, const Bc6hRegions& rg, const Bc6hMetric& metric,
                  bool is_signed, Bc6hEnds& q, uint8_t idx[16])
{
    const float* u       = metric.target;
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
            if (!metric.linear)
                return nearest_on_line(pal, u, 3, rg.texel[r], rg.n[r], idx);
            // Off a line in linear light: every entry, decoded.
            for (int k = 0; k < N; ++k)
                for (int c = 0; c < 3; ++c)
                    pal[k][c] =
                        metric.of_value(half_to_float(bc6h_finish(int(pal[k][c]), is_signed)));
            float err = 0;
            for (int j = 0; j < rg.n[r]; ++j) {
                const float* p = u + 3 * rg.texel[r][j];
                float e_best   = std::numeric_limits<float>::infinity();
                for (int k = 0; k < N; ++k) {
                    const float a = p[0] - pal[k][0], b = p[1] - pal[k][1],
                                d = p[2] - pal[k][2], e = a * a + b * b + d * d;
                    if (e < e_best)
                        e_best = e, idx[rg.texel[r][j]] = uint8_t(k);
                }
                err += e_best;
            }
            return err;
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
bool bc6h_try(const Bc6hModeSpec& m, const Bc6hRegions& rg, const Bc6hMetric& metric,
              bool is_signed, const float (&ends)[4][3], Bc6hFit& best)
{
    Bc6hFit f;
    for (int end = 0; end < 2 * rg.count; ++end)
        for (int c = 0; c < 3; ++c) {
            if (!metric.linear) {
                f.q.e[end][c] = bc6h_quantize(ends[end][c], m.base, is_signed);
                continue;
            }
            // Within the range, rounded inwards where rounding leaves it.
            int& e = f.q.e[end][c];
            e      = bc6h_quantize(std::clamp(ends[end][c], metric.lo[c], metric.hi[c]), m.base,
                                   is_signed);
            if (float(bc6h_unquantize(e, m.base, true)) > metric.hi[c])
                --e;
            else if (float(bc6h_unquantize(e, m.base, true)) < metric.lo[c])
                ++e;
        }
    bc6h_clamp(m, f.q);
    f.err = bc6h_assign(m, rg, metric, is_signed, f.q, f.idx);
    if (f.err >= best.err)
        return false;
    best = f;
    return true;
}

// Least-squares refits of the ends to the best indices, then steps of one
// in each stored channel, while they lower the error.
void bc6h_refine(const Bc6hModeSpec& m, const Bc6hRegions& rg, const float* u,
                 const Bc6hMetric& metric, bool is_signed, int refinements, Bc6hFit& best)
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
        if (!ok || !bc6h_try(m, rg, metric, is_signed, ends, best))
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
                    f.err = bc6h_assign(m, rg, metric, is_signed, f.q, f.idx);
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
    bool pos = false, neg = false;
    float peak = 0;
    for (int i = 0; i < 48; ++i) {
        u[i] = bc6h_target(rgb[i], is_signed);
        pos |= u[i] > 0, neg |= u[i] < 0;
        if (std::isfinite(rgb[i]))
            peak = std::max(peak, std::min(std::abs(rgb[i]), 65504.0f));
    }
    // The metric, and for a mixed-sign block the texels in it.
    Bc6hMetric metric;
    metric.target = u;
    float g[48];
    const bool mixed = is_signed && pos && neg;
    if (mixed) {
        metric.linear = true;
        metric.s      = std::max(peak / 4, 6.1e-5f);
        for (int c = 0; c < 3; ++c) {
            metric.lo[c] = metric.hi[c] = u[c];
            for (int i = 1; i < 16; ++i)
                metric.lo[c] = std::min(metric.lo[c], u[3 * i + c]),
                metric.hi[c] = std::max(metric.hi[c], u[3 * i + c]);
        }
        for (int i = 0; i < 48; ++i) // the half float the texel is stored as
            g[i] = metric.of_value(half_to_float(float_to_half(
                std::clamp(std::isfinite(rgb[i]) ? rgb[i] : 0.0f, -65504.0f, 65504.0f))));
        metric.target = g;
    }
    // Ends from lines in the metric's domain, as the interpolation's values.
    auto lines = [&](const Bc6hRegions& rg, float(&ends)[4][3], bool in_metric) {
        if (!in_metric) {
            bc6h_lines(rg, u, ends);
            return;
        }
        bc6h_lines(rg, g, ends);
        for (auto& end : ends)
            for (float& c : end)
                c = bc6h_target(metric.value_of(c), true);
    };
    // One region, 10-bit ends, 4-bit indices.
    const Bc6hRegions one;
    const Bc6hModeSpec& m11 = modes[bc6h_mode11].spec;
    float ends[4][3];
    Bc6hFit best;
    for (int domain = 0; domain < (mixed ? 2 : 1); ++domain) {
        lines(one, ends, domain == 1);
        bc6h_try(m11, one, metric, is_signed, ends, best);
    }
    bc6h_refine(m11, one, u, metric, is_signed, refinements, best);
    const Bc6hMode* best_mode = &modes[bc6h_mode11];
    Bc6hRegions best_regions  = one;
    // Two regions (modes 1-10, 3-bit indices) where one line leaves more
    // than a quarter of a 10-bit step per texel channel (always for a
    // mixed-sign block): the partitions whose regions lie closest to their
    // own lines, each in every mode, the best refined.
    if (mixed || best.err > 48 * 16.0f * 16.0f) {
        std::pair<float, int> est[32];
        for (int p = 0; p < 32; ++p)
            est[p] = { partition_estimate(metric.target, 3, bc7::partitions2[p]), p };
        const int tries = refinements >= 4 ? 4 : 1;
        std::partial_sort(est, est + tries, est + 32);
        Bc6hFit two;
        int two_mode = 0, two_part = 0;
        for (int t = 0; t < tries; ++t) {
            const Bc6hRegions rg(est[t].second);
            for (int domain = 0; domain < (mixed ? 2 : 1); ++domain) {
                lines(rg, ends, domain == 1);
                for (int mi = 0; mi < 10; ++mi)
                    if (bc6h_try(modes[std::size_t(mi)].spec, rg, metric, is_signed, ends, two))
                        two_mode = mi, two_part = est[t].second;
            }
        }
        const Bc6hRegions rg(two_part);
        if (two.err < best.err) {
            bc6h_refine(modes[std::size_t(two_mode)].spec, rg, u, metric, is_signed,
                        refinements, two);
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
