// SHA-1 against FIPS 180's examples; byte-by-byte and whole updates agree.
#include <string>

#include <gtest/gtest.h>

#include "texkit/core/sha1.h"

namespace {

std::string sha1_of(const std::string& s)
{
    texkit::Sha1 h;
    h.update(s.data(), s.size());
    return h.hex_digest();
}

TEST(Sha1, FipsExamples)
{
    EXPECT_EQ(sha1_of(""), "DA39A3EE5E6B4B0D3255BFEF95601890AFD80709");
    EXPECT_EQ(sha1_of("abc"), "A9993E364706816ABA3E25717850C26C9CD0D89D");
    EXPECT_EQ(sha1_of("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq"),
              "84983E441C3BD26EBAAE4AA1F95129E5E54670F1");
    EXPECT_EQ(sha1_of(std::string(1000000, 'a')), "34AA973CD4C4DAA4F61EEB2BDBAD27316534016F");
}

TEST(Sha1, PiecesGiveTheWholesHash)
{
    std::string s;
    for (int i = 0; i < 1000; ++i)
        s += char(i * 37 + 11);
    for (std::size_t piece : { 1, 7, 63, 64, 65, 200 }) {
        texkit::Sha1 h;
        for (std::size_t at = 0; at < s.size(); at += piece)
            h.update(s.data() + at, std::min(piece, s.size() - at));
        EXPECT_EQ(h.hex_digest(), sha1_of(s)) << "pieces of " << piece;
    }
}

} // namespace
