// Environment-map geometry: round trips, solid angles, seams, and
// resampling invariants (against OpenEXR's own functions: io/test_envmap_openexr.cpp).
#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "texkit/algo/env/envmap.h"
#include "texkit/core/error.h"

#include "test_directions.h"
#include "test_util.h"

using namespace texkit;
using namespace texkit::env;
using texkit_test::angle_between;
using texkit_test::random_directions;

namespace {

const Convention conventions[] = { Convention::openexr, Convention::gl, Convention::threejs };
const Layout cube_layouts[] = { Layout::vstrip, Layout::hstrip, Layout::grid3x2, Layout::hcross,
                                Layout::vcross };

// An n-face cube map in `layout` whose texels hold their own direction.
Image direction_cube(Layout layout, Convention conv, int n)
{
    const CubeFrame& cf = cube_frame(conv);
    CubeLayout cl       = cube_layout(layout, conv);
    TexelGrid g         = texel_grid(cf.centres_on_edges, n);
    Image img(n * cl.cols, n * cl.rows, 3);
    for (int f = 0; f < 6; ++f)
        for (int y = 0; y < n; ++y)
            for (int x = 0; x < n; ++x) {
                Vec3 d = normalize(face_direction(cf, f, g.param(x), g.param(y)));
                int dx = cl.rot180[f] ? n - 1 - x : x, dy = cl.rot180[f] ? n - 1 - y : y;
                float* p = img.at(cl.col[f] * n + dx, cl.row[f] * n + dy);
                p[0] = d.x, p[1] = d.y, p[2] = d.z;
            }
    return img;
}

Image direction_latlong(Convention conv, Projection proj, int w, int h)
{
    bool edges   = cube_frame(conv).centres_on_edges;
    TexelGrid gu = texel_grid(edges, w), gv = texel_grid(edges, h);
    Image img(w, h, 3);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            Vec3 d   = latlong_direction(proj, gu.param(x), gv.param(y));
            float* p = img.at(x, y);
            p[0] = d.x, p[1] = d.y, p[2] = d.z;
        }
    return img;
}

} // namespace

TEST(Envmap, GlFacesFollowTheOpenGlTable)
{
    // OpenGL: major axis +X: sc = -rz, tc = -ry; +Y: sc = rx, tc = rz;
    // +Z: sc = rx, tc = -ry; gl applies it to texkit's own directions
    // (texture(cube, d) returns the radiance from d), threejs to the
    // direction with x negated (three.js's flipEnvMap).
    for (Convention c : { Convention::gl, Convention::threejs })
        for (Vec3 t : random_directions(5000)) {
            const CubeFrame& cf = cube_frame(c);
            Vec3 g { c == Convention::threejs ? -t.x : t.x, t.y, t.z }; // what is looked up
            float ax = std::fabs(g.x), ay = std::fabs(g.y), az = std::fabs(g.z);
            int face;
            float sc, tc, ma;
            if (ax >= ay && ax >= az) {
                face = g.x > 0 ? 0 : 1, ma = ax;
                sc = g.x > 0 ? -g.z : g.z, tc = -g.y;
            } else if (ay >= az) {
                face = g.y > 0 ? 2 : 3, ma = ay;
                sc = g.x, tc = g.y > 0 ? g.z : -g.z;
            } else {
                face = g.z > 0 ? 4 : 5, ma = az;
                sc = g.z > 0 ? g.x : -g.x, tc = -g.y;
            }
            int f;
            float s, tt;
            direction_to_face(cf, t, f, s, tt);
            ASSERT_EQ(f, face);
            EXPECT_NEAR(s, (sc / ma + 1) / 2, 1e-5);
            EXPECT_NEAR(tt, (tc / ma + 1) / 2, 1e-5);
        }
}

