#include <cmath>

#include <gtest/gtest.h>

#include "texkit/algo/mip/pyramid.h"

#include "test_util.h"

using namespace texkit;
using texkit_test::constant_image;
using texkit_test::random_image;

namespace {

const Filter all_filters[] = { Filter::box,    Filter::triangle, Filter::lanczos3,
                               Filter::kaiser, Filter::mitchell, Filter::catmull_rom };

// Independent reference for the exact box: integrate the piecewise-constant
// source over each output texel's footprint, one small area at a time.
double box_reference(const Image& src, int w, int h, int x, int y, int c)
{
    double sx = double(src.width) / w, sy = double(src.height) / h;
    double x0 = x * sx, x1 = (x + 1) * sx, y0 = y * sy, y1 = (y + 1) * sy;
    double sum = 0;
    for (int j = 0; j < src.height; ++j)
        for (int i = 0; i < src.width; ++i) {
            double ox = std::min<double>(x1, i + 1) - std::max<double>(x0, i);
            double oy = std::min<double>(y1, j + 1) - std::max<double>(y0, j);
            if (ox > 0 && oy > 0)
                sum += ox * oy * src.at(i, j)[c];
        }
    return sum / (sx * sy);
}

} // namespace

TEST(Pyramid, MipSizesFloorLikeMaketx)
{
    auto s                  = mip_sizes(1000, 1000);
    std::vector<int> expect = { 1000, 500, 250, 125, 62, 31, 15, 7, 3, 1 };
    ASSERT_EQ(s.size(), expect.size());
    for (std::size_t i = 0; i < s.size(); ++i) {
        EXPECT_EQ(s[i].first, expect[i]);
        EXPECT_EQ(s[i].second, expect[i]);
    }
    auto r = mip_sizes(8, 2); // rectangular: both axes halve until 1
    std::vector<std::pair<int, int>> er = { { 8, 2 }, { 4, 1 }, { 2, 1 }, { 1, 1 } };
    EXPECT_EQ(r, er);
}

TEST(Pyramid, BoxWeightsAreExactFractionalAreas)
{
    // 125 -> 62: each output texel covers 125/62 = 2.016 input texels.
    Resample1D r = make_resample(125, 62, Filter::box, Wrap::clamp);
    for (int i = 0; i < 62; ++i) {
        double sum = 0, covered = 0;
        for (int k = 0; k < r.count[i]; ++k) {
            sum += r.weight[r.offset[i] + k];
            covered += r.weight[r.offset[i] + k] * 125.0 / 62.0;
        }
        EXPECT_NEAR(sum, 1.0, 1e-15);
        EXPECT_NEAR(covered, 125.0 / 62.0, 1e-12);
        EXPECT_GE(r.count[i], 3) << "never a single bilinear tap";
    }
    // Output 0 covers [0, 2.016): texels 0 and 1 whole, 0.016 of texel 2.
    EXPECT_EQ(r.index[r.offset[0] + 2], 2);
    EXPECT_NEAR(r.weight[r.offset[0] + 2], (125.0 / 62.0 - 2.0) / (125.0 / 62.0), 1e-15);
}

TEST(Pyramid, BoxMatchesAreaIntegralOnOddSizes)
{
    Image src = random_image(13, 9, 2, 7);
    Image out = resample(src, 6, 4, Filter::box, {});
    for (int y = 0; y < 4; ++y)
        for (int x = 0; x < 6; ++x)
            for (int c = 0; c < 2; ++c)
                EXPECT_NEAR(out.at(x, y)[c], box_reference(src, 6, 4, x, y, c), 1e-6);
}

TEST(Pyramid, BoxKeepsTheMeanInEveryLevel)
{
    Image src              = random_image(125, 77, 3, 3);
    std::vector<double> m0 = channel_means(src);
    auto levels            = build_pyramid(src, {});
    ASSERT_EQ(levels.back().width, 1);
    ASSERT_EQ(levels.back().height, 1);
    for (const Image& l : levels) {
        std::vector<double> m = channel_means(l);
        for (int c = 0; c < 3; ++c)
            EXPECT_NEAR(m[c], m0[c], 2e-6) << l.width << "x" << l.height;
    }
}

TEST(Pyramid, ConstantStaysExactlyConstantForEveryFilterAndWrap)
{
    const float value = 0.3712f;
    for (Filter f : all_filters)
        for (Wrap w : { Wrap::clamp, Wrap::periodic, Wrap::mirror }) {
            PyramidOptions o;
            o.filter    = f;
            o.wrap      = { w, w };
            auto levels = build_pyramid(constant_image(37, 21, 3, value), o);
            for (const Image& l : levels)
                for (float v : l.pixels)
                    ASSERT_EQ(v, value)
                        << name_of(filter_names, f) << " " << name_of(wrap_names, w) << " "
                        << l.width << "x" << l.height;
        }
}

