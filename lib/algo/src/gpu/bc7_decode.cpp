// BC7 decoding, every mode, as the BC7 specification describes it: the
// mode's fields read in order (partition, rotation, index selection, the
// ends channel by channel, p-bits, then the two index sets, each subset's
// anchor texel one bit short), ends expanded to 8 bits by repeating their
// top bits, texels interpolated with weights of 64.
#include <cstring>
#include <utility>

#include "texkit/algo/gpu/bc_encode.h"

#include "bc7_tables.h"

namespace texkit {

namespace {

struct BitReader {
    const uint8_t* in;
    int at = 0;
    int get(int bits)
    {
        int v = 0;
        for (int b = 0; b < bits; ++b, ++at)
            v |= (in[at >> 3] >> (at & 7) & 1) << b;
        return v;
    }
};

int expand(int v, int bits)
{
    v <<= 8 - bits;
    return v | v >> bits;
}

int interpolate(int e0, int e1, int index, int bits)
{
    const int* w = bits == 2 ? bc7::weights2 : bits == 3 ? bc7::weights3 : bc7::weights4;
    return ((64 - w[index]) * e0 + w[index] * e1 + 32) >> 6;
}

} // namespace

bool decode_bc7_block(const uint8_t block[16], uint8_t rgba[64])
{
    int mode = 0;
    while (mode < 8 && !(block[0] >> mode & 1))
        ++mode;
    if (mode == 8) { // reserved: the specification decodes it as zeros
        std::memset(rgba, 0, 64);
        return false;
    }
    const bc7::Mode& m = bc7::modes[mode];
    BitReader r { block, mode + 1 };
    const int part     = r.get(m.partition_bits);
    const int rotation = r.get(m.rotation_bits);
    const int selector = r.get(m.selector_bits);
    const int ends     = 2 * m.subsets;
    int e[6][4]        = {};
    for (int c = 0; c < 3; ++c)
        for (int i = 0; i < ends; ++i)
            e[i][c] = r.get(m.colour_bits);
    for (int i = 0; i < ends; ++i)
        e[i][3] = m.alpha_bits ? r.get(m.alpha_bits) : 255;
    int cbits = m.colour_bits, abits = m.alpha_bits;
    if (m.end_pbits || m.shared_pbits) {
        int p[6];
        if (m.end_pbits)
            for (int i = 0; i < ends; ++i)
                p[i] = r.get(1);
        else
            for (int s = 0; s < m.subsets; ++s)
                p[2 * s] = p[2 * s + 1] = r.get(1);
        for (int i = 0; i < ends; ++i)
            for (int c = 0; c < (abits ? 4 : 3); ++c)
                e[i][c] = e[i][c] << 1 | p[i];
        ++cbits;
        if (abits)
            ++abits;
    }
    for (int i = 0; i < ends; ++i) {
        for (int c = 0; c < 3; ++c)
            e[i][c] = expand(e[i][c], cbits);
        if (abits)
            e[i][3] = expand(e[i][3], abits);
    }
    int subset[16];
    for (int t = 0; t < 16; ++t)
        subset[t] = m.subsets == 1   ? 0
                    : m.subsets == 2 ? bc7::partitions2[part] >> t & 1
                                     : int(bc7::partitions3[part] >> (2 * t) & 3);
    auto anchor = [&](int t) {
        if (t == 0)
            return true;
        if (m.subsets == 2)
            return t == bc7::anchors2[part];
        if (m.subsets == 3)
            return t == bc7::anchors3a[part] || t == bc7::anchors3b[part];
        return false;
    };
    int idx[16], idx2[16] = {};
    for (int t = 0; t < 16; ++t)
        idx[t] = r.get(m.index_bits - (anchor(t) ? 1 : 0));
    for (int t = 0; m.index2_bits && t < 16; ++t)
        idx2[t] = r.get(m.index2_bits - (t == 0 ? 1 : 0));
    for (int t = 0; t < 16; ++t) {
        const int* e0 = e[2 * subset[t]];
        const int* e1 = e[2 * subset[t] + 1];
        int px[4];
        // Mode 4's selector gives colour the 3-bit set and alpha the 2-bit one.
        const int ci = selector ? idx2[t] : idx[t],
                  cb = selector ? m.index2_bits : m.index_bits;
        const int ai = m.index2_bits && !selector ? idx2[t] : idx[t];
        const int ab = m.index2_bits && !selector ? m.index2_bits : m.index_bits;
        for (int c = 0; c < 3; ++c)
            px[c] = interpolate(e0[c], e1[c], ci, cb);
        px[3] = interpolate(e0[3], e1[3], ai, ab);
        if (rotation)
            std::swap(px[3], px[rotation - 1]);
        for (int c = 0; c < 4; ++c)
            rgba[4 * t + c] = uint8_t(px[c]);
    }
    return true;
}

} // namespace texkit