TEST(Envmap, RoundTripsForEveryConventionAndProbe)
{
    for (Convention c : conventions) {
        const CubeFrame& cf = cube_frame(c);
        for (int f = 0; f < 6; ++f)
            for (float s = 0.01f; s < 1; s += 0.049f)
                for (float t = 0.01f; t < 1; t += 0.051f) {
                    int g;
                    float s2, t2;
                    direction_to_face(cf, face_direction(cf, f, s, t), g, s2, t2);
                    ASSERT_EQ(g, f);
                    EXPECT_NEAR(s2, s, 1e-5);
                    EXPECT_NEAR(t2, t, 1e-5);
                }
        for (Layout p : { Layout::angular, Layout::mirrorball })
            for (Vec3 d : random_directions(3000)) {
                float a, b;
                direction_to_probe(cf, p, d, a, b);
                EXPECT_LE(a * a + b * b, 1 + 1e-5);
                // Near the rim's single direction the inverse is unstable.
                if (angle_between(d, cf.front) > 0.05f)
                    EXPECT_LT(angle_between(probe_direction(cf, p, a, b), d), 2e-3);
            }
        // The probe centre looks back at the viewer; right is the viewer's.
        Vec3 centre = probe_direction(cf, Layout::angular, 0, 0);
        EXPECT_LT(angle_between(centre, -1.0f * cf.front), 1e-6);
        EXPECT_LT(angle_between(probe_direction(cf, Layout::angular, 0.5f, 0), cf.right), 1e-6);
        EXPECT_LT(angle_between(probe_direction(cf, Layout::mirrorball, 0, 0), centre), 1e-6);
    }
    for (Projection p : { Projection::equirect, Projection::cylindrical })
        for (Vec3 d : random_directions(5000)) {
            float u, v;
            direction_to_latlong(p, d, u, v);
            EXPECT_LT(angle_between(latlong_direction(p, u, v), d), 1e-3);
        }
}

TEST(Envmap, TexelSolidAnglesCoverTheSphere)
{
    const int n = 48;
    for (Convention c : conventions) {
        TexelGrid g = texel_grid(cube_frame(c).centres_on_edges, n);
        double sum  = 0;
        for (int y = 0; y < n; ++y)
            for (int x = 0; x < n; ++x) {
                // Footprint [x - 0.5, x + 0.5] on the grid, in face-plane units.
                auto plane = [&](float px) { return 2.0 * g.param(px) - 1; };
                sum += 6
                       * face_solid_angle(plane(x - 0.5f), plane(y - 0.5f), plane(x + 0.5f),
                                          plane(y + 0.5f));
            }
        // Area texels tile the sphere; OpenEXR's edge texels straddle the
        // cube's edges, so the faces' footprints overlap by half a texel.
        if (c == Convention::gl)
            EXPECT_NEAR(sum, 4 * M_PI, 1e-9);
        else
            EXPECT_GT(sum, 4 * M_PI);
    }
    const int w = 200, h = 100;
    for (Projection p : { Projection::equirect, Projection::cylindrical })
        for (bool edges : { false, true }) {
            TexelGrid gu = texel_grid(edges, w), gv = texel_grid(edges, h);
            double sum = 0;
            for (int y = 0; y < h; ++y)
                sum += w * latlong_texel_solid_angle(p, gu, gv, y);
            // OpenEXR's first and last columns are the same meridian.
            double expect = 4 * M_PI * (edges ? double(w) / (w - 1) : 1.0);
            EXPECT_NEAR(sum, expect, 1e-9);
        }
}

TEST(Envmap, CrossAndStripLayoutsAreSeamless)
{
    // Neighbouring cells of a layout share their edge: the directions along
    // the right edge of one equal those along the left edge of the next.
    for (Convention c : conventions)
        for (Layout l : { Layout::hcross, Layout::vcross }) {
            const CubeFrame& cf = cube_frame(c);
            CubeLayout cl       = cube_layout(l, c);
            auto at             = [&](int f, float sx, float ty) { // displayed coordinates
                if (cl.rot180[f])
                    sx = 1 - sx, ty = 1 - ty;
                return face_direction(cf, f, sx, ty);
            };
            int pairs = 0;
            for (int a = 0; a < 6; ++a)
                for (int b = 0; b < 6; ++b) {
                    for (float q = 0; q <= 1; q += 0.125f) {
                        if (cl.row[a] == cl.row[b] && cl.col[b] == cl.col[a] + 1) {
                            EXPECT_LT(angle_between(at(a, 1, q), at(b, 0, q)), 1e-6)
                                << name_of(layout_names, l) << " " << face_names[a] << "|"
                                << face_names[b];
                            pairs += q == 0;
                        }
                        if (cl.col[a] == cl.col[b] && cl.row[b] == cl.row[a] + 1) {
                            EXPECT_LT(angle_between(at(a, q, 1), at(b, q, 0)), 1e-6)
                                << name_of(layout_names, l) << " " << face_names[a] << "/"
                                << face_names[b];
                            pairs += q == 0;
                        }
                    }
                }
            EXPECT_EQ(pairs, 5) << name_of(layout_names, l); // a cross has 5 inner edges
        }
}

