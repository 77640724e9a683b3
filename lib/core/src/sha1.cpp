#include "texkit/core/sha1.h"

#include <algorithm>
#include <cstring>

namespace texkit {

namespace {
uint32_t rotl(uint32_t x, int n)
{
    return (x << n) | (x >> (32 - n));
}
} // namespace

void Sha1::block(const uint8_t* p)
{
    uint32_t w[80];
    for (int i = 0; i < 16; ++i)
        w[i] = uint32_t(p[4 * i]) << 24 | uint32_t(p[4 * i + 1]) << 16
               | uint32_t(p[4 * i + 2]) << 8 | uint32_t(p[4 * i + 3]);
    for (int i = 16; i < 80; ++i)
        w[i] = rotl(w[i - 3] ^ w[i - 8] ^ w[i - 14] ^ w[i - 16], 1);
    uint32_t a = h_[0], b = h_[1], c = h_[2], d = h_[3], e = h_[4];
    for (int i = 0; i < 80; ++i) {
        uint32_t f, k;
        if (i < 20)
            f = (b & c) | (~b & d), k = 0x5A827999u;
        else if (i < 40)
            f = b ^ c ^ d, k = 0x6ED9EBA1u;
        else if (i < 60)
            f = (b & c) | (b & d) | (c & d), k = 0x8F1BBCDCu;
        else
            f = b ^ c ^ d, k = 0xCA62C1D6u;
        const uint32_t t = rotl(a, 5) + f + e + k + w[i];
        e = d, d = c, c = rotl(b, 30), b = a, a = t;
    }
    h_[0] += a, h_[1] += b, h_[2] += c, h_[3] += d, h_[4] += e;
}

void Sha1::update(const void* data, std::size_t size)
{
    const auto* p = static_cast<const uint8_t*>(data);
    bytes_ += size;
    while (size > 0) {
        if (used_ == 0 && size >= 64) { // whole blocks straight from the input
            block(p);
            p += 64, size -= 64;
            continue;
        }
        const std::size_t n = std::min(size, 64 - used_);
        std::memcpy(buf_.data() + used_, p, n);
        used_ += n, p += n, size -= n;
        if (used_ == 64) {
            block(buf_.data());
            used_ = 0;
        }
    }
}

std::string Sha1::hex_digest()
{
    const uint64_t bits = bytes_ * 8;
    const uint8_t one = 0x80, zero = 0;
    update(&one, 1);
    while (used_ != 56)
        update(&zero, 1);
    uint8_t len[8];
    for (int i = 0; i < 8; ++i)
        len[i] = uint8_t(bits >> (56 - 8 * i));
    update(len, 8);
    static const char* digits = "0123456789ABCDEF";
    std::string out;
    for (uint32_t v : h_)
        for (int s = 28; s >= 0; s -= 4)
            out += digits[(v >> s) & 15];
    return out;
}

} // namespace texkit
