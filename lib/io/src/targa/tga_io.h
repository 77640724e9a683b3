// Targa files read by texkit itself: 8-bit grey, 24-bit RGB and 32-bit
// RGBA, uncompressed or RLE, rows from the bottom or the top, as game
// assets hold them. Other Targas (colour-mapped, 15/16-bit, right to left,
// an extension area whose alpha type or gamma says more) go to
// OpenImageIO's module; values, channel names and alpha are what it gave
// (straight alpha, as stored; no colour tag: sRGB by storage type).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "codec.h"

namespace texkit::detail {

// The whole file: a reader, or null when the file is not one of the
// Targas above. Pixels are decoded at read(); a file that ends early or
// whose RLE packets overrun it is an Error naming `path` there.
std::unique_ptr<codec::Reader> open_tga(const std::string& path,
                                        std::vector<unsigned char> file);

} // namespace texkit::detail