TEST(Envmap, SamplingIsSeamlessAcrossEdgesCornersAndPoles)
{
    // On maps whose texels hold their own direction, a lookup anywhere gives
    // (nearly) that direction, on face edges, at corners, at the poles and
    // on the wrap column alike.
    std::vector<Vec3> dirs = random_directions(20000);
    for (float a : { -1.0f, 1.0f })
        for (float b : { -1.0f, 1.0f })
            for (float e : { 1.0f, 0.999f }) {
                dirs.push_back(normalize(Vec3 { a, b, e })); // corners
                dirs.push_back(normalize(Vec3 { a * e, b, 0.3f }));
            }
    dirs.push_back({ 0, 1, 0 });
    dirs.push_back({ 0, -1, 0 });
    dirs.push_back(normalize(Vec3 { 1e-4f, 0.2f, -1 })); // the wrap column
    dirs.push_back(normalize(Vec3 { -1e-4f, 0.2f, -1 }));
    for (Convention c : conventions) {
        for (Layout l : cube_layouts) {
            const int n = 32;
            Environment env({ direction_cube(l, c, n) }, l, c, Projection::equirect, "t");
            float worst = 0;
            for (Vec3 d : dirs) {
                float s[3];
                env.sample(d, s);
                worst = std::max(worst, angle_between({ s[0], s[1], s[2] }, d));
            }
            EXPECT_LT(worst, 0.5f / n)
                << name_of(layout_names, l) << " " << name_of(convention_names, c);
        }
        const int w = 128, h = 64;
        Environment env({ direction_latlong(c, Projection::equirect, w, h) }, Layout::latlong,
                        c, Projection::equirect, "t");
        float worst = 0;
        for (Vec3 d : dirs) {
            float s[3];
            env.sample(d, s);
            if (std::fabs(d.y) < 0.99f) // bilinear across a pole is coarser
                worst = std::max(worst, angle_between({ s[0], s[1], s[2] }, d));
        }
        EXPECT_LT(worst, 2.0f * float(M_PI) / w) << name_of(convention_names, c);
        // Exactly at a pole, the texels across it average to the pole.
        for (Vec3 pole : { Vec3 { 0, 1, 0 }, Vec3 { 0, -1, 0 } }) {
            float s[3];
            env.sample(pole, s);
            EXPECT_LT(angle_between({ s[0], s[1], s[2] }, pole), 0.25f * float(M_PI) / h)
                << name_of(convention_names, c);
        }
    }
}

