// The bytes of KTX2 and DDS files, from encoded levels.
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "texkit/algo/gpu/gpu_format.h"

namespace texkit::detail {

struct GpuTexture {
    const GpuFormat* format = nullptr;
    int width = 0, height = 0;
    int faces = 1; // 1, or 6 for a cube map
    // Data (heights, normals, roughness): KTX2's DFD says no colour
    // primaries (KHR_DF_PRIMARIES_UNSPECIFIED) instead of BT.709.
    bool data          = false;
    bool premultiplied = false; // the DFD's KHR_DF_FLAG_ALPHA_PREMULTIPLIED
    // Alpha below 1 somewhere: UASTC's DFD says RGBA (else RGB, and a
    // transcoder may pick a format without alpha).
    bool alpha = true;
    // levels[l][face]: each level's blocks, level 0 the largest.
    std::vector<std::vector<std::vector<uint8_t>>> levels;
    // KTX2 key/value data (sorted here by key); DDS has no place for it.
    std::vector<std::pair<std::string, std::string>> keys;
    // KTX2 Zstandard supercompression: each level's compressed length (its
    // faces compressed together, as the specification has it); empty: none.
    std::vector<uint64_t> zstd_lengths;
};

// Where each level's faces go in a container: the header (everything
// before the first level), levels[l][face]'s offset, and the file's size.
// Made from the sizes alone (t.levels may be empty), so a writer can put
// each level in place as it is encoded, never holding the whole file.
struct ContainerLayout {
    std::vector<uint8_t> header;
    std::vector<std::vector<uint64_t>> offsets;
    uint64_t size = 0;
    // Bytes between the levels (KTX 1's imageSize words), at their offsets.
    std::vector<std::pair<uint64_t, std::vector<uint8_t>>> between;
};
// `levels`: how many MIP levels t has (t.levels may be empty).
ContainerLayout ktx2_layout(const GpuTexture& t, int levels);
ContainerLayout dds_layout(const GpuTexture& t, int levels);
// KTX 1.1 (Filament's loaders, cmgen --format=ktx): the GL enums of the
// format (a usage Error for one it has none of), key/values, then per
// level its imageSize and faces, largest first.
ContainerLayout ktx1_layout(const GpuTexture& t, int levels);
// The GL enums KTX 1 names a format by: glType, glTypeSize, glFormat
// (0, 1, 0 for compressed formats), glInternalFormat, glBaseInternalFormat;
// false when KTX 1 has no name for it here.
bool ktx1_gl_format(const GpuFormat& f, uint32_t (&gl)[5]);

// KTX 2.0: header, level index, data format descriptor, key/values, then
// the levels, smallest first, each aligned to lcm(block bytes, 4); with
// zstd_lengths, scheme 2, bytesPlane0 0 and the levels unaligned, each
// level's faces one blob at offsets[l][0].
std::vector<uint8_t> ktx2_bytes(const GpuTexture& t);
// The KTX2 data format descriptor of a format (dfdTotalSize first).
std::vector<uint32_t> ktx2_dfd(const GpuFormat& f, bool data = false,
                               bool premultiplied = false, bool alpha = true);
// DDS: "DDS ", the 124-byte header, the DX10 header unless the legacy one
// names the format (DXT1, DXT5, ATI1, ATI2, 32-bit RGBA masks); then each
// face's levels, largest first. Throws Error for a format DDS cannot hold.
std::vector<uint8_t> dds_bytes(const GpuTexture& t);
std::vector<uint8_t> ktx1_bytes(const GpuTexture& t);

} // namespace texkit::detail
