// ibl/lighting.h and ibl/cube_uv.h: the chains, the real-time set and
// three.js's atlas, held to the invariants every prefilter keeps: a
// constant environment stays that constant in every level, its irradiance
// over pi is the constant, its SH has only L00 = c sqrt(4 pi); the atlas's
// tiles tile it as three.js's reader expects.
#include <algorithm>
#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "texkit/algo/ibl/cube_uv.h"
#include "texkit/algo/ibl/lighting.h"
#include "texkit/core/math.h"

using namespace texkit;
using namespace texkit::env;

namespace {

Environment constant_env(float value, int w = 128)
{
    Image img(w, w / 2, 3);
    std::fill(img.pixels.begin(), img.pixels.end(), value);
    return Environment({ img }, Layout::latlong, Convention::openexr, Projection::equirect,
                       "constant");
}

} // namespace

TEST(Lighting, AConstantEnvironmentStaysConstantInEveryProduct)
{
    const float c         = 0.7f;
    const Environment env = constant_env(c);
    for (RoughnessMapping m : { RoughnessMapping::linear, RoughnessMapping::filament }) {
        LightingSpec spec;
        spec.sizes            = { { 16, 16 }, { 8, 8 }, { 4, 4 } };
        spec.mapping          = m;
        spec.linear_chain     = true;
        const LightingSet set = make_lighting_set(env, spec);
        ASSERT_EQ(set.specular.size(), 3u);
        ASSERT_EQ(set.specular_linear.size(), 3u);
        ASSERT_EQ(set.roughness.size(), 3u);
        EXPECT_EQ(set.roughness[0], 0.0f);
        EXPECT_GT(set.roughness[2], set.roughness[1]);
        for (const auto* chain : { &set.specular, &set.specular_linear })
            for (std::size_t k = 0; k < chain->size(); ++k) {
                ASSERT_EQ((*chain)[k].size(), 6u);
                for (const Image& face : (*chain)[k]) {
                    ASSERT_EQ(face.width, spec.sizes[k].first);
                    for (float v : face.pixels)
                        ASSERT_NEAR(v, c, 2e-3 * c) << "level " << k;
                }
            }
        ASSERT_EQ(set.irradiance.size(), 6u);
        for (const Image& face : set.irradiance) {
            ASSERT_EQ(face.width, 32);
            for (float v : face.pixels)
                ASSERT_NEAR(v, c, 1e-4);
        }
        // (The lat-long's texel-centre sums leave 5e-4 in L22, 2e-4 of L00.)
        ASSERT_EQ(set.sh.c.size(), std::size_t(9 * 3));
        for (int i = 0; i < 9; ++i)
            for (int ch = 0; ch < 3; ++ch)
                EXPECT_NEAR(set.sh.c[std::size_t(3 * i + ch)],
                            i == 0 ? c * std::sqrt(4 * pi) : 0.0, 1e-3)
                    << "coefficient " << i;
    }
}

TEST(Lighting, TheLinearChainIsTheChainWhenTheMappingIsLinear)
{
    // A non-constant environment: a bright band.
    Image img(64, 32, 3);
    for (int y = 0; y < 32; ++y)
        for (int x = 0; x < 64; ++x)
            for (int ch = 0; ch < 3; ++ch)
                img.at(x, y)[ch] = (y > 8 && y < 12 ? 5.0f : 0.2f) + 0.1f * ch;
    const Environment env({ img }, Layout::latlong, Convention::openexr, Projection::equirect,
                          "band");
    LightingSpec spec;
    spec.sizes               = { { 16, 16 }, { 8, 8 }, { 4, 4 } };
    spec.linear_chain        = true;
    const LightingSet linear = make_lighting_set(env, spec);
    for (std::size_t k = 0; k < 3; ++k)
        for (int f = 0; f < 6; ++f)
            EXPECT_EQ(linear.specular[k][std::size_t(f)].pixels,
                      linear.specular_linear[k][std::size_t(f)].pixels);
    // With another mapping the glTF light's chain is its own (level 1 at
    // roughness 0.5 against filament's narrower lobe) and level 0 the same.
    spec.mapping               = RoughnessMapping::filament;
    const LightingSet filament = make_lighting_set(env, spec);
    EXPECT_EQ(filament.specular[0][0].pixels, filament.specular_linear[0][0].pixels);
    EXPECT_NE(filament.specular[1][2].pixels, filament.specular_linear[1][2].pixels);
    EXPECT_EQ(filament.specular_linear[1][2].pixels, linear.specular[1][2].pixels);
}