TEST(Envmap, ConstantStaysConstantAndRenderedDirectionsAreRight)
{
    for (Convention c : conventions) {
        Image flat(16, 96, 3);
        for (std::size_t i = 0; i < flat.pixels.size(); ++i)
            flat.pixels[i] = 0.25f + 0.25f * float(i % 3);
        Environment env({ flat }, Layout::vstrip, c, Projection::equirect, "t");
        for (Projection p : { Projection::equirect, Projection::cylindrical }) {
            Image ll = render_latlong(env, c, p, 64, 32, 3);
            for (std::size_t i = 0; i < ll.pixels.size(); ++i)
                ASSERT_NEAR(ll.pixels[i], 0.25f + 0.25f * float(i % 3), 1e-6);
        }
        for (const Image& f : render_cube(env, c, 8, 4))
            for (std::size_t i = 0; i < f.pixels.size(); ++i)
                ASSERT_NEAR(f.pixels[i], 0.25f + 0.25f * float(i % 3), 1e-6);

        // Directions survive a render to lat-long and to each cube layout.
        Environment dir({ direction_cube(Layout::vstrip, c, 32) }, Layout::vstrip, c,
                        Projection::equirect, "t");
        const int w = 64, h = 32;
        Image ll     = render_latlong(dir, c, Projection::equirect, w, h, 0);
        TexelGrid gu = texel_grid(cube_frame(c).centres_on_edges, w);
        TexelGrid gv = texel_grid(cube_frame(c).centres_on_edges, h);
        for (int y = 1; y < h - 1; ++y)
            for (int x = 0; x < w; ++x) {
                const float* p = ll.at(x, y);
                Vec3 want = latlong_direction(Projection::equirect, gu.param(x), gv.param(y));
                EXPECT_LT(angle_between({ p[0], p[1], p[2] }, want), 0.02f) << x << "," << y;
            }
    }
}

TEST(Envmap, RenderingPreservesTheMean)
{
    // The solid-angle-weighted mean of a random cube map is kept by a
    // render to a lat-long (within sampling error).
    for (Convention c : conventions) {
        const int n = 16;
        Image cube  = texkit_test::random_image(n, 6 * n, 1, 5);
        Environment env({ cube }, Layout::vstrip, c, Projection::equirect, "t");
        auto cube_mean = [&](const std::vector<Image>& faces) {
            int m       = faces[0].width;
            TexelGrid g = texel_grid(cube_frame(c).centres_on_edges, m);
            double s = 0, wsum = 0;
            auto plane = [&](float px) { return 2.0 * g.param(px) - 1; };
            for (int f = 0; f < 6; ++f)
                for (int y = 0; y < m; ++y)
                    for (int x = 0; x < m; ++x) {
                        double w = face_solid_angle(plane(x - 0.5f), plane(y - 0.5f),
                                                    plane(x + 0.5f), plane(y + 0.5f));
                        s += w * faces[std::size_t(f)].at(x, y)[0];
                        wsum += w;
                    }
            return s / wsum;
        };
        std::vector<Image> faces;
        for (int f = 0; f < 6; ++f) {
            Image face(n, n, 1);
            std::copy_n(cube.row(f * n), n * n, face.pixels.begin());
            faces.push_back(face);
        }
        double in_mean = cube_mean(faces);
        const int w = 128, h = 64;
        Image ll     = render_latlong(env, c, Projection::equirect, w, h, 4);
        bool edges   = cube_frame(c).centres_on_edges;
        TexelGrid gu = texel_grid(edges, w), gv = texel_grid(edges, h);
        double s = 0, wsum = 0;
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < (edges ? w - 1 : w); ++x) { // the wrap column once
                double sa = latlong_texel_solid_angle(Projection::equirect, gu, gv, y);
                s += sa * ll.at(x, y)[0];
                wsum += sa;
            }
        EXPECT_NEAR(s / wsum, in_mean, 2e-3) << name_of(convention_names, c);
        EXPECT_NEAR(cube_mean(render_cube(env, c, 24, 4)), in_mean, 2e-3);
    }
}

const Resampling kernels[] = { Resampling::bilinear, Resampling::bicubic,
                               Resampling::lanczos3 };

