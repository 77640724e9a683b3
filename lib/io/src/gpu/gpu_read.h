// DDS and KTX2 files read by texkit itself, never by OpenImageIO (whose DDS
// reader divides by zero, overflows buffers and loops on small hostile
// files, and which has no KTX2 reader). Every header field is checked
// against the file's size before anything is allocated: sizes, the level
// count (at most log2 of the larger side + 1), the pixel format's masks
// (non-zero, within the pixel, contiguous), every level's offset and
// length. Blocks are decoded by texkit's own decoders (BC1-BC7, the packed
// and float formats; ASTC by libastcenc). Level 0 is read; a cube map's six
// faces come as a 1x6 vertical strip in the GPU's face order and frame
// (+X, -X, +Y, -Y, +Z, -Z; texkit:convention gl). Unsupported layouts are
// an Error naming what the file holds.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "texkit/io/options.h"

#include "codec.h"

namespace texkit::detail {

// `format`: "dds" or "ktx2" (sniff_format's names). `memory`: the whole
// file (it must outlive the reader: it is read in place, not copied), or
// null to read `path`. Throws Error naming `path`.
std::unique_ptr<codec::Reader> open_gpu_file(const std::string& path,
                                             const std::vector<unsigned char>* memory,
                                             const std::string& format, const Limits& limits);

} // namespace texkit::detail
