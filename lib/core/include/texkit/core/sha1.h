// SHA-1 (FIPS 180-4), for the content hash texture files carry (maketx's
// "oiio:SHA-1", by which renderers share identical textures). Not for
// security.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>

namespace texkit {

class Sha1 {
public:
    void update(const void* data, std::size_t size);
    // The digest as 40 upper-case hexadecimal digits (as maketx writes it);
    // the hash is finished and must not be updated again.
    std::string hex_digest();

private:
    void block(const uint8_t* p);
    std::array<uint32_t, 5> h_ { 0x67452301u, 0xEFCDAB89u, 0x98BADCFEu, 0x10325476u,
                                 0xC3D2E1F0u };
    std::array<uint8_t, 64> buf_ {};
    std::size_t used_ = 0;
    uint64_t bytes_   = 0;
};

} // namespace texkit