TEST(Pyramid, BlackWrapDarkensOnlyTheBorder)
{
    PyramidOptions o;
    o.filter        = Filter::triangle;
    o.wrap          = { Wrap::black, Wrap::black };
    auto levels     = build_pyramid(constant_image(16, 16, 1, 1.0f), o);
    const Image& l1 = levels[1]; // 8x8
    EXPECT_LT(l1.at(0, 0)[0], 1.0f);
    EXPECT_NEAR(l1.at(4, 4)[0], 1.0f, 1e-6);
    // The triangle at 2:1 has taps 1/8 3/8 3/8 1/8: the edge loses 1/8 per axis.
    EXPECT_NEAR(l1.at(0, 4)[0], 7.0 / 8.0, 1e-6);
}

TEST(Pyramid, PeriodicWrapTreatsTheImageAsATile)
{
    // A tile shifted by one texel, filtered periodically, gives the same
    // result shifted (by half a texel per level, so shift by 2 texels).
    Image src = random_image(16, 8, 1, 11);
    Image shifted(16, 8, 1);
    for (int y = 0; y < 8; ++y)
        for (int x = 0; x < 16; ++x)
            shifted.at((x + 2) % 16, y)[0] = src.at(x, y)[0];
    Wrap2D p { Wrap::periodic, Wrap::periodic };
    Image a = resample(src, 8, 4, Filter::lanczos3, p);
    Image b = resample(shifted, 8, 4, Filter::lanczos3, p);
    for (int y = 0; y < 4; ++y)
        for (int x = 0; x < 8; ++x)
            EXPECT_NEAR(b.at((x + 1) % 8, y)[0], a.at(x, y)[0], 1e-6);
}

TEST(Pyramid, FilterKernelsHaveTheirClosedForms)
{
    EXPECT_DOUBLE_EQ(filter_eval(Filter::lanczos3, 0.0), 1.0);
    EXPECT_NEAR(filter_eval(Filter::lanczos3, 1.0), 0.0, 1e-15);
    EXPECT_NEAR(filter_eval(Filter::catmull_rom, 1.0), 0.0, 1e-15);
    EXPECT_NEAR(filter_eval(Filter::catmull_rom, 0.0), 1.0, 1e-15);
    EXPECT_NEAR(filter_eval(Filter::mitchell, 0.0), 8.0 / 9.0, 1e-15);
    EXPECT_NEAR(filter_eval(Filter::mitchell, 1.0), 1.0 / 18.0, 1e-15);
    EXPECT_DOUBLE_EQ(filter_eval(Filter::triangle, 0.25), 0.75);
    EXPECT_NEAR(filter_eval(Filter::kaiser, 0.0), 1.0, 1e-15);
    EXPECT_EQ(filter_eval(Filter::kaiser, 3.0), 0.0);
    EXPECT_EQ(parse_named(filter_names, "catmull-rom", "filter"), Filter::catmull_rom);
}

TEST(Pyramid, NormalMapLevelsAreUnitWithToksvigAlpha)
{
    // Alternating columns tilted +-45 degrees in x: the mean normal is
    // (0, 0, cos 45) with length 0.7071, so level 1 is (0,0,1) and alpha
    // 1 - 0.7071.
    Image n(8, 8, 3);
    n.colorspace  = "data";
    const float s = std::sqrt(0.5f);
    for (int y = 0; y < 8; ++y)
        for (int x = 0; x < 8; ++x) {
            float* p = n.at(x, y);
            p[0]     = (x % 2) ? s : -s;
            p[1]     = 0;
            p[2]     = s;
        }
    auto levels = build_normal_pyramid(n, NormalEncoding::snorm, true, {});
    ASSERT_EQ(levels[0].channels, 4);
    EXPECT_NEAR(levels[0].at(3, 3)[3], 0.0f, 1e-6);
    for (std::size_t l = 1; l < levels.size(); ++l) {
        const float* p = levels[l].at(0, 0);
        EXPECT_NEAR(p[0], 0.0f, 1e-6);
        EXPECT_NEAR(p[2], 1.0f, 1e-6);
        EXPECT_NEAR(p[3], 1.0f - s, 1e-6);
    }
}

TEST(Pyramid, NormalMapUnormRoundTripsAFlatMap)
{
    Image n = constant_image(4, 4, 3, 0.5f);
    for (std::size_t p = 0; p < n.pixel_count(); ++p)
        n.pixels[p * 3 + 2] = 1.0f; // (0.5, 0.5, 1) = +z
    auto levels = build_normal_pyramid(n, NormalEncoding::unorm, false, {});
    for (const Image& l : levels)
        for (std::size_t p = 0; p < l.pixel_count(); ++p) {
            EXPECT_EQ(l.pixels[p * 3 + 0], 0.5f);
            EXPECT_EQ(l.pixels[p * 3 + 1], 0.5f);
            EXPECT_EQ(l.pixels[p * 3 + 2], 1.0f);
        }
}

