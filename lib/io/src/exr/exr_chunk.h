// OpenEXR chunks encoded by texkit: the pixel layout of a chunk and its
// ZIP compression, done with libdeflate.
//
// Why: OpenEXR 3.1 (Debian 12) compresses ZIP chunks with zlib, which runs
// at about 55 MB/s per core on float texels; perf put 78% of mkmip's time
// in zlib. libdeflate writes the same zlib streams about twice as fast
// (OpenEXR 3.2 moved to it for that reason). Files stay standard ZIP EXRs:
// any OpenEXR reads them.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

struct libdeflate_compressor;

namespace texkit::detail {

// Lays out a rectangle of interleaved pixels (`channels` values of `esize`
// bytes each, rows `src_stride` bytes apart) the way an EXR chunk stores
// it: row by row, each row channel by channel in the file's channel order
// (`order[k]` = the interleaved index of the file's k-th channel), values
// little-endian. `dst` holds width * rows * channels * esize bytes.
void pack_chunk(const unsigned char* src, std::size_t src_stride, int width, int rows,
                int esize, const std::vector<int>& order, unsigned char* dst);

// OpenEXR's ZIP encoding of a packed chunk: bytes split into even and odd
// halves, then differences of neighbours (+128), then one zlib stream.
// When that is not smaller than the packed bytes, the chunk is stored as
// packed (as OpenEXR does; readers tell by the size).
class ZipEncoder {
public:
    // `level`: zlib's scale (0-9), -1 for zlib's default (6).
    explicit ZipEncoder(int level);
    ~ZipEncoder();
    ZipEncoder(const ZipEncoder&)            = delete;
    ZipEncoder& operator=(const ZipEncoder&) = delete;
    int level() const { return level_; }
    static int effective_level(int level) { return level < 0 ? 6 : level > 9 ? 9 : level; }
    // Encodes `n` packed bytes into `out` (resized to the chunk's size).
    void encode(const unsigned char* packed, std::size_t n, std::vector<unsigned char>& out);

private:
    int level_;
    libdeflate_compressor* compressor_;
    std::vector<unsigned char> scratch_;
};

} // namespace texkit::detail
