// UASTC LDR 4x4: the format's tables (mode fields, ASTC's endpoint
// quantisation, the shared partitions), its decoder and its block packing
// with the transcoders' hints (texkit's encoder: uastc_encode.cpp).
// A block is, least significant bit first: the mode's prefix code, the
// transcoding hints, the partition number or dual plane's channel, the
// ends (ASTC's integer sequence: the trits or quints packed in bytes, then
// every value's bits) and the weights (plain binary; each subset's anchor
// texel, its first, one bit short).
#include "uastc_format.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#include "texkit/algo/gpu/uastc.h"

#include "bc_line_fit.h"

namespace texkit::uastc {

using bc::get_bits;
using bc::put_bits;

// The partitions UASTC can use, as ASTC partition seeds: the 30 two-subset
// ones BC7 also has (modes 2, 4, 9, 16), the 11 three-subset ones (mode 3)
// and the 19 two-subset ones that merge two of a BC7 three-subset
// partition's subsets (mode 7).
constexpr uint16_t seeds2[30] = { 28,  20,  16,  29,  91,  9,   107, 72,  149, 204,
                                  50,  114, 496, 17,  78,  39,  252, 828, 43,  156,
                                  116, 210, 476, 273, 684, 359, 246, 195, 694, 524 };
constexpr uint16_t seeds3[11] = { 260, 74, 32, 156, 183, 15, 745, 0, 335, 902, 254 };
constexpr uint16_t seeds7[19] = { 36,  48,  61,  137, 161, 183, 226, 281, 302, 307,
                                  479, 495, 593, 594, 605, 799, 812, 988, 993 };

// ASTC's partition function (its specification's select_partition) for a
// 4x4 block, which counts as small (coordinates doubled).
int astc_partition(int seed, int x, int y, int count)
{
    x <<= 1, y <<= 1;
    seed += (count - 1) * 1024;
    uint32_t r = uint32_t(seed);
    r ^= r >> 15, r -= r << 17, r += r << 7, r += r << 4, r ^= r >> 5;
    r += r << 16, r ^= r >> 7, r ^= r >> 3, r ^= r << 6, r ^= r >> 17;
    int s[8];
    for (int i = 0; i < 8; ++i) {
        s[i] = int(r >> (4 * i) & 0xF);
        s[i] *= s[i];
    }
    int sh1, sh2;
    if (seed & 1) {
        sh1 = seed & 2 ? 4 : 5;
        sh2 = count == 3 ? 6 : 5;
    } else {
        sh1 = count == 3 ? 6 : 5;
        sh2 = seed & 2 ? 4 : 5;
    }
    for (int i = 0; i < 8; ++i)
        s[i] >>= i % 2 ? sh2 : sh1;
    int a = (s[0] * x + s[1] * y + int(r >> 14)) & 0x3F;
    int b = (s[2] * x + s[3] * y + int(r >> 10)) & 0x3F;
    int c = count < 3 ? 0 : (s[4] * x + s[5] * y + int(r >> 6)) & 0x3F;
    if (a >= b && a >= c)
        return 0;
    return b >= c ? 1 : 2;
}

constexpr int range_bits[21] = {
    1, 0, 2, 0, 1, 3, 1, 2, 4, 2, 3, 5, 3, 4, 6, 4, 5, 7, 5, 6, 8
};
constexpr int range_trits[21] = {
    0, 1, 0, 0, 1, 0, 0, 1, 0, 0, 1, 0, 0, 1, 0, 0, 1, 0, 0, 1, 0
};
constexpr int range_quints[21] = {
    0, 0, 0, 1, 0, 0, 1, 0, 0, 1, 0, 0, 1, 0, 0, 1, 0, 0, 1, 0, 0
};

// ASTC's colour endpoint unquantisation (its specification's table of
// the bit patterns B and multipliers C for trits and quints).
int astc_unquantise(int range, int e)
{
    const int n = range_bits[range];
    if (!range_trits[range] && !range_quints[range]) {
        int v = 0;
        for (int shift = 8 - n; shift > -n; shift -= n)
            v |= shift >= 0 ? e << shift : e >> -shift;
        return v & 0xFF;
    }
    const int d = e >> n, low = e & ((1 << n) - 1);
    const int A = low & 1 ? 0x1FF : 0;
    const int x = low >> 1; // the bits above the lowest
    int B = 0, C = 0;
    if (range_trits[range]) {
        switch (n) {
        case 1: C = 204; break;
        case 2: B = x << 8 | x << 4 | x << 2 | x << 1, C = 93; break;
        case 3: B = x << 7 | x << 2 | x, C = 44; break;
        case 4: B = x << 6 | x, C = 22; break;
        case 5: B = x << 5 | x >> 2, C = 11; break;
        default: B = x << 4 | x >> 4, C = 5; break;
        }
    } else {
        switch (n) {
        case 1: C = 113; break;
        case 2: B = x << 8 | x << 3 | x << 2, C = 54; break;
        case 3: B = x << 7 | x << 1 | x >> 1, C = 26; break;
        case 4: B = x << 6 | x >> 1, C = 13; break;
        default: B = x << 5 | x >> 3, C = 6; break;
        }
    }
    int t = (d * C + B) ^ A;
    return (A & 0x80) | t >> 2;
}

const Tables& tables()
{
    static const Tables t = [] {
        Tables t {};
        for (int r = 0; r < 21; ++r) {
            const int levels = (1 << range_bits[r])
                               * (range_trits[r]    ? 3
                                  : range_quints[r] ? 5
                                                    : 1);
            t.levels[r] = levels;
            for (int e = 0; e < levels; ++e) {
                t.unquant[r][e] = uint8_t(astc_unquantise(r, e));
                t.sorted[r][e]  = uint8_t(e);
            }
            std::stable_sort(t.sorted[r], t.sorted[r] + levels,
                             [&](int a, int b) { return t.unquant[r][a] < t.unquant[r][b]; });
            for (int k = 0; k < levels; ++k)
                t.rank[r][t.sorted[r][k]] = uint8_t(k);
            for (int v = 0; v < 256; ++v) {
                int best = 0;
                for (int e = 1; e < levels; ++e)
                    if (std::abs(t.unquant[r][e] - v) < std::abs(t.unquant[r][best] - v))
                        best = e;
                t.nearest[r][v] = uint8_t(best);
            }
        }
        for (int b = 1; b <= 5; ++b)
            for (int v = 0; v < 1 << b; ++v) {
                int w = 0;
                for (int shift = 6 - b; shift > -b; shift -= b)
                    w |= shift >= 0 ? v << shift : v >> -shift;
                w &= 63;
                t.weight64[b][v] = w > 32 ? w + 1 : w;
            }
        auto make = [](Partition* out, const uint16_t* seeds, int n, int count) {
            for (int p = 0; p < n; ++p) {
                std::fill(out[p].anchor, out[p].anchor + 3, uint8_t(0));
                bool seen[3] = {};
                for (int i = 0; i < 16; ++i) {
                    const int s      = astc_partition(seeds[p], i % 4, i / 4, count);
                    out[p].subset[i] = uint8_t(s);
                    if (!seen[s])
                        seen[s] = true, out[p].anchor[s] = uint8_t(i);
                }
            }
        };
        make(t.parts2, seeds2, 30, 2);
        make(t.parts3, seeds3, 11, 3);
        make(t.parts7, seeds7, 19, 2);
        return t;
    }();
    return t;
}

// The partitions a mode chooses from (none for one subset).
const Partition* mode_partitions(int mode, int& count)
{
    const Tables& t = tables();
    switch (mode) {
    case 2:
    case 4:
    case 9:
    case 16: count = 30; return t.parts2;
    case 3: count = 11; return t.parts3;
    case 7: count = 19; return t.parts7;
    default: count = 0; return nullptr;
    }
}

// The bits a group of `left` trits (five at most, in 8 bits) or quints
// (three, in 7 bits) is packed in: the group's value in base 3 or 5.
int packed_bits(bool trits, int left)
{
    if (trits)
        return left == 5 ? 8 : left == 4 ? 7 : left == 3 ? 5 : left * 2;
    return left == 3 ? 7 : left == 2 ? 5 : 3;
}

bool unpack(const uint8_t in[16], Block& b)
{
    b.mode = uastc_block_mode(in);
    if (b.mode < 0)
        return false;
    const Mode& m = modes[b.mode];
    int at        = m.code_bits;
    if (b.mode == solid_mode) {
        for (int c = 0; c < 4; ++c)
            b.solid[c] = uint8_t(get_bits(in, at, 8));
        return true;
    }
    at += 1 + m.hint1 + 8 + (m.bias ? 5 : 0) + (m.etc2 ? 8 : 0);
    int count              = 0;
    const Partition* parts = mode_partitions(b.mode, count);
    if (parts) {
        b.partition = int(get_bits(in, at, b.mode == 3 ? 4 : 5));
        if (b.partition >= count)
            return false;
    }
    if (b.mode == 6 || b.mode == 11 || b.mode == 13)
        b.ccs = int(get_bits(in, at, 2));
    else if (b.mode == 17)
        b.ccs = 3;
    const int values = m.comps * 2 * m.subsets;
    const int n = range_bits[m.range], trits = range_trits[m.range],
              quints = range_quints[m.range];
    int digits[18]   = {};
    if (trits || quints) {
        const int group = trits ? 5 : 3, base = trits ? 3 : 5;
        for (int g = 0; g * group < values; ++g) {
            const int left = std::min(group, values - g * group);
            const int bits = packed_bits(trits, left);
            uint32_t v     = get_bits(in, at, bits);
            for (int k = 0; k < left; ++k, v /= uint32_t(base))
                digits[g * group + k] = int(v % uint32_t(base));
        }
    }
    for (int i = 0; i < values; ++i)
        b.ends[i] = uint8_t(int(get_bits(in, at, n)) | digits[i] << n);
    const Partition* p = parts ? &parts[b.partition] : nullptr;
    for (int i = 0; i < 16; ++i)
        for (int plane = 0; plane < m.planes; ++plane) {
            const bool anchor               = p ? p->anchor[p->subset[i]] == i : i == 0;
            b.weights[i * m.planes + plane] = uint8_t(get_bits(in, at, m.weight_bits - anchor));
        }
    return at <= 128;
}

void decode(const Block& b, bool srgb, uint8_t rgba[64])
{
    const Mode& m = modes[b.mode];
    if (b.mode == solid_mode) {
        for (int i = 0; i < 16; ++i)
            std::memcpy(rgba + 4 * i, b.solid, 4);
        return;
    }
    const Tables& t     = tables();
    int count           = 0;
    const Partition* ps = mode_partitions(b.mode, count);
    for (int i = 0; i < 16; ++i) {
        const int s = ps ? ps[b.partition].subset[i] : 0;
        for (int c = 0; c < 4; ++c) {
            // LA: L in R, G, B and A in A; RGB modes: A 255.
            const int k = m.comps == 2 ? (c == 3) : c;
            if (m.comps == 3 && c == 3) {
                rgba[4 * i + 3] = 255;
                continue;
            }
            const int plane  = m.planes == 2 && c == b.ccs ? 1 : 0;
            const int w      = t.weight64[m.weight_bits][b.weights[i * m.planes + plane]];
            const uint8_t* e = &b.ends[(s * m.comps + k) * 2];
            rgba[4 * i + c]  = uint8_t(
                 interpolate(t.unquant[m.range][e[0]], t.unquant[m.range][e[1]], w, srgb));
        }
    }
}

// ------------------------------------------------------ as BC7 decodes it

namespace {

// BC7's weights of 2, 3 and 4 bits.
constexpr int bc7_w2[4]  = { 0, 21, 43, 64 };
constexpr int bc7_w3[8]  = { 0, 9, 18, 27, 37, 46, 55, 64 };
constexpr int bc7_w4[16] = { 0, 4, 9, 13, 17, 21, 26, 30, 34, 38, 43, 47, 51, 55, 60, 64 };
// The transcoder's BC7 mode 6 index for UASTC weights of 5 and 3 bits.
constexpr int weights_5_to_4[32] = {
    0, 0, 1, 1, 2,  2,  3,  3,  4,  4,  5,  5,  6,  6,  6,  7,
    8, 9, 9, 9, 10, 10, 11, 11, 12, 12, 13, 13, 14, 14, 15, 15
};
constexpr int weights_3_to_4[8] = { 0, 2, 4, 6, 9, 11, 13, 15 };

// A BC7 end of `bits` bits (p-bit included) widened to 8 bits.
int widen(int v, int bits)
{
    return v << (8 - bits) | v >> (2 * bits - 8);
}

// An end x (0 to 1) as the nearest `bits`-bit value whose lowest bit is p
// (the p-bit), widened to 8 bits: the transcoder's rounding.
int with_pbit(float x, int bits, int p)
{
    const int top = (1 << bits) - 1;
    int v         = int((x * float(top) - float(p)) / 2.0f + 0.5f) * 2 + p;
    v             = std::clamp(v, p, top - 1 + p);
    return widen(v, bits);
}

// Ends lo[c], hi[c] (8-bit, C channels counted in the choice) to the
// BC7 ends of `bits` bits with p-bits: one per end, or `shared` by both,
// each chosen by the squared error of the channels counted. In floats,
// computed as the transcoder computes them: its choice between two
// p-bits of equal error in exact arithmetic is its float rounding's.
void pbit_ends(const float (&lo)[4], const float (&hi)[4], int C, int bits, bool shared,
               int (&ql)[4], int (&qh)[4])
{
    float xl[4], xh[4];
    for (int c = 0; c < 4; ++c)
        xl[c] = lo[c] / 255.0f, xh[c] = hi[c] / 255.0f;
    float best[2] = { 1e9f, 1e9f }, both = 1e9f;
    for (int p = 0; p < 2; ++p) {
        int l[4], h[4];
        float el = 0, eh = 0, e = 0;
        for (int c = 0; c < 4; ++c) {
            l[c] = with_pbit(xl[c], bits, p);
            h[c] = with_pbit(xh[c], bits, p);
        }
        for (int c = 0; c < C; ++c) {
            if (shared) {
                const float a = float(l[c]) / 255.0f - xl[c], b = float(h[c]) / 255.0f - xh[c];
                e += a * a + b * b;
            } else {
                const float a = float(l[c]) - xl[c] * 255.0f, b = float(h[c]) - xh[c] * 255.0f;
                el += a * a;
                eh += b * b;
            }
        }
        if (shared ? e < both : el < best[0]) {
            both    = e;
            best[0] = el;
            std::copy(l, l + 4, ql);
            if (shared)
                std::copy(h, h + 4, qh);
        }
        if (!shared && eh < best[1]) {
            best[1] = eh;
            std::copy(h, h + 4, qh);
        }
    }
}

} // namespace

// The BC7 mode the transcoder makes of a UASTC mode.
int bc7_target(int mode)
{
    switch (mode) {
    case 1:
    case 4: return 3;
    case 2: return 1;
    case 3:
    case 7: return 2;
    case 6:
    case 11:
    case 13:
    case 17: return 5;
    case 9:
    case 16: return 7;
    default: return 6;
    }
}

void bc7_ends(const Block& b, int s, int (&ql)[4], int (&qh)[4])
{
    const Mode& m   = modes[b.mode];
    const Tables& t = tables();
    float lo[4] = { 255, 255, 255, 255 }, hi[4] = { 255, 255, 255, 255 };
    for (int c = 0; c < 4; ++c) {
        const int k = m.comps == 2 ? (c == 3) : c;
        if (m.comps == 3 && c == 3)
            continue;
        const uint8_t* e = &b.ends[(s * m.comps + k) * 2];
        lo[c]            = t.unquant[m.range][e[0]];
        hi[c]            = t.unquant[m.range][e[1]];
    }
    switch (bc7_target(b.mode)) {
    case 6: pbit_ends(lo, hi, m.comps == 2 ? 4 : m.comps, 8, false, ql, qh); break;
    case 3: pbit_ends(lo, hi, 3, 8, false, ql, qh); break;
    case 1: pbit_ends(lo, hi, 3, 7, true, ql, qh); break;
    case 7: pbit_ends(lo, hi, 4, 6, false, ql, qh); break;
    case 2:
        for (int c = 0; c < 4; ++c) {
            ql[c] = widen((int(lo[c]) * 31 + 127) / 255, 5);
            qh[c] = widen((int(hi[c]) * 31 + 127) / 255, 5);
        }
        break;
    default: // 5: colour 7 bits, the second plane's channel 8 (BC7's alpha)
        for (int c = 0; c < 4; ++c) {
            const bool exact = c == (m.comps == 2 ? 3 : b.ccs);
            ql[c]            = exact ? int(lo[c]) : widen((int(lo[c]) * 127 + 127) / 255, 7);
            qh[c]            = exact ? int(hi[c]) : widen((int(hi[c]) * 127 + 127) / 255, 7);
        }
    }
}

int bc7_weight(int mode, int v)
{
    const Mode& m = modes[mode];
    switch (bc7_target(mode)) {
    case 6:
        return bc7_w4[m.weight_bits == 4   ? v
                      : m.weight_bits == 5 ? weights_5_to_4[v]
                      : m.weight_bits == 3 ? weights_3_to_4[v]
                                           : v * 5];
    case 1: return bc7_w3[v];
    default: return mode == 13 ? v * 64 : bc7_w2[v];
    }
}

void decode_as_bc7(const Block& b, uint8_t rgba[64])
{
    const Mode& m = modes[b.mode];
    if (b.mode == solid_mode) { // BC7's best ends for one colour: exact
        decode(b, false, rgba);
        return;
    }
    int count           = 0;
    const Partition* ps = mode_partitions(b.mode, count);
    int lo[3][4], hi[3][4];
    for (int s = 0; s < m.subsets; ++s)
        bc7_ends(b, s, lo[s], hi[s]);
    // An RGB mode's alpha: BC7 modes 1, 2 and 3 have none (255); in mode 6
    // it is stored as 127 with each end's p-bit: 254 or 255.
    const bool no_alpha = m.comps == 3 && bc7_target(b.mode) != 6;
    for (int i = 0; i < 16; ++i) {
        const int s = ps ? ps[b.partition].subset[i] : 0;
        for (int c = 0; c < 4; ++c) {
            if (no_alpha && c == 3) {
                rgba[4 * i + 3] = 255;
                continue;
            }
            const int second = m.planes == 2 && c == (m.comps == 2 ? 3 : b.ccs);
            const int w      = bc7_weight(b.mode, b.weights[i * m.planes + second]);
            rgba[4 * i + c]  = uint8_t(((64 - w) * lo[s][c] + w * hi[s][c] + 32) >> 6);
        }
    }
}

// ---------------------------------------------------------------- encoder

constexpr int etc1_modifiers[8][2] = { { 2, 8 },   { 5, 17 },  { 9, 29 },   { 13, 42 },
                                       { 18, 60 }, { 24, 80 }, { 33, 106 }, { 47, 183 } };
constexpr int eac_modifiers[16][8] = {
    { -3, -6, -9, -15, 2, 5, 8, 14 }, { -3, -7, -10, -13, 2, 6, 9, 12 },
    { -2, -5, -8, -13, 1, 4, 7, 12 }, { -2, -4, -6, -13, 1, 3, 5, 12 },
    { -3, -6, -8, -12, 2, 5, 7, 11 }, { -3, -7, -9, -11, 2, 6, 8, 10 },
    { -4, -7, -8, -11, 3, 6, 7, 10 }, { -3, -5, -8, -11, 2, 4, 7, 10 },
    { -2, -6, -8, -10, 1, 5, 7, 9 },  { -2, -5, -8, -10, 1, 4, 7, 9 },
    { -2, -4, -8, -10, 1, 3, 7, 9 },  { -2, -5, -7, -10, 1, 4, 6, 9 },
    { -3, -4, -7, -10, 2, 3, 6, 9 },  { -1, -2, -3, -10, 0, 1, 2, 9 },
    { -4, -6, -8, -9, 3, 5, 7, 8 },   { -3, -5, -7, -9, 2, 4, 6, 8 },
};

struct Etc1Hints {
    int flip = 0, diff = 1, inten[2] = {}, bias = 13;
};

// The hints the transcoder to ETC1 takes from the block: its split (the
// one whose halves lie closer to their means), how its two colours are
// stored (differential when their difference fits), and each half's
// intensity table, the one of the least error (clamping aside) for the
// colours made as the transcoder makes them (each half's mean; bias 13:
// none but at the range's ends).
Etc1Hints etc1_hints(const uint8_t rgba[64])
{
    Etc1Hints h;
    int texels[2][2][8], sum[2][2][3] = {};
    long spread[2] = {};
    for (int flip = 0; flip < 2; ++flip)
        for (int s = 0; s < 2; ++s) {
            long sq = 0;
            for (int j = 0; j < 8; ++j) {
                const int x = flip ? j % 4 : 2 * s + j / 4, y = flip ? 2 * s + j / 4 : j % 4;
                texels[flip][s][j] = 4 * y + x;
                for (int c = 0; c < 3; ++c) {
                    const int v = rgba[4 * (4 * y + x) + c];
                    sum[flip][s][c] += v;
                    sq += v * v;
                }
            }
            for (int c = 0; c < 3; ++c)
                sq -= long(sum[flip][s][c]) * sum[flip][s][c] / 8;
            spread[flip] += sq;
        }
    h.flip = spread[1] < spread[0];
    int colour[2][3];
    auto quantise = [&](int limit) {
        bool fits = true;
        for (int s = 0; s < 2; ++s)
            for (int c = 0; c < 3; ++c) {
                const int v  = (sum[h.flip][s][c] * limit + 1020) / (8 * 255);
                colour[s][c] = v == 0 ? 1 : v == limit ? limit - 1 : v;
            }
        for (int c = 0; c < 3; ++c)
            fits &= colour[1][c] - colour[0][c] >= -4 && colour[1][c] - colour[0][c] <= 3;
        return fits;
    };
    h.diff = quantise(31);
    if (!h.diff)
        quantise(15);
    for (int s = 0; s < 2; ++s) {
        int base[3];
        for (int c = 0; c < 3; ++c)
            base[c] = h.diff ? (colour[s][c] << 3 | colour[s][c] >> 2) : colour[s][c] * 17;
        // Each texel's error for modifier m: e + 2 m d + 3 m^2.
        long e[8], d[8];
        for (int j = 0; j < 8; ++j) {
            const uint8_t* p = rgba + 4 * texels[h.flip][s][j];
            e[j] = d[j] = 0;
            for (int c = 0; c < 3; ++c)
                e[j] += long(base[c] - p[c]) * (base[c] - p[c]), d[j] += base[c] - p[c];
        }
        long best = std::numeric_limits<long>::max();
        for (int tb = 0; tb < 8; ++tb) {
            long err = 0;
            for (int j = 0; j < 8; ++j) {
                long texel_best = std::numeric_limits<long>::max();
                for (int sel = 0; sel < 4; ++sel) {
                    const long m = (sel & 2 ? -1 : 1) * etc1_modifiers[tb][sel & 1];
                    texel_best   = std::min(texel_best, e[j] + 2 * m * d[j] + 3 * m * m);
                }
                err += texel_best;
            }
            if (err < best)
                best = err, h.inten[s] = tb;
        }
    }
    return h;
}

// The ETC2 EAC alpha hint: its modifier table and multiplier, centred on
// the alpha range as the transcoder centres them.
int etc2_hint(const uint8_t rgba[64])
{
    int lo = 255, hi = 0;
    for (int i = 0; i < 16; ++i)
        lo = std::min<int>(lo, rgba[4 * i + 3]), hi = std::max<int>(hi, rgba[4 * i + 3]);
    if (lo == hi)
        return 13 | 1 << 4;
    long best_err = std::numeric_limits<long>::max();
    int best      = 13 | 1 << 4;
    for (int tb = 0; tb < 16; ++tb) {
        const int* mod   = eac_modifiers[tb];
        const int spread = mod[7] - mod[3];
        const int centre = int(std::lround(lo + (hi - lo) * float(-mod[3]) / float(spread)));
        const int m0     = std::clamp((hi - lo + spread / 2) / spread, 1, 15);
        for (int mult = std::max(1, m0 - 1); mult <= std::min(15, m0 + 1); ++mult) {
            long err = 0;
            for (int i = 0; i < 16; ++i) {
                long texel_best = std::numeric_limits<long>::max();
                for (int k = 0; k < 8; ++k) {
                    const long d = std::clamp(centre + mod[k] * mult, 0, 255) - rgba[4 * i + 3];
                    texel_best   = std::min(texel_best, d * d);
                }
                err += texel_best;
            }
            if (err < best_err)
                best_err = err, best = tb | mult << 4;
        }
    }
    return best;
}

// Solid colour mode's ETC1 hint: the colour (5 bits each, differential),
// intensity table and selector whose ETC1 colour is nearest.
void solid_etc1(const uint8_t c[4], int& inten, int& selector, int rgb5[3])
{
    long best = std::numeric_limits<long>::max();
    for (int tb = 0; tb < 8; ++tb)
        for (int sel = 0; sel < 4; ++sel) {
            const int mod = (sel & 2 ? -1 : 1) * etc1_modifiers[tb][sel & 1];
            long err      = 0;
            int pick[3];
            for (int k = 0; k < 3; ++k) {
                long channel_best = std::numeric_limits<long>::max();
                for (int v = 0; v < 32; ++v) {
                    const long d = std::clamp((v << 3 | v >> 2) + mod, 0, 255) - c[k];
                    if (d * d < channel_best)
                        channel_best = d * d, pick[k] = v;
                }
                err += channel_best;
            }
            if (err < best) {
                best = err, inten = tb, selector = sel;
                std::copy(pick, pick + 3, rgb5);
            }
        }
}

void write_hints(const Mode& m, const uint8_t decoded[64], uint8_t out[16], int& at)
{
    const Etc1Hints h = etc1_hints(decoded);
    put_bits(out, at, 0, 1); // BC1 hints 0: the transcoder fits BC1 itself
    if (m.hint1)
        put_bits(out, at, 0, 1);
    put_bits(out, at, uint32_t(h.flip), 1);
    put_bits(out, at, uint32_t(h.diff), 1);
    put_bits(out, at, uint32_t(h.inten[0]), 3);
    put_bits(out, at, uint32_t(h.inten[1]), 3);
    if (m.bias)
        put_bits(out, at, uint32_t(h.bias), 5);
    if (m.etc2)
        put_bits(out, at, uint32_t(etc2_hint(decoded)), 8);
}

int weights_start(int mode)
{
    const Mode& m = modes[mode];
    if (mode == solid_mode)
        return 128;
    int at    = m.code_bits + 1 + m.hint1 + 8 + (m.bias ? 5 : 0) + (m.etc2 ? 8 : 0);
    int count = 0;
    if (mode_partitions(mode, count))
        at += mode == 3 ? 4 : 5;
    if (mode == 6 || mode == 11 || mode == 13)
        at += 2;
    const int values = m.comps * 2 * m.subsets;
    at += values * range_bits[m.range];
    if (range_trits[m.range] || range_quints[m.range]) {
        const int group = range_trits[m.range] ? 5 : 3;
        for (int g = 0; g * group < values; ++g)
            at += packed_bits(range_trits[m.range] != 0, std::min(group, values - g * group));
    }
    return at;
}

void pack(const Block& b, uint8_t out[16])
{
    std::memset(out, 0, 16);
    const Mode& m = modes[b.mode];
    int at        = 0;
    put_bits(out, at, m.code, m.code_bits);
    uint8_t decoded[64];
    decode(b, false, decoded);
    if (b.mode == solid_mode) {
        for (int c = 0; c < 4; ++c)
            put_bits(out, at, b.solid[c], 8);
        int inten = 0, sel = 0, rgb5[3] = {};
        solid_etc1(b.solid, inten, sel, rgb5);
        put_bits(out, at, 1, 1);
        put_bits(out, at, uint32_t(inten), 3);
        put_bits(out, at, uint32_t(sel), 2);
        for (int k = 0; k < 3; ++k)
            put_bits(out, at, uint32_t(rgb5[k]), 5);
        return;
    }
    write_hints(m, decoded, out, at);
    int count              = 0;
    const Partition* parts = mode_partitions(b.mode, count);
    if (parts)
        put_bits(out, at, uint32_t(b.partition), b.mode == 3 ? 4 : 5);
    if (b.mode == 6 || b.mode == 11 || b.mode == 13)
        put_bits(out, at, uint32_t(b.ccs), 2);
    const int values = m.comps * 2 * m.subsets;
    const int n = range_bits[m.range], trits = range_trits[m.range],
              quints = range_quints[m.range];
    if (trits || quints) {
        const int group = trits ? 5 : 3, base = trits ? 3 : 5;
        for (int g = 0; g * group < values; ++g) {
            const int left = std::min(group, values - g * group);
            const int bits = packed_bits(trits, left);
            uint32_t v     = 0;
            for (int k = left - 1; k >= 0; --k)
                v = v * uint32_t(base) + uint32_t(b.ends[g * group + k] >> n);
            put_bits(out, at, v, bits);
        }
    }
    for (int i = 0; i < values; ++i)
        put_bits(out, at, b.ends[i] & ((1u << n) - 1), n);
    const Partition* p = parts ? &parts[b.partition] : nullptr;
    for (int i = 0; i < 16; ++i)
        for (int plane = 0; plane < m.planes; ++plane) {
            const bool anchor = p ? p->anchor[p->subset[i]] == i : i == 0;
            put_bits(out, at, b.weights[i * m.planes + plane], m.weight_bits - anchor);
        }
}

} // namespace texkit::uastc

namespace texkit {

using namespace uastc;

int uastc_block_mode(const uint8_t block[16])
{
    for (int mode = 0; mode < 19; ++mode)
        if ((block[0] & ((1 << modes[mode].code_bits) - 1)) == modes[mode].code)
            return mode;
    return -1;
}

bool decode_uastc_block(const uint8_t block[16], bool srgb, uint8_t rgba[64])
{
    Block b;
    if (!unpack(block, b)) {
        std::memset(rgba, 0, 64);
        return false;
    }
    decode(b, srgb, rgba);
    return true;
}

bool decode_uastc_block_as_bc7(const uint8_t block[16], uint8_t rgba[64])
{
    Block b;
    if (!unpack(block, b)) {
        std::memset(rgba, 0, 64);
        return false;
    }
    decode_as_bc7(b, rgba);
    return true;
}

} // namespace texkit
