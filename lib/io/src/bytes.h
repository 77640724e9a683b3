// A little-endian byte buffer, as the containers texkit writes itself
// (KTX2, KTX 1, DDS, TIFF) lay out their headers.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace texkit::detail {

struct Bytes {
    std::vector<uint8_t> v;
    void u8(uint32_t x) { v.push_back(uint8_t(x)); }
    void u16(uint32_t x)
    {
        v.push_back(uint8_t(x));
        v.push_back(uint8_t(x >> 8));
    }
    void u32(uint32_t x)
    {
        for (int i = 0; i < 4; ++i)
            v.push_back(uint8_t(x >> (8 * i)));
    }
    void u64(uint64_t x)
    {
        u32(uint32_t(x));
        u32(uint32_t(x >> 32));
    }
    void put_u32(std::size_t at, uint32_t x)
    {
        for (int i = 0; i < 4; ++i)
            v[at + std::size_t(i)] = uint8_t(x >> (8 * i));
    }
    void put_u64(std::size_t at, uint64_t x)
    {
        put_u32(at, uint32_t(x));
        put_u32(at + 4, uint32_t(x >> 32));
    }
    void pad_to(std::size_t align)
    {
        while (v.size() % align)
            v.push_back(0);
    }
};

} // namespace texkit::detail
