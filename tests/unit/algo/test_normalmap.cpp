#include <cmath>

#include <gtest/gtest.h>

#include "texkit/algo/bump/normalmap.h"
#include "texkit/core/error.h"

#include "test_util.h"

using namespace texkit;

namespace {

const Kernel all_kernels[] = { Kernel::central, Kernel::sobel, Kernel::scharr,
                               Kernel::prewitt, Kernel::k5x5,  Kernel::k7x7 };

Image field(int w, int h, double (*f)(double x, double y))
{
    Image img(w, h, 1);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x)
            *img.at(x, y) = float(f(x, y));
    return img;
}

const double pi = 3.14159265358979323846;

} // namespace

TEST(NormalMap, EveryKernelHasUnitGainOnARamp)
{
    Image ramp = field(32, 24, [](double x, double y) { return 0.01 * x - 0.02 * y; });
    for (Kernel k : all_kernels)
        for (Wrap w : { Wrap::clamp, Wrap::mirror }) {
            Image g = height_gradient(ramp, k, { w, w });
            for (int y = 4; y < 20; ++y)
                for (int x = 4; x < 28; ++x) {
                    EXPECT_NEAR(g.at(x, y)[0], 0.01, 1e-7);
                    EXPECT_NEAR(g.at(x, y)[1], -0.02, 1e-7);
                }
        }
}

TEST(NormalMap, SineMatchesTheDiscreteClosedForm)
{
    // h = A sin(2 pi x / P): the central difference is A cos(2 pi x/P) sin(2 pi/P),
    // and so is unit-gain Sobel (its smoothing across is a no-op here).
    const double A = 0.7, P = 16, s = 3.0;
    Image hx = field(64, 8, [](double x, double) { return 0.7 * std::sin(2 * pi * x / 16); });
    Image hy = field(8, 64, [](double, double y) { return 0.7 * std::sin(2 * pi * y / 16); });
    for (Kernel k : { Kernel::central, Kernel::sobel })
        for (NormalConvention conv : { NormalConvention::opengl, NormalConvention::directx }) {
            HeightToNormal o;
            o.kernel     = k;
            o.scale      = s;
            o.wrap       = { Wrap::periodic, Wrap::periodic }; // P divides 64
            o.convention = conv;
            Image nx     = height_to_normals(hx, o);
            Image ny     = height_to_normals(hy, o);
            for (int i = 0; i < 64; ++i) {
                double d   = -s * A * std::cos(2 * pi * i / P) * std::sin(2 * pi / P);
                double len = std::sqrt(1 + d * d);
                EXPECT_NEAR(nx.at(i, 3)[0], d / len, 1e-5) << i;
                EXPECT_NEAR(nx.at(i, 3)[1], 0.0, 1e-6);
                EXPECT_NEAR(nx.at(i, 3)[2], 1 / len, 1e-5);
                // y down the rows: OpenGL green = +s dB/dy_down = -d.
                double g = conv == NormalConvention::opengl ? -d : d;
                EXPECT_NEAR(ny.at(3, i)[1], g / len, 1e-5) << i;
                EXPECT_NEAR(ny.at(3, i)[0], 0.0, 1e-6);
            }
        }
}

TEST(NormalMap, PlaneGivesConstantNormals)
{
    Image plane = field(20, 20, [](double x, double y) { return 0.3 * x + 0.1 * y + 2; });
    HeightToNormal o;
    o.kernel   = Kernel::k7x7;
    Image n    = height_to_normals(plane, o);
    double len = std::sqrt(0.09 + 0.01 + 1);
    for (int y = 3; y < 17; ++y)
        for (int x = 3; x < 17; ++x) {
            EXPECT_NEAR(n.at(x, y)[0], -0.3 / len, 1e-6);
            EXPECT_NEAR(n.at(x, y)[1], 0.1 / len, 1e-6);
            EXPECT_NEAR(n.at(x, y)[2], 1 / len, 1e-6);
        }
}

TEST(NormalMap, HeightFallingTowardTheTopMakesOpenGLGreenPositive)
{
    // Height increases down the rows, i.e. falls toward the top: the surface
    // faces the top of the image, which is +green in OpenGL.
    Image h = field(8, 8, [](double, double y) { return 0.1 * y; });
    HeightToNormal o;
    EXPECT_GT(height_to_normals(h, o).at(4, 4)[1], 0.0f);
    o.convention = NormalConvention::directx;
    EXPECT_LT(height_to_normals(h, o).at(4, 4)[1], 0.0f);
    o.convention = NormalConvention::opengl;
    o.invert     = true;
    EXPECT_LT(height_to_normals(h, o).at(4, 4)[1], 0.0f);
}

TEST(NormalMap, WrapModesAtTheBorder)
{
    Image h  = field(8, 1, [](double x, double) { return x * x; });
    Image gc = height_gradient(h, Kernel::central, { Wrap::clamp, Wrap::clamp });
    EXPECT_FLOAT_EQ(gc.at(0, 0)[0], 0.5f); // (h1 - h0) / 2
    Image gm = height_gradient(h, Kernel::central, { Wrap::mirror, Wrap::mirror });
    EXPECT_FLOAT_EQ(gm.at(0, 0)[0], 0.5f); // mirror repeats the edge: same
    Image gp = height_gradient(h, Kernel::central, { Wrap::periodic, Wrap::periodic });
    EXPECT_FLOAT_EQ(gp.at(0, 0)[0], (1.0f - 49.0f) / 2); // (h1 - h7) / 2
    EXPECT_FLOAT_EQ(gp.at(7, 0)[0], (0.0f - 36.0f) / 2); // (h0 - h6) / 2
    EXPECT_THROW(height_gradient(h, Kernel::central, { Wrap::black, Wrap::black }), Error);
}

