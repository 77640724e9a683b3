#include <cmath>
#include <cstring>

#include <gtest/gtest.h>

#include "texkit/algo/filter/texfilter.h"
#include "texkit/algo/mip/pyramid.h"
#include "texkit/algo/mip/sat.h"
#include "texkit/core/error.h"
#include "texkit/core/parallel.h"

#include "test_util.h"

using namespace texkit;
using namespace texkit::tf;

namespace {

// A value of the wrapped, box-reconstructed texture at real position (u, v).
float texel_at(const Image& img, double u, double v, Wrap2D w, int c)
{
    int x = wrap_index(int(std::floor(u)), img.width, w.s);
    int y = wrap_index(int(std::floor(v)), img.height, w.t);
    return x < 0 || y < 0 ? 0.0f : img.at(x, y)[c];
}

bool inside(const Footprint& f, double u, double v)
{
    // Convex polygon, either orientation: the same side of every edge.
    int sign = 0;
    for (int k = 0; k < f.corners; ++k) {
        Vec2 a = f.polygon[k], b = f.polygon[(k + 1) % f.corners];
        double cr = (b.x - a.x) * (v - a.y) - (b.y - a.y) * (u - a.x);
        int s     = cr > 0 ? 1 : cr < 0 ? -1 : 0;
        if (s && sign && s != sign)
            return false;
        if (s)
            sign = s;
    }
    return true;
}

// The brute-force area-weighted mean: N x N points per texel over the
// polygon's bounding box.
double brute_exact(const Image& img, const Footprint& f, Wrap2D w, int c, int n)
{
    const Bounds b = bounds(f);
    double sum = 0, count = 0;
    for (double j = std::floor(b.v0); j < b.v1; ++j)
        for (double i = std::floor(b.u0); i < b.u1; ++i)
            for (int b = 0; b < n; ++b)
                for (int a = 0; a < n; ++a) {
                    double u = i + (a + 0.5) / n, v = j + (b + 0.5) / n;
                    if (!inside(f, u, v))
                        continue;
                    sum += texel_at(img, u, v, w, c);
                    count += 1;
                }
    return sum / count;
}

Footprint quad_footprint(std::initializer_list<Vec2> pts)
{
    Footprint f;
    for (Vec2 p : pts)
        f.polygon[f.corners++] = p;
    double cx = 0, cy = 0;
    for (int k = 0; k < f.corners; ++k) {
        cx += f.polygon[k].x / f.corners;
        cy += f.polygon[k].y / f.corners;
    }
    f.centre   = { cx, cy };
    f.coverage = 1;
    f.dudx = f.dvdy = 1;
    return f;
}

const Wrap2D all_wraps[] = { { Wrap::black, Wrap::black },
                             { Wrap::clamp, Wrap::clamp },
                             { Wrap::periodic, Wrap::periodic },
                             { Wrap::mirror, Wrap::mirror },
                             { Wrap::periodic, Wrap::black } };

} // namespace

TEST(ExactFilter, EqualsABruteForceAreaAverageOnEveryWrap)
{
    Image img = texkit_test::random_image(7, 5, 2, 3);
    Texture tex({ img }, {});
    const std::vector<Footprint> cases = {
        quad_footprint({ { 0.3, 0.2 }, { 5.9, 1.1 }, { 6.4, 4.7 }, { -0.6, 3.9 } }),
        quad_footprint({ { -3.2, -1.5 }, { 9.1, 0.4 }, { 12.5, 8.8 } }),
        quad_footprint({ { 2.25, 1.5 }, { 3.75, 1.5 }, { 3.75, 2.0 }, { 2.25, 2.0 } }),
        quad_footprint({ { -10.3, 2.1 }, { -2.2, -6.6 }, { 4.4, 3.3 }, { -3.3, 9.9 } }),
    };
    for (Wrap2D w : all_wraps) {
        Texture t({ img }, w);
        t.prepare(FilterKind::exact);
        for (const Footprint& f : cases) {
            float out[2];
            t.exact(f, out);
            for (int c = 0; c < 2; ++c)
                EXPECT_NEAR(out[c], brute_exact(img, f, w, c, 64), 2e-3)
                    << name_of(wrap_names, w.s) << "/" << name_of(wrap_names, w.t)
                    << " corner0 " << f.polygon[0].x;
        }
    }
}

TEST(ExactFilter, UnboundedFootprintsTakeTheLimit)
{
    Image img   = texkit_test::random_image(8, 8, 1, 9);
    Footprint f = quad_footprint({ { 0, 0 }, { 1, 0 }, { 1, 1 } });
    f.unbounded = true;
    float out[1];
    Texture tiled({ img }, { Wrap::periodic, Wrap::periodic });
    tiled.prepare(FilterKind::exact);
    tiled.exact(f, out);
    EXPECT_NEAR(out[0], channel_means(img)[0], 1e-6);
    Texture black({ img }, { Wrap::periodic, Wrap::black });
    black.prepare(FilterKind::exact);
    black.exact(f, out);
    EXPECT_EQ(out[0], 0.0f);
}

