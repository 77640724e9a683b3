// filter/area_table.h: texfilter's double-precision area tables, built from
// a texture or from mksat's uint32 table, against brute-force sums.
#include <cmath>
#include <cstdint>
#include <vector>

#include <gtest/gtest.h>

#include "texkit/algo/filter/area_table.h"
#include "texkit/core/error.h"

#include "test_util.h"

using namespace texkit;
using namespace texkit::tf;

namespace {

double table_at(const AreaTable& t, int x, int y, int c)
{
    return t.sums[(std::size_t(y) * std::size_t(t.width + 1) + std::size_t(x)) * t.channels
                  + std::size_t(c)];
}

} // namespace

TEST(AreaTable, EveryRectangleIsItsBruteForceSum)
{
    const Image img   = texkit_test::random_image(13, 9, 3, 4);
    const AreaTable t = area_table(img);
    ASSERT_EQ(t.sums.size(), std::size_t(14 * 10 * 3));
    for (int y0 = 0; y0 <= 9; ++y0)
        for (int y1 = y0; y1 <= 9; ++y1)
            for (int x0 = 0; x0 <= 13; x0 += 3)
                for (int x1 = x0; x1 <= 13; ++x1)
                    for (int c = 0; c < 3; ++c) {
                        double brute = 0;
                        for (int y = y0; y < y1; ++y)
                            for (int x = x0; x < x1; ++x)
                                brute += img.at(x, y)[c];
                        const double box = table_at(t, x1, y1, c) - table_at(t, x0, y1, c)
                                           - table_at(t, x1, y0, c) + table_at(t, x0, y0, c);
                        ASSERT_NEAR(box, brute, 1e-12);
                    }
}

TEST(AreaTable, PrefixRowIsTheRunningSum)
{
    const float row[] = { 1, 10, 2, 20, 3, 30, 4, 40 }; // 4 texels, 2 channels
    double out[10];
    prefix_row(row, 4, 2, out);
    const double want[] = { 0, 0, 1, 10, 3, 30, 6, 60, 10, 100 };
    for (int i = 0; i < 10; ++i)
        EXPECT_EQ(out[i], want[i]) << i;
}

TEST(AreaTable, Uint32TablesGiveTheTextureBackAndRefuseAnother)
{
    // mksat's uint32 table of 8-bit codes (inclusive sums, modulo 2^32):
    // the area table from it is the texture's own; a table of another
    // texture is refused.
    Image img(5, 4, 1);
    std::vector<uint32_t> codes(20);
    for (int i = 0; i < 20; ++i) {
        codes[std::size_t(i)]      = uint32_t((i * 37) % 256);
        img.pixels[std::size_t(i)] = float(codes[std::size_t(i)]) / 255.0f;
    }
    std::vector<uint32_t> table(20);
    for (int y = 0; y < 4; ++y)
        for (int x = 0; x < 5; ++x)
            table[std::size_t(y * 5 + x)] =
                codes[std::size_t(y * 5 + x)] + (x ? table[std::size_t(y * 5 + x - 1)] : 0)
                + (y ? table[std::size_t((y - 1) * 5 + x)] : 0)
                - (x && y ? table[std::size_t((y - 1) * 5 + x - 1)] : 0);
    const AreaTable from_file = area_table_from_uint32(table, 5, 4, 1, 255.0, img, "t.exr");
    const AreaTable built     = area_table(img);
    ASSERT_EQ(from_file.sums.size(), built.sums.size());
    for (std::size_t i = 0; i < built.sums.size(); ++i)
        ASSERT_NEAR(from_file.sums[i], built.sums[i], 1e-5) << i;
    Image other = img;
    other.pixels[7] += 10 / 255.0f;
    EXPECT_THROW(area_table_from_uint32(table, 5, 4, 1, 255.0, other, "t.exr"), Error);
}
