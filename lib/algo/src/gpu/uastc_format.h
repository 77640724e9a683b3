// What texkit's UASTC decoder and encoder share: the format's mode table,
// its ASTC endpoint ranges and partitions (uastc_format.cpp), a block's
// fields, and its packing and unpacking.
#pragma once

#include <cstdint>

namespace texkit::uastc {

struct Mode {
    uint8_t code, code_bits;
    uint8_t weight_bits; // 0: the solid colour mode
    uint8_t range;       // ASTC's endpoint range number (0 to 20)
    uint8_t subsets, planes, comps;
    bool bias, hint1, etc2; // which hints the mode carries
};
inline constexpr int solid_mode = 8;
inline constexpr Mode modes[19] = {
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

const Tables& tables();
// The partitions a mode chooses from (none for one subset).
const Partition* mode_partitions(int mode, int& count);

// ASTC's LDR interpolation to an 8-bit value.
inline int interpolate(int l, int h, int w64, bool srgb)
{
    l = srgb ? l << 8 | 0x80 : l << 8 | l;
    h = srgb ? h << 8 | 0x80 : h << 8 | h;
    return ((l * (64 - w64) + h * w64 + 32) >> 6) >> 8;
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

// The fields of a block (false: the reserved code, a partition it lacks).
bool unpack(const uint8_t in[16], Block& b);
// Its 16 texels, RGBA code values.
void decode(const Block& b, bool srgb, uint8_t rgba[64]);
// Its 16 texels as the transcoder to BC7 makes them (Basis Universal's
// mapping: modes 0, 5, 10, 12, 14, 15, 18 to BC7 mode 6; 1 and 4 to mode
// 3; 2 to mode 1; 3 and 7 to mode 2; 6, 11, 13, 17 to mode 5; 9 and 16 to
// mode 7): the weights kept, the ends requantised to the BC7 mode's bits
// and p-bits, interpolated by BC7's weights.
void decode_as_bc7(const Block& b, uint8_t rgba[64]);
// What decode_as_bc7 is made of: subset s's ends as the transcode makes
// them (8-bit RGBA; LA: L in R, G and B), and the BC7 weight (0 to 64) a
// UASTC weight v of the mode becomes.
void bc7_ends(const Block& b, int s, int (&lo)[4], int (&hi)[4]);
// The BC7 mode the transcoder makes of a UASTC mode.
int bc7_target(int mode);
int bc7_weight(int mode, int v);
// Its 16 bytes, with the transcoders' hints made from its own texels.
void pack(const Block& b, uint8_t out[16]);
// The bit at which a mode's weights begin (they run to the block's end:
// texel by texel, both planes' for dual plane, anchors a bit short).
int weights_start(int mode);

} // namespace texkit::uastc
