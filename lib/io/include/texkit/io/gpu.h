// Textures for GPUs: KTX2 and DDS files holding a 2D texture or a cube map
// with its MIP levels in a GPU format (texkit/algo/gpu/gpu_format.h).
//
// texkit's float levels are the input (the MIP filter ran in linear light);
// encoding is the last step: uncompressed formats are packed in
// texkit/algo, BC1-BC7 by texkit's own encoders (texkit/algo/gpu) and ASTC
// by Arm's libastcenc, block by block on texkit's thread pool, so the bytes do not
// depend on --threads. KTX2 is Khronos KTX 2.0 (Zstandard per level with
// --zstd, else no supercompression; the data format descriptor as Khronos's
// dfdutils writes it, KTXorientation "rd", KTXwriter naming texkit without
// a date); KTX 1.1 for .ktx (Filament's loaders); DDS has the DX10 header
// for formats the legacy header cannot name. Cube faces are in the GPU's
// order and frame: +X, -X, +Y, -Y, +Z, -Z, the gl convention.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "texkit/algo/gpu/gpu_format.h"
#include "texkit/core/image.h"
#include "texkit/core/names.h"
#include "texkit/io/options.h"

namespace texkit {

// True when the output (its extension, or --format) is .ktx2 or .dds.
bool is_gpu_container(const std::string& path, const std::string& format);

// The format a texture is written in: opts.gpu_format when given, else the
// default for what the image holds (see gpu_default_reason); `why` gets one
// line saying which and why, for -v.
const GpuFormat& choose_gpu_format(const Image& level0, const WriteOptions& opts,
                                   std::string* why = nullptr);
// The same for a cube map's six level-0 faces (one rule for all of them).
const GpuFormat& choose_gpu_format(const std::vector<const Image*>& level0,
                                   const WriteOptions& opts, std::string* why = nullptr);

// Throws a usage Error unless the container of `path` can hold `f` with
// `faces` faces (DDS holds no ASTC).
void check_gpu_container(const std::string& path, const WriteOptions& opts, const GpuFormat& f);

// One level's blocks: the image (linear light or data) converted to the
// format's encoding and encoded. Same bytes for any thread count.
std::vector<uint8_t> encode_gpu_level(const Image& level, const GpuFormat& f, GpuQuality q,
                                      float uastc_rdo = 0);

// Writes a texture: levels[l][face], one face for a 2D texture, six for a
// cube map (+X, -X, +Y, -Y, +Z, -Z in the gl frame); every face of a level
// the same size, each level half the one before (rounded down, at least 1).
// Atomic, like write_image; "-" writes to standard output.
void write_gpu_texture(const std::string& path, const std::vector<std::vector<Image>>& levels,
                       const WriteOptions& opts);
// The same from images held elsewhere.
void write_gpu_texture(const std::string& path,
                       const std::vector<std::vector<const Image*>>& levels,
                       const WriteOptions& opts);

} // namespace texkit
