// texkit's own block encoders: BC1 and BC4 (BC3 and BC5 are made of them),
// BC6H and BC7, and their decoders.
//
// BC1: the colours' principal axis gives the first endpoints; then, for
// `refinements` rounds, each texel takes the nearest of the four colours
// and the endpoints are refitted to those choices by least squares (the
// step a cluster fit searches for exhaustively, at about a tenth of its
// cost). Constant blocks use the best 5:6:5 pair for each 8-bit
// value, so they decode within a fraction of a code value. Only the
// four-colour mode is written here (BC3's colour half is always read that
// way); encode_bc1_block_best also tries BC1's three-colour mode.
// BC4: the range's two ends, then least-squares refits; both of BC4's
// modes are tried (six values and the two ends 0 and 1, or eight values).
#pragma once

#include <cstdint>

namespace texkit {

// 16 texels, row by row, RGB (or one value) as 8-bit code values in
// floats (0 to 255); `out` gets the 8-byte block.
void encode_bc1_block(const float rgb[48], int refinements, uint8_t out[8]);
// BC1 at --quality best: cluster fits (every cut of the texels ordered
// along the principal axis into four runs, or three with `three_colour`,
// the best few rounded to 5:6:5), then one-unit steps of the ends; every
// candidate judged by the sum of both common decoders' errors (the thirds
// truncated, as rgbcx and D3D10, and rounded, as OpenImageIO and D3D9).
// `three_colour`: false for BC3's colour half, always read as four.
void encode_bc1_block_best(const float rgb[48], bool three_colour, uint8_t out[8]);
void encode_bc4_block(const float values[16], int refinements, uint8_t out[8]);
// A BC4 block's eight values for ends r0, r1 (code values 0 to 255), as
// the decoder makes them: r0 > r1 gives six between; else four and 0, 255.
void bc4_palette(int r0, int r1, float pal[8]);

// BC7. Mode 6: one subset, RGBA ends of 7 bits and a p-bit each, 4-bit
// indices (the principal axis of the RGBA texels, then least-squares
// refits and steps of the ends as for BC1, each end's p-bit chosen by the
// error; opaque blocks keep both p-bits 1, since a p-bit is shared with
// alpha and 0 would make it 254). Mode 1, for opaque blocks that one line
// does not fit: two subsets on one of the format's 64 partitions (the ones
// whose subsets lie closest to their own lines), RGB ends of 6 bits and a
// shared p-bit, 3-bit indices. For blocks with alpha that one line does
// not fit (refinements >= 4): mode 5 (colour and alpha lines apart) and
// mode 7 (two RGBA subsets). At refinements >= 8 (--quality best) every
// mode that can serve the block as well: for opaque blocks modes 3 (two
// subsets of 7-bit ends), 0 and 2 (three subsets) on their four closest
// partitions each, and mode 5 with one colour channel rotated into the
// scalar's place; for blocks with alpha mode 7 (two RGBA subsets) and
// modes 4 and 5 (colour and alpha lines apart, every rotation and mode 4's
// index selection). Each subset's line is fitted by the same steps; the
// block takes whichever decodes closer (by texkit's decoder).
// 16 texels of RGBA code values (0 to 255); `out` gets the 16-byte block.
void encode_bc7_block(const float rgba[64], int refinements, uint8_t out[16]);
// Decodes a BC7 block of any of its eight modes to 16 RGBA code values (0
// to 255); false (and zeros, as the specification decodes it) for the
// reserved mode byte 0.
bool decode_bc7_block(const uint8_t block[16], uint8_t rgba[64]);

// BC6H. Mode 11 (one region, RGB ends of 10 bits, 4-bit indices) first:
// BC6H interpolates the half floats' bit patterns (a near-logarithmic
// scale), so the line is fitted there: principal axis, least-squares refits
// and steps of the ends. Where one line leaves more than a quarter of a
// 10-bit step per texel, two regions (modes 1-10: 32 partition shapes, ends
// of 6 to 11 bits, deltas from the first where the mode transforms them,
// 3-bit indices) on the shapes whose regions lie closest to their own
// lines, each quantised in every mode and the best refined; the block takes
// whichever decodes closer. `rgb`: 16 texels of linear float values;
// unsigned (UF16) clamps negatives to 0; signed (SF16) keeps them.
void encode_bc6h_block(const float rgb[48], bool is_signed, int refinements, uint8_t out[16]);
// Decodes a BC6H block of any of its fourteen modes to 16 RGB floats; false
// for the reserved mode numbers.
bool decode_bc6h_block(const uint8_t block[16], bool is_signed, float rgb[48]);

} // namespace texkit
