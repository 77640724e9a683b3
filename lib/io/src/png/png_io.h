// PNG files read by texkit itself, through libpng (which OpenImageIO uses
// for them too): the commonest 8-bit format no longer needs OpenImageIO's
// module, whose loading costs ~0.33 s per process. Values, channel names,
// alpha (never premultiplied) and colour tags are what the module gave:
// an sRGB chunk "sRGB", gAMA 1.0 "linear", anything else untagged (the
// 8/16-bit default, sRGB).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "codec.h"

namespace texkit::detail {

// Reads the header now and the pixels at read(). `memory`: the whole file
// (stdin), or null to open `path`. Throws Error naming `path`.
std::unique_ptr<codec::Reader> open_png(const std::string& path,
                                        const std::vector<unsigned char>* memory);

} // namespace texkit::detail
