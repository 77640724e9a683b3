// TIFF files read by texkit itself, through libtiff (which OpenImageIO uses
// for them too): a .tx or .tif input no longer needs OpenImageIO's module,
// whose loading costs ~0.33 s per process. The first directory only (a
// .tx's level 0). Grey and RGB, with or without one alpha, 8/16-bit
// unsigned or 16/32-bit float samples, interleaved, in strips or tiles,
// every compression libtiff decodes (but old-style JPEG), rows of tiles or
// strips decoded on every thread (a libtiff handle each). Values, channel
// names (Y or R,G,B, then A), alpha, the wrap modes and the sRGB tag (an
// EXIF ColorSpace other than "uncalibrated") are what the module gave; the
// alpha's kind is kept: associated alpha says premultiplied.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "texkit/io/options.h"

#include "codec.h"

namespace texkit::detail {

// Reads the header now and the pixels at read(); null when the file is a
// TIFF texkit leaves to OIIO (palette, CMYK, YCbCr, separate planes,
// signed or 32-bit integer samples, unspecified extra channels, ...).
// `memory`: the whole file (stdin), or null to open `path`. No allocation
// past limits.max_memory. Throws Error naming `path`.
std::unique_ptr<codec::Reader> open_tiff(const std::string& path,
                                         const std::vector<unsigned char>* memory,
                                         const Limits& limits);

} // namespace texkit::detail
