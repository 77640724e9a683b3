// A KTX2, KTX 1 or DDS file written as its levels come, band by band: each
// level's place is known from the sizes, so each band's blocks are put
// there as they are encoded and neither the float levels nor the encoded
// chain is held (with Zstandard, a level's blocks are gathered and
// compressed at its end, and the compressed levels written at finish()).
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "texkit/core/image.h"
#include "texkit/io/options.h"

#include "gpu/gpu_container.h"

namespace texkit::detail {

class OutputFile;

class GpuTextureFile {
public:
    // `top_faces`: level 0's faces (one, or six for a cube map), whose
    // pixels are read only when the options leave the format to the
    // content (choose_gpu_format); `sizes`: every level's face size.
    GpuTextureFile(const std::string& path, const std::vector<const Image*>& top_faces,
                   const std::vector<std::pair<int, int>>& sizes, const WriteOptions& opts);
    ~GpuTextureFile();
    GpuTextureFile(const GpuTextureFile&)            = delete;
    GpuTextureFile& operator=(const GpuTextureFile&) = delete;

    const GpuFormat& format() const { return *t_.format; }
    // Rows [y0, y0 + band.height) of face `face` of `level`, in linear
    // light (or data); y0 a multiple of the format's block height (ASTC:
    // the whole face at once). Levels in order, each face's bands top down.
    void write_band(int level, int face, int y0, const Image& band);
    // Completes the file; it appears, atomically.
    void finish();

private:
    void put(const uint8_t* p, std::size_t n, uint64_t at);
    void open_file();
    void end_level(); // zstd: compress the gathered level
    std::string path_;
    WriteOptions opts_;
    std::vector<std::pair<int, int>> sizes_;
    GpuTexture t_;
    std::string why_; // the format's reason, for the note
    bool recode_ = false, ktx1_ = false, ktx2_ = false;
    ContainerLayout layout_;
    std::unique_ptr<OutputFile> file_;
    int fd_    = -1;
    int level_ = 0;                            // the level being written
    std::vector<uint8_t> gathered_;            // zstd: its blocks so far
    std::vector<std::vector<uint8_t>> packed_; // zstd: the compressed levels
};

} // namespace texkit::detail