TEST(CubeUv, TilesFillTheAtlasAsThreeJsReadsIt)
{
    for (int lod_max : { 4, 5, 8 }) {
        const int C = 1 << lod_max;
        EXPECT_EQ(cube_uv_width(lod_max), 3 * std::max(C, 112));
        EXPECT_EQ(cube_uv_height(lod_max), 4 * C);
        const std::vector<CubeUvTile> tiles = cube_uv_tiles(lod_max);
        ASSERT_EQ(tiles.size(), std::size_t(lod_max - 4 + 1 + 6));
        EXPECT_EQ(tiles[0].face, C);
        EXPECT_EQ(tiles[0].roughness, 0.0);
        // No two tiles' 3x2 blocks overlap; each lies inside the atlas.
        std::vector<int> owner(std::size_t(cube_uv_width(lod_max)) * cube_uv_height(lod_max),
                               -1);
        for (std::size_t t = 0; t < tiles.size(); ++t) {
            const CubeUvTile& tile = tiles[t];
            if (t > 0)
                EXPECT_GE(tile.roughness, tiles[t - 1].roughness) << "tile " << t;
            ASSERT_LE(tile.x0 + 3 * tile.face, cube_uv_width(lod_max));
            ASSERT_LE(tile.y0 + 2 * tile.face, cube_uv_height(lod_max));
            for (int y = tile.y0; y < tile.y0 + 2 * tile.face; ++y)
                for (int x = tile.x0; x < tile.x0 + 3 * tile.face; ++x) {
                    int& o = owner[std::size_t(y) * cube_uv_width(lod_max) + std::size_t(x)];
                    ASSERT_EQ(o, -1)
                        << "tiles " << o << " and " << t << " at " << x << "," << y;
                    o = int(t);
                }
        }
    }
}

TEST(CubeUv, FaceCentresLookAlongThreeJsAxesAndAWhiteSkyStaysWhite)
{
    // getUV's planes: +X +Y +Z -X -Y -Z, each face's centre on its axis.
    const Vec3 axes[6] = { { 1, 0, 0 },  { 0, 1, 0 },  { 0, 0, 1 },
                           { -1, 0, 0 }, { 0, -1, 0 }, { 0, 0, -1 } };
    for (int f = 0; f < 6; ++f) {
        const Vec3 d = normalize(cube_uv_direction(f, 0.5f, 0.5f));
        EXPECT_NEAR(dot(d, axes[f]), 1, 1e-6) << "face " << f;
    }
    const Environment env = constant_env(1.0f);
    const int lod_max     = 4;
    const GgxAt ggx       = [](Vec3, double, double* out) { out[0] = out[1] = out[2] = 1; };
    const Image atlas     = render_cube_uv(env, lod_max, ggx);
    ASSERT_EQ(atlas.width, cube_uv_width(lod_max));
    ASSERT_EQ(atlas.height, cube_uv_height(lod_max));
    std::vector<bool> inside(std::size_t(atlas.width) * atlas.height, false);
    for (const CubeUvTile& t : cube_uv_tiles(lod_max))
        for (int y = t.y0; y < t.y0 + 2 * t.face; ++y)
            for (int x = t.x0; x < t.x0 + 3 * t.face; ++x)
                inside[std::size_t(y) * atlas.width + std::size_t(x)] = true;
    for (int y = 0; y < atlas.height; ++y)
        for (int x = 0; x < atlas.width; ++x)
            for (int ch = 0; ch < 3; ++ch)
                ASSERT_NEAR(atlas.at(x, y)[ch],
                            inside[std::size_t(y) * atlas.width + std::size_t(x)] ? 1.0f : 0.0f,
                            1e-5)
                    << x << "," << y;
}
