#include "texkit/algo/ibl/cube_uv.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "texkit/algo/ibl/roughness.h"
#include "texkit/core/limits.h"
#include "texkit/core/parallel.h"

namespace texkit::env {

namespace {

constexpr int min_lod = 4, extra_tiles = 6, min_tile = 16;

} // namespace

int cube_uv_width(int lod_max)
{
    return 3 * std::max(1 << lod_max, min_tile * (extra_tiles + 1));
}

int cube_uv_height(int lod_max)
{
    return 4 << lod_max;
}

std::vector<CubeUvTile> cube_uv_tiles(int lod_max)
{
    const int top = 1 << lod_max;
    std::vector<CubeUvTile> tiles;
    for (int m = lod_max; m >= min_lod; --m)
        tiles.push_back({ m, 1 << m, 0, 4 * (top - (1 << m)),
                          m == lod_max ? 0.0 : threejs_mip_roughness(m) });
    for (int k = 1; k <= extra_tiles; ++k)
        tiles.push_back({ min_lod - k, min_tile, 3 * min_tile * k, 4 * (top - min_tile),
                          threejs_mip_roughness(min_lod - k) });
    return tiles;
}

Vec3 cube_uv_direction(int face, float u, float v)
{
    const float a = 2 * u - 1, b = 2 * v - 1;
    switch (face) {
    case 0: return { 1, b, a };
    case 1: return { -a, 1, -b };
    case 2: return { -a, b, 1 };
    case 3: return { -1, b, -a };
    case 4: return { -a, -1, b };
    default: return { a, b, -1 };
    }
}

Image render_cube_uv(const Environment& env, int lod_max, const GgxAt& ggx,
                     const Progress& progress)
{
    const std::vector<CubeUvTile> tiles = cube_uv_tiles(lod_max);
    Image out         = like(env.proto(), cube_uv_width(lod_max), cube_uv_height(lod_max));
    const int nc      = env.channels();
    out.alpha_channel = -1; // every channel is filtered alike
    // One task per atlas row of a tile (three faces side by side).
    struct Row {
        int tile, y;
    };
    std::vector<Row> rows;
    for (int t = 0; t < int(tiles.size()); ++t)
        for (int y = 0; y < 2 * tiles[std::size_t(t)].face; ++y)
            rows.push_back({ t, y });
    // The top tile's sub-samples per texel side, as a cube of its faces.
    const int m = cube_samples(env, Convention::gl, 1 << lod_max);
    parallel_for(
        0, int64_t(rows.size()),
        [&](int64_t r0, int64_t r1) {
            double v[max_channels], acc[max_channels];
            float s[max_channels];
            for (int64_t r = r0; r < r1; ++r) {
                const CubeUvTile& tile = tiles[std::size_t(rows[std::size_t(r)].tile)];
                const int S = tile.face, y = rows[std::size_t(r)].y;
                const float step = 1.0f / float(S - 2); // one texel in u
                float* row       = out.row(tile.y0 + y);
                for (int x = 0; x < 3 * S; ++x) {
                    const int face = (x / S) + 3 * (y / S);
                    const float u  = (float(x % S) - 0.5f) * step,
                                vv = (float(y % S) - 0.5f) * step;
                    float* px      = row + std::size_t(tile.x0 + x) * nc;
                    if (tile.roughness > 0) {
                        ggx(normalize(from_threejs(cube_uv_direction(face, u, vv))),
                            tile.roughness, v);
                        for (int c = 0; c < nc; ++c)
                            px[c] = float(v[c]);
                        continue;
                    }
                    // The texel's footprint on its face plane, m x m
                    // sub-samples weighted by solid angle.
                    std::fill_n(acc, nc, 0.0);
                    double wsum = 0;
                    for (int j = 0; j < m; ++j)
                        for (int i = 0; i < m; ++i) {
                            const float su = u + (float(i) + 0.5f) / float(m) * step
                                             - 0.5f * step,
                                        sv = vv + (float(j) + 0.5f) / float(m) * step
                                             - 0.5f * step;
                            const float a = 2 * su - 1, b = 2 * sv - 1, q = 1 + a * a + b * b;
                            const double w = 1 / (q * std::sqrt(q));
                            env.sample(from_threejs(cube_uv_direction(face, su, sv)), s);
                            for (int c = 0; c < nc; ++c)
                                acc[c] += w * s[c];
                            wsum += w;
                        }
                    for (int c = 0; c < nc; ++c)
                        px[c] = float(acc[c] / wsum);
                }
            }
        },
        1, progress);
    out.metadata.strings["texkit:frame"] =
        "three.js cubeUV (PMREM): textureCubeUV(envMap, d, r) is GGX at roughness r about "
        "(-z, y, x) of the documented frame, as three.js shows a lat-long (its centre at +X)";
    std::vector<double> roughness;
    for (const CubeUvTile& t : tiles)
        roughness.push_back(t.roughness);
    out.metadata.strings["texkit:roughness"] = roughness_text(roughness);
    return out;
}

} // namespace texkit::env
