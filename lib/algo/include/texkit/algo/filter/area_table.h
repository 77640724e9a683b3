// texfilter's area tables: double-precision summed-area tables of a
// texture (with a zero row and column in front), built here or taken from
// mksat's file and checked against the texture (area_table.cpp).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "texkit/core/image.h"

namespace texkit::tf {

struct AreaTable {
    int width = 0, height = 0, channels = 0;
    std::vector<double> sums; // ((y * (width + 1)) + x) * channels + c
};
AreaTable area_table(const Image& img);
// From mksat's output (float or double table, with texkit:sat_offset if it
// has one); checked against `texture`, whose values it must sum.
AreaTable area_table_from_sat(const Image& sat, const Image& texture,
                              const std::string& sat_name);
// From mksat's uint32 table (8/16-bit code values summed modulo 2^32, read
// exactly): each texel's code is recovered from the differences of four
// entries (exact modulo 2^32), divided by `code_max` (255 or 65535) and
// summed again in double. Checked against `texture` the same way.
AreaTable area_table_from_uint32(const std::vector<uint32_t>& table, int width, int height,
                                 int channels, double code_max, const Image& texture,
                                 const std::string& sat_name);

// out[0..width] (x C channels): the running sums of one row of texels,
// out[0] = 0.
void prefix_row(const float* in, int width, int C, double* out);

} // namespace texkit::tf
