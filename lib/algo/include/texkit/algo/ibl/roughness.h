// Which roughness each level of a prefiltered specular chain holds: the
// mapping a consumer's shader inverts to pick a level for a material's
// perceptual roughness r (GGX alpha = r^2). Level 0 is the environment
// itself in every mapping (Unreal's formula gives it r <= 0.03 on faces
// of 128 or more, a lobe narrower than a texel).
//
//   linear    r = k / (n - 1), n the levels kept (--min-size); the glTF
//             Sample Viewer's lod = r (n - 1).
//   filament  cmgen's (tools/cmgen/src/cmgen.cpp: lodToPerceptualRoughness
//             of k / (n - 1)), r = 1 - sqrt(1 - k / (n - 1)), which
//             Filament's shaders invert as lod = (n - 1) r (2 - r)
//             (shaders/src/light_indirect.fs, perceptualRoughnessToLod).
//   threejs   three.js's PMREM (src/renderers/shaders/ShaderChunk/
//             cube_uv_reflection_fragment.glsl.js, roughnessToMip): the
//             level whose face is 2^m texels holds the r that
//             roughnessToMip maps to m (m >= 4: r = 2^(-m/2) / 1.16 below
//             0.21; three.js keeps 16^2 faces for its rougher levels, m =
//             3 .. -2 at r = 0.305 .. 1: here the smaller faces take them).
//   unreal    Unreal Engine 4's reflection captures (Engine/Shaders/Private/
//             ReflectionEnvironmentShared.ush, ComputeReflectionCapture-
//             RoughnessFromMip): the level of face 2^m holds
//             r = 2^((1 - m) / 1.2), at most 1 (its inverse is
//             ComputeReflectionCaptureMipFromRoughness).
// threejs and unreal are set by a level's face size alone, so they are for
// cube maps.
#pragma once

#include <string>
#include <vector>

#include "texkit/core/names.h"

namespace texkit::env {

enum class RoughnessMapping { linear, filament, threejs, unreal };
inline constexpr Named<RoughnessMapping> roughness_mapping_names[] = {
    { "linear", RoughnessMapping::linear },
    { "filament", RoughnessMapping::filament },
    { "threejs", RoughnessMapping::threejs },
    { "unreal", RoughnessMapping::unreal },
};

// Level k of the n prefiltered levels, its face `face_size` texels wide.
double level_roughness(RoughnessMapping mapping, int k, int n, int face_size);

// The roughness three.js's roughnessToMip maps to m (1 for m <= -2;
// 0.21 for m = 4, the lower end of its step).
double threejs_mip_roughness(double m);

// The roughnesses as texkit:roughness holds them: "%g" each, spaced
// ("0 0.293 1").
std::string roughness_text(const std::vector<double>& roughness);

// What the consumer's shader computes for a perceptual roughness r, as
// published: linear and filament, the level (fractional) of a chain of n;
// threejs, log2 of the face size it reads; unreal, the mip index (0 the
// top) in a chain of n levels down to 1x1 (top face 2^(n-1)).
double consumer_level(RoughnessMapping mapping, double r, int n);

} // namespace texkit::env
