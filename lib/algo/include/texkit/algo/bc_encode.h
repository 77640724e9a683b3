// texkit's own BC1 and BC4 block encoders (BC3 and BC5 are made of them).
//
// BC1: the colours' principal axis gives the first endpoints; then, for
// `refinements` rounds, each texel takes the nearest of the four colours
// and the endpoints are refitted to those choices by least squares (the
// step libsquish's cluster fit searches for exhaustively, at about a tenth
// of its cost). Constant blocks use the best 5:6:5 pair for each 8-bit
// value, so they decode within a fraction of a code value. Only the
// four-colour mode is written: BC3's colour half is always read that way.
// BC4: the range's two ends, then least-squares refits; both of BC4's
// modes are tried (six values and the two ends 0 and 1, or eight values).
#pragma once

#include <cstdint>

namespace texkit {

// 16 texels, row by row, RGB (or one value) as 8-bit code values in
// floats (0 to 255); `out` gets the 8-byte block.
void encode_bc1_block(const float rgb[48], int refinements, uint8_t out[8]);
void encode_bc4_block(const float values[16], int refinements, uint8_t out[8]);

} // namespace texkit
