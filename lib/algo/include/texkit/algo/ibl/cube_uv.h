// three.js's prefiltered environment atlas ("cubeUV", the render target its
// PMREMGenerator makes and MeshStandardMaterial.envMap reads with
// mapping = CubeUVReflectionMapping), baked by texkit's GGX instead of
// three.js's run-time Gaussian blurs. The layout is the reader's
// (src/renderers/shaders/ShaderChunk/cube_uv_reflection_fragment.glsl.js,
// bilinearCubeUV, and WebGLPrograms' CUBEUV_* defines from the image's
// height), as three.js 0.160 has them (the release the tests run):
//   - the atlas is 3 max(C, 112) x 4 C texels, C = 2^lod_max the top face;
//   - the level of face S = 2^m (m = lod_max down to 4) is a 3x2 block of
//     faces (+X +Y +Z over -X -Y -Z, row 0 first) at x = 0, y = 4 (C - S);
//   - six more blocks of 16^2 faces, m = 3 .. -2, beside the 16^2 level at
//     x = 48 (4 - m);
//   - in a face of S texels the lookup reads (u, v) in [0, 1] at texel
//     position 1 + u (S - 2): texel i holds the direction of u = (i - 0.5) /
//     (S - 2), its border texels a little past the face edge;
//   - getUV's face planes, in three.js's world frame: +X (z, y), +Y (-x, -z),
//     +Z (-x, y), -X (-z, y), -Y (-x, z), -Z (x, y).
// The atlas shows the environment as three.js shows a lat-long of it
// (PMREMGenerator.fromEquirectangular, equirectUv: the lat-long's centre at
// +X), as --sh-format threejs's LightProbe does: three.js's direction
// (x, y, z) holds texkit's (-z, y, x), the environment turned 90 degrees
// about +Y (--rotate 90).
// Level m holds GGX at the roughness roughnessToMip maps to m
// (threejs_mip_roughness), the top level the environment itself (r = 0,
// which is what three.js reads below that level's roughness).
#pragma once

#include <functional>
#include <vector>

#include "texkit/algo/env/envmap.h"

namespace texkit::env {

struct CubeUvTile {
    int mip;          // three.js's m: log2 of the face it stands for
    int face;         // texels of its faces' sides
    int x0, y0;       // its 3x2 block's corner in the atlas
    double roughness; // what it holds
};
// The atlas's tiles for a top face of 2^lod_max (lod_max >= 4), top first.
std::vector<CubeUvTile> cube_uv_tiles(int lod_max);
int cube_uv_width(int lod_max);
int cube_uv_height(int lod_max);
// The direction (not unit) three.js's getUV maps to (u, v) of face f (0-5:
// +X +Y +Z -X -Y -Z).
Vec3 cube_uv_direction(int face, float u, float v);
// texkit's direction three.js's direction d shows (see above).
inline Vec3 from_threejs(Vec3 d)
{
    return { -d.z, d.y, d.x };
}

// The atlas of `env` (lod_max >= 4): the top tile its area average over each
// texel, the others ggx(unit direction in texkit's frame, roughness,
// out[channels]). Texels outside the tiles are 0. The same for any thread
// count.
using GgxAt = std::function<void(Vec3, double, double*)>;
Image render_cube_uv(const Environment& env, int lod_max, const GgxAt& ggx,
                     const Progress& progress = {});

} // namespace texkit::env
