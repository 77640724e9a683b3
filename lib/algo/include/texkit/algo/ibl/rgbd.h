// RGBD: HDR colour in an 8-bit RGBA image, as glTF EXT_lights_image_based
// and Babylon.js's .env files store it (Babylon.js's toRGBD and fromRGBD,
// Shaders/ShadersInclude/helperFunctions.fx): D = floor(max(255 / m, 1)) /
// 255 for m the largest of r, g, b; the colour times D, to the power
// 1/2.2, in RGB; D in alpha. Decoded: rgb^2.2 / D. It holds 0 to 255; the
// relative error is at most about 2.2 x 0.5 / 255 / the encoded value.
#pragma once

#include "texkit/core/image.h"

namespace texkit {

// The first three channels of `linear` (a single channel is grey) as RGBD:
// four channels of data whose values are whole multiples of 1/255 (so that
// an 8-bit write stores them exactly).
Image rgbd_encode(const Image& linear);
// And back: three channels, linear.
Image rgbd_decode(const Image& rgbd);

} // namespace texkit
