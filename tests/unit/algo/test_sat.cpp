#include <array>
#include <cmath>
#include <cstring>
#include <vector>

#include <gtest/gtest.h>

#include "texkit/algo/mip/pyramid.h"
#include "texkit/algo/mip/sat.h"
#include "texkit/core/error.h"
#include "texkit/core/parallel.h"

#include "test_util.h"

using namespace texkit;

namespace {

// An 8/16-bit image as read: code values normalised.
Image codes(int w, int h, int c, DataFormat f, uint32_t seed)
{
    Image img   = texkit_test::random_image(w, h, c, seed);
    double maxc = f == DataFormat::uint16 ? 65535.0 : 255.0;
    for (float& v : img.pixels)
        v = float(std::round(v * maxc) / maxc);
    img.source_format = f;
    img.colorspace    = "data";
    return img;
}

double brute_box(const Image& img, int x0, int y0, int x1, int y1, int c, double scale)
{
    double s = 0;
    for (int y = y0; y <= y1; ++y)
        for (int x = x0; x <= x1; ++x)
            s += scale == 1.0 ? double(img.at(x, y)[c]) : std::round(img.at(x, y)[c] * scale);
    return s;
}

} // namespace

TEST(Sat, Uint32BoxSumsAreExactEvenWhereTheTableOverflows)
{
    // 16-bit values near 65535 over 300x300 texels: the full sum is ~5.9e9,
    // past 2^32, so the table wraps; box sums below 2^32 stay exact.
    Image img = codes(300, 300, 1, DataFormat::uint16, 3);
    for (float& v : img.pixels)
        v = float(std::round((0.9 + 0.1 * v) * 65535.0) / 65535.0);
    SatOptions o;
    o.type            = SatType::uint32;
    o.offset_mean     = false;
    SummedAreaTable s = build_sat(img, o);
    EXPECT_LT(double(s.u32.back()), brute_box(img, 0, 0, 299, 299, 0, 65535.0));
    for (auto b : { std::array<int, 4> { 0, 0, 0, 0 },
                    { 10, 20, 60, 80 },
                    { 250, 250, 299, 299 },
                    { 0, 100, 299, 180 },
                    { 5, 0, 5, 299 } }) {
        double want = brute_box(img, b[0], b[1], b[2], b[3], 0, 65535.0);
        ASSERT_LT(want, 4294967296.0);
        EXPECT_EQ(s.box_sum(b[0], b[1], b[2], b[3], 0), want);
    }
    EXPECT_EQ(verify_sat(s, img, 2000).worst_relative, 0.0);
}

TEST(Sat, TablesAreInclusivePrefixSums)
{
    Image img = codes(7, 5, 2, DataFormat::uint8, 1);
    for (SatType t : { SatType::uint32, SatType::float32, SatType::float64 }) {
        SatOptions o;
        o.type            = t;
        o.offset_mean     = false;
        SummedAreaTable s = build_sat(img, o);
        double scale      = t == SatType::uint32 ? 255.0 : 1.0;
        for (int y = 0; y < 5; ++y)
            for (int x = 0; x < 7; ++x)
                for (int c = 0; c < 2; ++c)
                    EXPECT_NEAR(s.box_sum(0, 0, x, y, c), brute_box(img, 0, 0, x, y, c, scale),
                                1e-4);
    }
}

TEST(Sat, MeanOffsetKeepsFloatTablesPrecise)
{
    // A bright 1024x1024 image: without the offset the table reaches 7e5 and
    // a float's step there (0.06) swamps small boxes.
    Image img = texkit_test::random_image(1024, 1024, 1, 5);
    for (float& v : img.pixels)
        v = 0.6f + 0.1f * v;
    img.source_format = DataFormat::float32;
    SatOptions with, without;
    without.offset_mean = false;
    SummedAreaTable a   = build_sat(img, with);
    SummedAreaTable b   = build_sat(img, without);
    double worst_a = 0, worst_b = 0;
    for (int i = 0; i < 200; ++i) {
        int x = 900 + i % 50, y = 900 + i / 4;
        double want = brute_box(img, x, y, x + 3, y + 3, 0, 1.0);
        worst_a = std::max(worst_a, std::abs(a.box_sum(x, y, x + 3, y + 3, 0) - want) / want);
        worst_b = std::max(worst_b, std::abs(b.box_sum(x, y, x + 3, y + 3, 0) - want) / want);
    }
    EXPECT_LT(worst_a, 1e-4);
    EXPECT_GT(worst_b, 10 * worst_a);
    EXPECT_NEAR(a.offset[0], 0.65, 1e-3);
}