TEST(BoxFilter, AveragesTheTexelsWhoseCentresThePreImageHolds)
{
    Image img   = texkit_test::random_image(9, 6, 1, 4);
    Footprint f = quad_footprint({ { 0.7, 0.2 }, { 7.1, 1.4 }, { 8.3, 5.2 }, { 1.2, 4.1 } });
    for (Wrap2D w : all_wraps) {
        Texture t({ img }, w);
        t.prepare(FilterKind::box);
        double sum = 0;
        int n      = 0;
        for (int j = -2; j < 10; ++j)
            for (int i = -2; i < 12; ++i)
                if (inside(f, i + 0.5, j + 0.5)) {
                    sum += texel_at(img, i + 0.5, j + 0.5, w, 0);
                    ++n;
                }
        float out[1];
        t.box(f, out);
        EXPECT_NEAR(out[0], sum / n, 1e-6) << name_of(wrap_names, w.s);
    }
}

TEST(SatFilter, IsTheExactMeanOverTheBoundingRectangleOnEveryWrap)
{
    Image img = texkit_test::random_image(6, 5, 3, 5);
    // Rectangles reaching far outside the texture, so wraps repeat.
    const std::vector<Footprint> cases = {
        quad_footprint({ { 0.5, 0.5 }, { 4.25, 0.5 }, { 4.25, 3.75 }, { 0.5, 3.75 } }),
        quad_footprint({ { -13.3, -2.6 }, { 17.7, -2.6 }, { 17.7, 11.1 }, { -13.3, 11.1 } }),
        quad_footprint({ { 2.2, -7.5 }, { 2.9, -7.5 }, { 2.9, -6.1 } }),
    };
    for (Wrap2D w : all_wraps) {
        Texture t({ img }, w);
        t.prepare(FilterKind::sat);
        for (Footprint f : cases) {
            // Brute force over the bounding rectangle.
            const Bounds b = bounds(f);
            Footprint rect = quad_footprint(
                { { b.u0, b.v0 }, { b.u1, b.v0 }, { b.u1, b.v1 }, { b.u0, b.v1 } });
            float out[3];
            t.sat(f, out);
            for (int c = 0; c < 3; ++c)
                EXPECT_NEAR(out[c], brute_exact(img, rect, w, c, 40), 2e-3)
                    << name_of(wrap_names, w.s) << " " << b.u0;
        }
    }
}

TEST(SatFilter, ReadsMksatsOffsetFloatTableAndRefusesAnotherTexturesTable)
{
    Image img         = texkit_test::random_image(300, 200, 3, 6);
    img.source_format = DataFormat::float32;
    SatOptions so; // float, mean offset
    SummedAreaTable s = build_sat(img, so);
    Image table(img.width, img.height, 3);
    for (std::size_t i = 0; i < table.pixels.size(); ++i)
        table.pixels[i] = s.f32[i];
    table.metadata.floats["texkit:sat_offset"] = { float(s.offset[0]), float(s.offset[1]),
                                                   float(s.offset[2]) };
    AreaTable from_file                        = area_table_from_sat(table, img, "t.exr");
    AreaTable built                            = area_table(img);
    // Box means agree to float precision of an offset table.
    Footprint f =
        quad_footprint({ { 12.5, 7.25 }, { 251.5, 7.25 }, { 251.5, 180 }, { 12.5, 180 } });
    Texture a({ img }, {}), b({ img }, {});
    a.prepare(FilterKind::sat, &from_file);
    b.prepare(FilterKind::sat, &built);
    float fa[3], fb[3];
    a.sat(f, fa);
    b.sat(f, fb);
    for (int c = 0; c < 3; ++c)
        EXPECT_NEAR(fa[c], fb[c], 1e-5);
    Image other = texkit_test::random_image(300, 200, 3, 7);
    EXPECT_THROW(area_table_from_sat(table, other, "t.exr"), Error);
}

