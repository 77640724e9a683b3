// Texel access shared by every tool: fetch with wrap, and bilinear.
#pragma once

#include "texkit/core/image.h"
#include "texkit/core/wrap.h"

namespace texkit {

// Writes the image's channels at texel (x, y) to out[0..channels), wrapping
// out-of-range indices by `wrap` (zeros for black outside).
void fetch(const Image& img, int x, int y, Wrap2D wrap, float* out);

// Bilinear sample at texel-space position (x, y) (texel centres at +0.5),
// wrapping the four taps by `wrap`. Writes img.channels floats to out.
void sample_bilinear(const Image& img, double x, double y, Wrap2D wrap, float* out);

} // namespace texkit
