// Tiled TIFF textures (.tx, .tif, .tiff) written by texkit itself, as
// OpenImageIO's TIFF writer lays them out for maketx: one directory per
// MIP level, 8/16-bit integer or 32-bit float samples, contiguous, ZIP
// (Adobe Deflate with the horizontal or floating-point predictor) or none,
// the Pixar texture tags (textureformat, wrapmodes, fovcot, matrices), the
// description (where OIIO reads oiio:AverageColor and oiio:SHA-1 back) and
// an EXIF ColorSpace of 1 for sRGB.
//
// Why: a .tx output needed OpenImageIO's module, whose ~260 libraries cost
// ~0.33 s per process; a 256^2 PNG to .tx took 0.5 s against maketx's
// 0.43. Tiles are compressed on the thread pool with libdeflate.
#pragma once

#include <string>
#include <vector>

#include "texkit/core/image.h"
#include "texkit/io/options.h"

namespace texkit::detail {

// Writes `levels` (in the stored encoding and range already) to
// `file_path` and returns true, or returns false having written nothing
// when texkit's writer does not cover them (other compressions, strips,
// colour spaces other than sRGB and linear, metadata without a TIFF tag,
// files past 4 GiB): OpenImageIO's writer then does. `colorspace`: ""
// for data; `date`: DateTime's value, "" for none. Throws Error naming
// `target`.
bool write_tiff_direct(const std::string& target, const std::string& file_path,
                       const std::vector<const Image*>& levels, DataFormat df,
                       const WriteOptions& opts, const std::string& colorspace,
                       const std::string& date);

} // namespace texkit::detail