TEST(EwaWeights, FallFromTheCentreAndMatchThePixelBoxMoments)
{
    const float* w = ewa_weights();
    EXPECT_NEAR(w[0], 1 - std::exp(-2.0), 1e-6);
    EXPECT_NEAR(w[EWA_TABLE_SIZE - 1], 0, 1e-6);
    for (int i = 1; i < EWA_TABLE_SIZE; ++i)
        EXPECT_LT(w[i], w[i - 1]);
    // Brute force: the weights spread over the disc of radius ewa_radius()
    // have the per-axis variance of a unit box, 1/12.
    double r = ewa_radius(), m0 = 0, m2 = 0;
    const int n = 800;
    for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i) {
            double x = (2.0 * (i + 0.5) / n - 1) * r, y = (2.0 * (j + 0.5) / n - 1) * r;
            double r2 = (x * x + y * y) / (r * r);
            if (r2 >= 1)
                continue;
            double wt = std::exp(-2 * r2) - std::exp(-2.0);
            m0 += wt;
            m2 += wt * x * x;
        }
    EXPECT_NEAR(m2 / m0, 1.0 / 12, 2e-4);
}

TEST(Filters, AConstantTextureStaysConstantThroughEveryFilterAndWarp)
{
    Image img(37, 23, 3);
    for (std::size_t p = 0; p < img.pixel_count(); ++p) {
        img.pixels[p * 3]     = 0.25f;
        img.pixels[p * 3 + 1] = 0.5f;
        img.pixels[p * 3 + 2] = 1.0f;
    }
    const FilterKind filters[] = { FilterKind::point,     FilterKind::bilinear,
                                   FilterKind::box,       FilterKind::mip_nearest,
                                   FilterKind::trilinear, FilterKind::sat,
                                   FilterKind::aniso,     FilterKind::ewa,
                                   FilterKind::exact };
    for (Wrap w : { Wrap::clamp, Wrap::periodic, Wrap::mirror }) {
        PyramidOptions po;
        po.wrap = { w, w };
        Texture tex(build_pyramid(img, po), { w, w });
        for (FilterKind f : filters)
            tex.prepare(f);
        Camera cam;
        PerspectiveWarp plane(plane_scene(cam, 37, 23, 40, 30));
        std::array<Vec2, 4> q = { { { 5, 3 }, { 30, 8 }, { 2, 28 }, { 39, 29 } } };
        PerspectiveWarp quad(homography_from_quad(37, 23, q));
        for (const Warp* warp : { (const Warp*)&plane, (const Warp*)&quad })
            for (FilterKind f : filters) {
                RenderOptions ro;
                ro.filter = f;
                Image out = render(tex, *warp, 40, 30, ro);
                ASSERT_EQ(out.channels, 4);
                for (std::size_t p = 0; p < out.pixel_count(); ++p) {
                    const float* px = &out.pixels[p * 4];
                    float a         = px[3];
                    ASSERT_GE(a, 0.0f);
                    ASSERT_LE(a, 1.0f);
                    ASSERT_NEAR(px[0], 0.25f * a, 2e-6)
                        << name_of(filter_kind_names, f) << " " << p;
                    ASSERT_NEAR(px[1], 0.5f * a, 2e-6) << name_of(filter_kind_names, f);
                    ASSERT_NEAR(px[2], 1.0f * a, 4e-6) << name_of(filter_kind_names, f);
                }
            }
    }
}

TEST(Filters, MagnifiedIdentityAgreesWithThePlainSamplers)
{
    // The identity warp: every pixel is one texel, and every filter but the
    // blurring EWA gives the texel back.
    Image img             = texkit_test::random_image(16, 12, 3, 8);
    std::array<Vec2, 4> q = { { { 0, 0 }, { 16, 0 }, { 0, 12 }, { 16, 12 } } };
    PerspectiveWarp warp(homography_from_quad(16, 12, q));
    Texture tex(build_pyramid(img, {}), {});
    for (FilterKind f :
         { FilterKind::point, FilterKind::bilinear, FilterKind::box, FilterKind::trilinear,
           FilterKind::sat, FilterKind::aniso, FilterKind::exact }) {
        tex.prepare(f);
        RenderOptions ro;
        ro.filter = f;
        Image out = render(tex, warp, 16, 12, ro);
        for (int y = 0; y < 12; ++y)
            for (int x = 0; x < 16; ++x)
                for (int c = 0; c < 3; ++c)
                    ASSERT_NEAR(out.at(x, y)[c], img.at(x, y)[c], 1e-5)
                        << name_of(filter_kind_names, f) << " " << x << "," << y;
    }
}

