#include "exr/exr_chunk.h"

#include <cstring>
#include <new>
#include <stdexcept>

#include <libdeflate.h>

namespace texkit::detail {

void pack_chunk(const unsigned char* src, std::size_t src_stride, int width, int rows,
                int esize, const std::vector<int>& order, unsigned char* dst)
{
    const std::size_t C = order.size(), pixel = C * std::size_t(esize);
    for (int y = 0; y < rows; ++y) {
        const unsigned char* row = src + std::size_t(y) * src_stride;
        for (std::size_t k = 0; k < C; ++k) {
            const unsigned char* s = row + std::size_t(order[k]) * std::size_t(esize);
            if (esize == 4) { // x86 and ARM are little-endian, as EXR is
                for (int x = 0; x < width; ++x, s += pixel, dst += 4)
                    std::memcpy(dst, s, 4);
            } else {
                for (int x = 0; x < width; ++x, s += pixel, dst += 2)
                    std::memcpy(dst, s, 2);
            }
        }
    }
}

ZipEncoder::ZipEncoder(int level)
    : level_(effective_level(level)), compressor_(libdeflate_alloc_compressor(level_))
{
    if (!compressor_)
        throw std::bad_alloc();
}

ZipEncoder::~ZipEncoder()
{
    libdeflate_free_compressor(compressor_);
}

void ZipEncoder::encode(const unsigned char* packed, std::size_t n,
                        std::vector<unsigned char>& out)
{
    scratch_.resize(n);
    // Even bytes to the first half, odd bytes to the second: the high and
    // low bytes of each value apart, which compress better.
    unsigned char* even = scratch_.data();
    unsigned char* odd  = scratch_.data() + (n + 1) / 2;
    for (std::size_t i = 0; i + 1 < n; i += 2) {
        *even++ = packed[i];
        *odd++  = packed[i + 1];
    }
    if (n % 2)
        *even = packed[n - 1];
    // Each byte as its difference from the one before, offset by 128.
    unsigned char prev = n ? scratch_[0] : 0;
    for (std::size_t i = 1; i < n; ++i) {
        unsigned char cur = scratch_[i];
        scratch_[i]       = static_cast<unsigned char>(int(cur) - int(prev) + 128);
        prev              = cur;
    }
    // Only a result smaller than the packed bytes is worth keeping; a
    // bound of n - 1 makes libdeflate give up (return 0) otherwise.
    out.resize(n ? n - 1 : 0);
    std::size_t size = n > 1 ? libdeflate_zlib_compress(compressor_, scratch_.data(), n,
                                                        out.data(), out.size())
                             : 0;
    if (size == 0) {
        out.assign(packed, packed + n);
        return;
    }
    out.resize(size);
}

} // namespace texkit::detail