TEST(NormalMap, SlopesHoldTheirMoments)
{
    Image h = texkit_test::random_image(16, 16, 1, 3);
    HeightToNormal o;
    o.kernel = Kernel::sobel;
    o.scale  = 2;
    Image s  = bump_slopes(h, o);
    ASSERT_EQ(s.channels, 6);
    for (std::size_t i = 0; i < s.pixel_count(); ++i) {
        const float* p = &s.pixels[6 * i];
        EXPECT_FLOAT_EQ(p[0], 2 * h.pixels[i]);
        EXPECT_NEAR(p[3], p[1] * p[1], 1e-6);
        EXPECT_NEAR(p[4], p[2] * p[2], 1e-6);
        EXPECT_NEAR(p[5], p[1] * p[2], 1e-6);
    }
}

TEST(NormalMap, IntegrabilityCatchesAFlippedGreen)
{
    Image h = field(64, 64, [](double x, double y) {
        return std::sin(x * 0.3) * std::cos(y * 0.2) + 0.01 * x * y;
    });
    HeightToNormal o;
    o.scale = 4;
    Image n = height_to_normals(h, o);
    auto r  = check_integrability(n, {});
    EXPECT_LT(r.mean_abs_curl, 0.05 * r.mean_abs_slope);
    EXPECT_GT(r.mean_abs_curl_flipped, 5 * r.mean_abs_curl);
}

TEST(NormalMap, HeightChannelSelection)
{
    Image rgb(2, 1, 3);
    rgb.pixels = { 1, 0, 0, 0, 1, 0 };
    EXPECT_NEAR(extract_height(rgb, HeightChannel::automatic).pixels[0], 0.2126, 1e-6);
    EXPECT_NEAR(extract_height(rgb, HeightChannel::average).pixels[1], 1 / 3.0, 1e-6);
    EXPECT_EQ(extract_height(rgb, HeightChannel::g).pixels[1], 1.0f);
    EXPECT_THROW(extract_height(rgb, HeightChannel::a), Error);
    EXPECT_EQ(parse_named(kernel_names, "5x5", "kernel"), Kernel::k5x5);
    EXPECT_THROW(parse_named(kernel_names, "laplace", "kernel"), Error);
}

TEST(NormalMap, StreamInBandsEqualsTheWholeImage)
{
    // Every band height, from one row, down maps smaller than the kernel:
    // the rows held around a band (and a periodic wrap's first and last
    // rows) must give the whole-image texels exactly.
    const Wrap wraps[]                = { Wrap::clamp, Wrap::periodic, Wrap::mirror };
    const std::pair<int, int> sizes[] = { { 1, 1 }, { 5, 3 }, { 7, 1 }, { 3, 20 }, { 17, 13 } };
    for (auto [w, h] : sizes) {
        Image img = texkit_test::random_image(w, h, 3, uint32_t(w * 31 + h));
        for (Kernel k : all_kernels)
            for (Wrap wt : wraps)
                for (int kind = 0; kind < 3; ++kind) {
                    HeightToNormal o;
                    o.kernel  = k;
                    o.wrap    = { Wrap::mirror, wt };
                    o.scale   = 3;
                    o.channel = kind == 2 ? HeightChannel::r : HeightChannel::luminance;
                    NormalMapOutput out { NormalMapOutput::Kind(kind), kind == 0, false };
                    Image src = img;
                    if (kind == 2) { // the gradient takes one channel
                        src = extract_height(img, HeightChannel::g);
                    }
                    const Image whole = kind == 0   ? height_to_normals(src, o, true)
                                        : kind == 1 ? bump_slopes(src, o)
                                                    : height_gradient(src, k, o.wrap);
                    for (int rows : { 1, 2, 4, 7 }) {
                        SCOPED_TRACE(std::to_string(w) + "x" + std::to_string(h) + " kernel "
                                     + std::to_string(int(k)) + " wrap "
                                     + std::to_string(int(wt)) + " kind " + std::to_string(kind)
                                     + " bands of " + std::to_string(rows));
                        NormalMapStream s(src, o, out);
                        if (int t = s.last_rows_needed()) {
                            Image last(w, t, src.channels);
                            std::copy(src.row(h - t), src.row(h - t) + last.value_count(),
                                      last.pixels.begin());
                            s.give_last_rows(last);
                        }
                        std::vector<float> got;
                        for (int y0 = 0; y0 < h; y0 += rows) {
                            Image band(w, std::min(rows, h - y0), src.channels);
                            std::copy(src.row(y0), src.row(y0) + band.value_count(),
                                      band.pixels.begin());
                            Image o_band = s.push(band);
                            EXPECT_EQ(o_band.channels, whole.channels);
                            got.insert(got.end(), o_band.pixels.begin(), o_band.pixels.end());
                        }
                        EXPECT_TRUE(
                            got.size() == whole.pixels.size()
                            && std::equal(got.begin(), got.end(), whole.pixels.begin()));
                    }
                }
    }
}