TEST(Envmap, KernelFiltersKeepAConstantAndReturnTheInputOnItsOwnGrid)
{
    for (Convention c : conventions)
        for (Resampling k : kernels) {
            const std::string what =
                std::string(name_of(resampling_names, k)) + " " + name_of(convention_names, c);
            // A constant stays constant, interpolated (1 sample) or with the
            // kernel stretched over the output's texels (3), into every output.
            Image flat(16, 96, 3);
            for (std::size_t i = 0; i < flat.pixels.size(); ++i)
                flat.pixels[i] = 0.25f + 0.25f * float(i % 3);
            Environment env({ flat }, Layout::vstrip, c, Projection::equirect, "t");
            for (int m : { 1, 3 }) {
                std::vector<Image> out = render_cube(env, c, 8, m, {}, k);
                out.push_back(render_latlong(env, c, Projection::equirect, 64, 32, m, {}, k));
                out.push_back(render_probe(env, c, Layout::mirrorball, 20, m, {}, k));
                out.push_back(render_probe(env, c, Layout::angular, 20, m, {}, k));
                for (const Image& img : out)
                    for (std::size_t i = 0; i < img.pixels.size(); ++i)
                        ASSERT_NEAR(img.pixels[i], 0.25f + 0.25f * float(i % 3), 1e-6)
                            << what << " samples " << m;
            }
            // Interpolating at the input's own texel centres gives its
            // texels back (a kernel is 1 at 0 and 0 at the other integers):
            // a random cube to a cube of its size, a lat-long to itself.
            // (openexr's edge texels are shared with the neighbouring face or
            // column, which holds another random value: left out.)
            const int edge = cube_frame(c).centres_on_edges ? 1 : 0;
            const int n    = 12;
            Image cube     = texkit_test::random_image(n, 6 * n, 3, 7);
            Environment e({ cube }, Layout::vstrip, c, Projection::equirect, "t");
            std::vector<Image> faces = render_cube(e, c, n, 1, {}, k);
            float worst              = 0;
            for (int f = 0; f < 6; ++f)
                for (int y = edge; y < n - edge; ++y)
                    for (int x = edge; x < n - edge; ++x)
                        for (int ch = 0; ch < 3; ++ch)
                            worst = std::max(worst, std::fabs(faces[std::size_t(f)].at(x, y)[ch]
                                                              - cube.at(x, f * n + y)[ch]));
            EXPECT_LT(worst, 1e-4f) << what << " cube";
            Image ll = texkit_test::random_image(64, 32, 3, 8);
            Environment el({ ll }, Layout::latlong, c, Projection::equirect, "t");
            Image back = render_latlong(el, c, Projection::equirect, 64, 32, 1, {}, k);
            worst      = 0;
            for (int y = edge; y < 32 - edge; ++y)
                for (int x = edge; x < 64 - edge; ++x)
                    for (int ch = 0; ch < 3; ++ch)
                        worst = std::max(worst, std::fabs(back.at(x, y)[ch] - ll.at(x, y)[ch]));
            EXPECT_LT(worst, 1e-4f) << what << " lat-long";
        }
}

TEST(Envmap, KernelFiltersDoNotRingAroundASun)
{
    // A sun of 1000 in a sky of 1: unclamped, Catmull-Rom's and Lanczos'
    // negative lobes would put texels next to it far below the sky (and
    // above the sun where the lobes add up). Clamped, every texel stays
    // within [1, 1000], interpolated or stretched.
    for (Convention c : conventions) {
        const int w = 128, h = 64;
        Image ll(w, h, 1);
        std::fill(ll.pixels.begin(), ll.pixels.end(), 1.0f);
        for (int y = 20; y < 23; ++y)
            for (int x = 40; x < 43; ++x)
                ll.at(x, y)[0] = 1000;
        Environment env({ ll }, Layout::latlong, c, Projection::equirect, "t");
        for (Resampling k : kernels)
            for (int m : { 1, 2 }) {
                std::vector<Image> out = render_cube(env, c, m == 1 ? 40 : 16, m, {}, k);
                out.push_back(render_latlong(env, c, Projection::equirect, m == 1 ? 300 : 64,
                                             m == 1 ? 150 : 32, m, {}, k));
                float lo = 1e30f, hi = -1e30f;
                for (const Image& img : out)
                    for (float v : img.pixels) {
                        lo = std::min(lo, v);
                        hi = std::max(hi, v);
                    }
                // (float rounding of the weighted sums aside)
                EXPECT_GE(lo, 1 - 1e-5f) << name_of(resampling_names, k) << " samples " << m;
                EXPECT_LE(hi, 1000 * (1 + 1e-5f))
                    << name_of(resampling_names, k) << " samples " << m;
                EXPECT_GT(hi, 10.0f) << "the sun is there";
            }
    }
}