TEST(Sat, SquaresGiveTheBoxVariance)
{
    Image img         = texkit_test::random_image(16, 16, 1, 2);
    img.source_format = DataFormat::float32;
    SatOptions o;
    o.squared         = true;
    SummedAreaTable s = build_sat(img, o);
    ASSERT_EQ(s.channels, 2);
    EXPECT_EQ(s.channel_names[1], "sq.Y");
    // Variance over a box from the two tables equals the direct one.
    double n = 5 * 6, mean = brute_box(img, 2, 3, 6, 8, 0, 1.0) / n, var = 0;
    for (int y = 3; y <= 8; ++y)
        for (int x = 2; x <= 6; ++x)
            var += std::pow(img.at(x, y)[0] - mean, 2) / n;
    double m1 = s.box_sum(2, 3, 6, 8, 0) / n - s.offset[0]; // mean of offset values
    double m2 = s.box_sum(2, 3, 6, 8, 1) / n;               // mean of their squares
    EXPECT_NEAR(m2 - m1 * m1, var, 1e-5);
}

TEST(Sat, SameTableForAnyThreadCount)
{
    Image img         = texkit_test::random_image(700, 33, 3, 7);
    img.source_format = DataFormat::float32;
    set_threads(1);
    SummedAreaTable a = build_sat(img, {});
    set_threads(2);
    SummedAreaTable b = build_sat(img, {});
    set_threads(0);
    EXPECT_EQ(a.f32, b.f32);
}

TEST(Sat, Uint32NeedsIntegerInput)
{
    Image img         = texkit_test::random_image(4, 4, 1);
    img.source_format = DataFormat::float32;
    SatOptions o;
    o.type = SatType::uint32;
    EXPECT_THROW(build_sat(img, o), Error);
    EXPECT_THROW(parse_named(sat_type_names, "int64", "--type"), Error);
}

TEST(SatBuilder, BandsOfAnyHeightGiveBuildSatsTableByteForByte)
{
    // 600 columns: three chunks of columns, the last partial.
    const Image f   = texkit_test::random_image(600, 37, 3, 21);
    const Image u8  = codes(600, 37, 1, DataFormat::uint8, 22);
    const Image u16 = codes(600, 37, 4, DataFormat::uint16, 23);
    struct Case {
        const Image* img;
        SatType type;
        bool offset, squared;
    };
    const Case cases[] = {
        { &f, SatType::float32, true, false },   { &f, SatType::float32, false, true },
        { &f, SatType::float64, false, false },  { &u8, SatType::uint32, false, true },
        { &u16, SatType::uint32, false, false }, { &u16, SatType::float32, true, true },
    };
    for (const Case& k : cases) {
        SatOptions o;
        o.type                      = k.type;
        o.offset_mean               = k.offset;
        o.squared                   = k.squared;
        const SummedAreaTable whole = build_sat(*k.img, o);
        const void* want =
            k.type == SatType::uint32    ? static_cast<const void*>(whole.u32.data())
            : k.type == SatType::float32 ? static_cast<const void*>(whole.f32.data())
                                         : static_cast<const void*>(whole.f64.data());
        const std::size_t value = k.type == SatType::float64 ? 8 : 4;
        const std::size_t row   = std::size_t(k.img->width) * whole.channels * value;
        for (int band : { 1, 5, 16, 37 }) {
            SatBuilder b(*k.img, o, k.offset ? channel_means(*k.img) : std::vector<double>());
            EXPECT_EQ(b.offset(), whole.offset);
            EXPECT_EQ(b.channel_names(), whole.channel_names);
            std::vector<unsigned char> got;
            for (int y0 = 0; y0 < k.img->height; y0 += band) {
                const int rows = std::min(band, k.img->height - y0);
                Image part     = like(*k.img, k.img->width, rows);
                std::copy(k.img->row(y0), k.img->row(y0) + part.value_count(),
                          part.pixels.begin());
                std::vector<unsigned char> out(std::size_t(rows) * row);
                b.add_rows(part, out.data());
                got.insert(got.end(), out.begin(), out.end());
            }
            ASSERT_EQ(got.size(), row * k.img->height);
            EXPECT_EQ(std::memcmp(got.data(), want, got.size()), 0)
                << name_of(sat_type_names, k.type) << " in bands of " << band;
        }
    }
}
