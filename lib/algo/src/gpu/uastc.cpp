// UASTC LDR 4x4: the format's tables (mode fields, ASTC's endpoint
// quantisation, the shared partitions), its decoder and texkit's encoder.
// A block is, least significant bit first: the mode's prefix code, the
// transcoding hints, the partition number or dual plane's channel, the
// ends (ASTC's integer sequence: the trits or quints packed in bytes, then
// every value's bits) and the weights (plain binary; each subset's anchor
// texel, its first, one bit short).
#include "texkit/algo/gpu/uastc.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#include "bc_line_fit.h"

namespace texkit {

namespace {

using bc::get_bits;
using bc::put_bits;

struct Mode {
    uint8_t code, code_bits;
    uint8_t weight_bits; // 0: the solid colour mode
    uint8_t range;       // ASTC's endpoint range number (0 to 20)
    uint8_t subsets, planes, comps;
    bool bias, hint1, etc2; // which hints the mode carries
};
constexpr int solid_mode = 8;
constexpr Mode modes[19] = {
    { 0x01, 4, 4, 19, 1, 1, 3, true, true, false },
    { 0x35, 6, 2, 20, 1, 1, 3, true, true, false },
    { 0x1D, 5, 3, 8, 2, 1, 3, true, true, false },
    { 0x03, 5, 2, 7, 3, 1, 3, true, true, false },
    { 0x13, 5, 2, 12, 2, 1, 3, true, true, false },
    { 0x0B, 5, 3, 20, 1, 1, 3, true, true, false },
    { 0x1B, 5, 2, 18, 1, 2, 3, true, true, false },
    { 0x07, 5, 2, 12, 2, 1, 3, true, true, false },
    { 0x17, 5, 0, 0, 1, 1, 4, false, false, false },
    { 0x0F, 5, 2, 8, 2, 1, 4, true, true, true },
    { 0x02, 3, 4, 13, 1, 1, 4, false, false, true },
    { 0x00, 2, 2, 13, 1, 2, 4, false, false, true },
    { 0x06, 3, 3, 19, 1, 1, 4, false, false, true },
    { 0x1F, 5, 1, 20, 1, 2, 4, true, true, true },
    { 0x0D, 5, 2, 20, 1, 1, 4, true, true, true },
    { 0x05, 7, 4, 20, 1, 1, 2, true, true, true },
    { 0x15, 6, 2, 20, 2, 1, 2, true, true, true },
    { 0x25, 6, 2, 20, 1, 2, 2, true, true, true },
    { 0x09, 4, 5, 11, 1, 1, 3, true, true, false },
};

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

struct Partition {
    uint8_t subset[16];
    uint8_t anchor[3]; // each subset's first texel
};

struct Tables {
    // Per endpoint range: each encoded value's 8-bit value, the encoded
    // value nearest each 8-bit value, and the encoded values in the order
    // of their 8-bit values (with each one's place in it).
    uint8_t unquant[21][256];
    uint8_t nearest[21][256];
    uint8_t sorted[21][256];
    uint8_t rank[21][256];
    int levels[21];
    int weight64[6][32]; // weights of 1 to 5 bits as ASTC unquantises them
    Partition parts2[30], parts3[11], parts7[19];
};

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

// ASTC's LDR interpolation to an 8-bit value.
inline int interpolate(int l, int h, int w64, bool srgb)
{
    l = srgb ? l << 8 | 0x80 : l << 8 | l;
    h = srgb ? h << 8 | 0x80 : h << 8 | h;
    return ((l * (64 - w64) + h * w64 + 32) >> 6) >> 8;
}

// The bits a group of `left` trits (five at most, in 8 bits) or quints
// (three, in 7 bits) is packed in: the group's value in base 3 or 5.
int packed_bits(bool trits, int left)
{
    if (trits)
        return left == 5 ? 8 : left == 4 ? 7 : left == 3 ? 5 : left * 2;
    return left == 3 ? 7 : left == 2 ? 5 : 3;
}

// A block's fields between the hints and the bits.
struct Block {
    int mode            = 0;
    int partition       = 0;
    int ccs             = 0;  // dual plane: the channel of the second plane
    uint8_t ends[18]    = {}; // encoded: subset, channel, low/high
    uint8_t weights[32] = {}; // texel by texel (both planes' for dual plane)
    uint8_t solid[4]    = {};
};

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
    const int partitions = effort <= 0 ? 1 : effort == 1 ? 1 : 4;
    const int finalists  = effort <= 1 ? 1 : 4;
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
    for (int k = 0; k < std::min(nc, finalists) && best_err > 0; ++k) {
        const Texels& tx = texels_of(modes[cands[k].mode]);
        Block b;
        const float e = fit_mode(tx, cands[k].mode, cands[k].partition, cands[k].ccs, rounds,
                                 window, polish, b);
        if (e < best_err)
            best_err = e, best = b;
    }
    pack(best, out);
}

} // namespace texkit