TEST(Pyramid, WilliamsLayoutPlacesPlanesInQuadrants)
{
    Image src(4, 4, 3);
    for (std::size_t p = 0; p < src.pixel_count(); ++p) {
        src.pixels[p * 3 + 0] = 0.25f;
        src.pixels[p * 3 + 1] = 0.5f;
        src.pixels[p * 3 + 2] = 0.75f;
    }
    auto levels = build_pyramid(src, {});
    Image w     = williams_layout(levels);
    ASSERT_EQ(w.width, 8);
    ASSERT_EQ(w.height, 8);
    ASSERT_EQ(w.channels, 1);
    EXPECT_EQ(w.at(1, 1)[0], 0.25f); // R top-left
    EXPECT_EQ(w.at(5, 1)[0], 0.5f);  // G top-right
    EXPECT_EQ(w.at(1, 5)[0], 0.75f); // B bottom-left
    EXPECT_EQ(w.at(4, 4)[0], 0.25f); // level 1 R, in the bottom-right
    EXPECT_EQ(w.at(6, 4)[0], 0.5f);  // level 1 G
    EXPECT_EQ(w.at(4, 6)[0], 0.75f); // level 1 B
    EXPECT_EQ(w.at(6, 6)[0], 0.25f); // level 2 (1x1) R
    EXPECT_EQ(w.at(7, 7)[0], 0.0f);  // nothing below 1x1
}

// Every aspect ratio, square to 64:1 both ways (a 2:1 lat-long map wrote
// past the picture once its height reached 1): each level's planes land in
// its own block, whole and unclipped, and no two blocks overlap.
TEST(Pyramid, WilliamsLayoutHoldsEveryLevelAtAnyAspectRatio)
{
    for (int a = 1; a <= 64; ++a)
        for (bool wide : { true, false }) {
            int w = wide ? a : 1, h = wide ? 1 : a;
            if (a > 1 && a % 2 == 1 && a > 9)
                continue; // odd sizes beyond 9 add nothing the small ones miss
            Image src   = random_image(w * 3, h * 3, 3, uint32_t(a));
            auto levels = build_pyramid(src, {});
            Image out   = williams_layout(levels);
            std::vector<int> owner(out.pixel_count(), -1);
            int ox = 0, oy = 0;
            for (std::size_t l = 0; l < levels.size(); ++l) {
                const Image& lv = levels[l];
                int qx[3] = { 0, lv.width, 0 }, qy[3] = { 0, 0, lv.height };
                for (int p = 0; p < 3; ++p)
                    for (int y = 0; y < lv.height; ++y)
                        for (int x = 0; x < lv.width; ++x) {
                            int X = ox + qx[p] + x, Y = oy + qy[p] + y;
                            ASSERT_LT(X, out.width) << w * 3 << "x" << h * 3 << " level " << l;
                            ASSERT_LT(Y, out.height) << w * 3 << "x" << h * 3 << " level " << l;
                            int& o = owner[std::size_t(Y) * out.width + X];
                            ASSERT_EQ(o, -1) << "blocks overlap at " << X << "," << Y;
                            o = int(l);
                            ASSERT_EQ(out.at(X, Y)[0], lv.at(x, y)[p]);
                        }
                ox += lv.width;
                oy += lv.height;
            }
        }
}

TEST(Pyramid, RowResamplerEqualsResampleForEveryFilterAndWrap)
{
    Image src = random_image(23, 19, 2, 5);
    for (Filter f : all_filters)
        for (Wrap w : { Wrap::black, Wrap::clamp, Wrap::periodic, Wrap::mirror }) {
            Wrap2D wrap { w, w };
            Image ref = resample(src, 11, 9, f, wrap);
            RowResampler r(src, 23, 19, 11, 9, f, wrap);
            for (int y0 = 0; y0 < 19; y0 += 7) { // bands of 7 rows
                int rows = std::min(7, 19 - y0);
                Image band(23, rows, 2);
                std::copy(src.row(y0), src.row(y0) + band.value_count(), band.pixels.begin());
                r.add_rows(y0, band);
                for (int y = 0; y < r.rows_ready(); ++y)
                    for (int x = 0; x < 11; ++x)
                        ASSERT_EQ(r.partial().at(x, y)[0], ref.at(x, y)[0]);
            }
            EXPECT_EQ(r.rows_ready(), 9);
            Image out = r.finish();
            EXPECT_EQ(out.pixels, ref.pixels)
                << name_of(filter_names, f) << " " << name_of(wrap_names, w);
        }
}