TEST(Ellipse, AxesAreTheJacobiansSingularValues)
{
    // J = R(30 degrees) diag(8, 2) R(-10 degrees): semi-axes 8 and 2, the
    // major axis along 30 degrees.
    const double a = 30 * M_PI / 180, b = -10 * M_PI / 180;
    double r1[2][2] = { { std::cos(a), -std::sin(a) }, { std::sin(a), std::cos(a) } };
    double r2[2][2] = { { std::cos(b), -std::sin(b) }, { std::sin(b), std::cos(b) } };
    double d[2]     = { 8, 2 }, j[2][2];
    for (int i = 0; i < 2; ++i)
        for (int k = 0; k < 2; ++k)
            j[i][k] = r1[i][0] * d[0] * r2[0][k] + r1[i][1] * d[1] * r2[1][k];
    Footprint f;
    f.dudx = j[0][0];
    f.dudy = j[0][1];
    f.dvdx = j[1][0];
    f.dvdy = j[1][1];
    double major, minor;
    Vec2 dir;
    ellipse_axes(f, major, minor, dir);
    EXPECT_NEAR(major, 8, 1e-9);
    EXPECT_NEAR(minor, 2, 1e-9);
    EXPECT_NEAR(std::fabs(dir.x * std::cos(a) + dir.y * std::sin(a)), 1, 1e-9);
    // Isotropic: both axes the same, any direction.
    Footprint iso;
    iso.dudx = iso.dvdy = 3;
    ellipse_axes(iso, major, minor, dir);
    EXPECT_NEAR(major, 3, 1e-9);
    EXPECT_NEAR(minor, 3, 1e-9);
    EXPECT_NEAR(dir.x * dir.x + dir.y * dir.y, 1, 1e-12);
}

TEST(Filters, LevelOfDetailConventions)
{
    Footprint f;
    f.dudx = 3;
    f.dvdx = 4; // |dP/dx| = 5
    f.dudy = 1;
    f.dvdy = 0;
    EXPECT_NEAR(level_of_detail(f, LodConvention::williams), std::log2(5.0), 1e-12);
    EXPECT_NEAR(level_of_detail(f, LodConvention::pbrt), std::log2(8.0), 1e-12);
    EXPECT_NEAR(level_of_detail(f, LodConvention::oiio), std::log2(4.0), 1e-12);
}

TEST(UVMapWarp, AnIdentityUvPassReproducesTheTexture)
{
    Image img = texkit_test::random_image(10, 8, 3, 2);
    Image uv(10, 8, 2);
    uv.channel_names = { "u", "v" };
    uv.alpha_channel = -1;
    for (int y = 0; y < 8; ++y)
        for (int x = 0; x < 10; ++x) {
            uv.at(x, y)[0] = (x + 0.5f) / 10;
            uv.at(x, y)[1] = 1 - (y + 0.5f) / 8; // v up
        }
    UVMapWarp warp(uv, 10, 8);
    Footprint f = warp.footprint(3, 4);
    EXPECT_NEAR(f.dudx, 1, 1e-5);
    EXPECT_NEAR(f.dvdy, 1, 1e-5);
    EXPECT_NEAR(f.dvdx, 0, 1e-6);
    Texture tex({ img }, {});
    tex.prepare(FilterKind::exact);
    RenderOptions ro;
    ro.filter = FilterKind::exact;
    Image out = render(tex, warp, 10, 8, ro);
    for (int y = 0; y < 8; ++y)
        for (int x = 0; x < 10; ++x)
            for (int c = 0; c < 3; ++c)
                ASSERT_NEAR(out.at(x, y)[c], img.at(x, y)[c], 1e-5) << x << "," << y;
}

TEST(Render, TheSameBytesForAnyThreadCount)
{
    Image img = texkit_test::random_image(64, 64, 3, 11);
    Texture tex(build_pyramid(img, {}), { Wrap::periodic, Wrap::periodic });
    std::array<Vec2, 4> q = { { { 26, 25 }, { 38, 25 }, { 0, 64 }, { 64, 64 } } };
    PerspectiveWarp warp(homography_from_quad(64, 64, q));
    for (FilterKind f : { FilterKind::ewa, FilterKind::exact, FilterKind::box }) {
        tex.prepare(f);
        RenderOptions ro;
        ro.filter = f;
        set_threads(1);
        Image one = render(tex, warp, 48, 48, ro);
        set_threads(2);
        Image two = render(tex, warp, 48, 48, ro);
        set_threads(0);
        ASSERT_EQ(std::memcmp(one.pixels.data(), two.pixels.data(),
                              one.pixels.size() * sizeof(float)),
                  0)
            << name_of(filter_kind_names, f);
    }
}

TEST(Difference, PsnrOfAKnownError)
{
    Image a(4, 4, 2), b(4, 4, 2); // Y + alpha
    for (std::size_t p = 0; p < a.pixel_count(); ++p) {
        b.pixels[p * 2]     = 0.1f;
        b.pixels[p * 2 + 1] = 0.9f; // alpha is left out
    }
    Difference d = difference(a, b);
    EXPECT_NEAR(d.rmse, 0.1, 1e-7);
    EXPECT_NEAR(d.psnr, 20.0, 1e-5);
}