TEST(Envmap, DetectsLayoutsAndNamesSizesThatWork)
{
    auto header = [](int w, int h) {
        Image i;
        i.width  = w;
        i.height = h;
        return i;
    };
    EXPECT_EQ(detect_layout(header(200, 100), Layout::automatic, "f"), Layout::latlong);
    EXPECT_EQ(detect_layout(header(64, 384), Layout::automatic, "f"), Layout::vstrip);
    EXPECT_EQ(detect_layout(header(384, 64), Layout::automatic, "f"), Layout::hstrip);
    EXPECT_EQ(detect_layout(header(192, 128), Layout::automatic, "f"), Layout::grid3x2);
    EXPECT_EQ(detect_layout(header(256, 192), Layout::automatic, "f"), Layout::hcross);
    EXPECT_EQ(detect_layout(header(192, 256), Layout::automatic, "f"), Layout::vcross);
    Image tagged                   = header(64, 384);
    tagged.metadata.ints["envmap"] = 0; // says lat-long, but is 1:6
    EXPECT_THROW(detect_layout(tagged, Layout::automatic, "f"), Error);
    try {
        detect_layout(header(64, 64), Layout::automatic, "f");
        FAIL();
    } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("angular"), std::string::npos);
    }
    try {
        detect_layout(header(500, 300), Layout::automatic, "f");
        FAIL();
    } catch (const Error& e) {
        std::string m = e.what();
        EXPECT_NE(m.find("600x300"), std::string::npos) << m; // lat-long
        EXPECT_NE(m.find("50x300"), std::string::npos) << m;  // vstrip
    }
    EXPECT_THROW(detect_layout(header(64, 380), Layout::vstrip, "f"), Error);
    EXPECT_EQ(detect_layout(header(64, 64), Layout::mirrorball, "f"), Layout::mirrorball);
}

// render_cube's area path keeps a lat-long's positions in tables (one
// atan2 per column and per row band, shared by the side faces): every
// texel must be, bit for bit, the solid-angle-weighted float sum of
// sample() at the sub-sample directions, as the definition reads.
TEST(Envmap, CubeFromLatlongByTablesIsTheSampledSumExactly)
{
    for (Convention c : conventions)
        for (Projection p : { Projection::equirect, Projection::cylindrical })
            for (int m : { 1, 3 }) {
                const int n = 10;
                Image ll    = texkit_test::random_image(64, 32, 3, 11);
                Environment env({ ll }, Layout::latlong, c, p, "t");
                const std::vector<Image> faces = render_cube(env, c, n, m);
                const CubeFrame& cf            = cube_frame(c);
                const TexelGrid g              = texel_grid(cf.centres_on_edges, n);
                int differ                     = 0;
                for (int f = 0; f < 6; ++f)
                    for (int y = 0; y < n; ++y)
                        for (int x = 0; x < n; ++x) {
                            float acc[3] = {}, wsum = 0, s[3];
                            for (int j = 0; j < m; ++j) {
                                const float t =
                                    g.param(float(y) - 0.5f + (float(j) + 0.5f) / float(m));
                                for (int i = 0; i < m; ++i) {
                                    const float u =
                                        g.param(float(x) - 0.5f + (float(i) + 0.5f) / float(m));
                                    const float a = 2 * u - 1, b = 2 * t - 1,
                                                q = 1 + a * a + b * b;
                                    const float w = 1 / (q * std::sqrt(q));
                                    env.sample(face_direction(cf, f, u, t), s);
                                    for (int ch = 0; ch < 3; ++ch)
                                        acc[ch] += w * s[ch];
                                    wsum += w;
                                }
                            }
                            const float inv = 1 / wsum;
                            for (int ch = 0; ch < 3; ++ch)
                                differ += faces[std::size_t(f)].at(x, y)[ch] != acc[ch] * inv;
                        }
                EXPECT_EQ(differ, 0) << name_of(convention_names, c) << " samples " << m;
            }
}
