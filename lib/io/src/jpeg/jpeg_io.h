// JPEG files read by texkit itself, through libjpeg-turbo (which
// OpenImageIO uses for them too): like PNG, the commonest 8-bit input no
// longer needs OpenImageIO's module, whose loading costs ~0.33 s per
// process. Grey and YCbCr/RGB files only (CMYK and YCCK, which OIIO
// converts with its own formula, still go to OIIO); values, channel names
// (Y or R,G,B) and the sRGB tag are what the module gave.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "codec.h"

namespace texkit::detail {

// Reads the header now and the pixels at read(); null when the file is a
// JPEG texkit leaves to OIIO (CMYK, YCCK, 12-bit). `memory`: the whole
// file (stdin), or null to open `path`. Throws Error naming `path`.
std::unique_ptr<codec::Reader> open_jpeg(const std::string& path,
                                         const std::vector<unsigned char>* memory);

} // namespace texkit::detail
