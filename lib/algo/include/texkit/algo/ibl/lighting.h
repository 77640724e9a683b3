// The prefiltered lighting a real-time renderer reads, as values: a GGX
// roughness chain (diffuse-convolve --mips, a bundle's specular map) and a
// bundle's whole set (the chain, the glTF light's chain, the irradiance
// cube and the SH), made from one tree of texels; and texrender's maps.
// Writing them is the caller's (diffuse-convolve's runs).
#pragma once

#include <utility>
#include <vector>

#include "texkit/algo/env/envmap.h"
#include "texkit/algo/ibl/cube_uv.h"
#include "texkit/algo/ibl/irradiance.h"
#include "texkit/algo/ibl/roughness.h"
#include "texkit/core/image.h"
#include "texkit/core/progress.h"

namespace texkit::env {

// A chain's levels: level 0 the environment itself (area-filtered), level
// k its GGX prefilter at roughness[k] (alpha = roughness^2).
struct GgxChainSpec {
    Layout layout         = Layout::vstrip;      // latlong: one image a level; else six faces
    Convention convention = Convention::openexr; // the output's frame
    // A lat-long level 0's frame (the environment's; lat-long maps are the
    // same image in every frame, but the resampling follows it).
    Convention level0_convention = Convention::openexr;
    std::vector<std::pair<int, int>> sizes; // each level's (a cube: the face's)
    std::vector<float> roughness;           // each level's
    // What a GGX texel costs against level 0's ~16 samples, for the
    // progress shares: ~1000 nodes of the tree, or half the input's texels.
    double ggx_texel_cost = 1000;
};

// levels[k][face] (one face for a lat-long); `proto`: the channels and
// metadata of the maps (the environment's, alpha convolved as colour).
std::vector<std::vector<Image>> ggx_chain(const Environment& env, const Image& proto,
                                          const GgxChainSpec& spec, const GgxAt& ggx,
                                          const Progress& progress = {});

// The proto a convolved map is made on, from the environment's (or the
// SH's): its channels, every one convolved alike (no alpha), named R, G,
// B ... when the names do not fit.
Image lighting_proto(Image proto);

// A real-time renderer's set from one environment.
struct LightingSpec {
    Convention convention = Convention::gl; // the cubes' frame
    std::vector<std::pair<int, int>> sizes; // the chain's levels (faces)
    RoughnessMapping mapping = RoughnessMapping::linear;
    double tolerance         = 0.01;  // the chain's, against the texel-by-texel sum
    bool linear_chain        = false; // also a chain at k / (levels - 1) (the glTF light)
    int irradiance_size      = 32;
    int sh_order             = 2;
    double sh_window         = 0; // > 0: the cutoff (window_sh)
    bool sh_window_auto      = false;
};
struct LightingSet {
    std::vector<std::vector<Image>> specular; // [level][face]
    std::vector<float> roughness;             // each level's
    // With linear_chain: the chain at linear roughness (the specular chain
    // itself when the mapping is linear).
    std::vector<std::vector<Image>> specular_linear;
    std::vector<Image> irradiance; // six faces of E / pi
    ShCoefficients sh;             // of the radiance, windowed as asked
    double sh_window = 0;          // the window sh_window_auto chose
};
// The tree is built once for both chains and, above 2048x1024 texels, the
// irradiance (within 1e-3 of the exact sum; below that the exact sum,
// whose horizon costs less than the tree's search there: 0.8 against 1.4 s
// at 1024x512, 6-7 against 3.5-3.8 s at 4096x2048).
LightingSet make_lighting_set(const Environment& env, const LightingSpec& spec,
                              const Progress& progress = {});

// An offline renderer's lighting (texrender's), as lat-long environments
// looked up bilinearly like any other:
// - the exact irradiance over pi (diffuse-convolve --method exact's map),
//   `width` x `width`/2: at 128 wide on OpenEXR's Kerner map 3e-4 from the
//   exact value on average, 2.3% at most (where the sun crosses N's
//   horizon), at a few hundredths of the cost of the sum per pixel;
// - Karis's split-sum GGX prefilter at `roughness` (alpha = roughness^2)
//   from the GGX tree within `tolerance`, on a lat-long fine enough for the
//   lobe (about 4 texels across its width, 64 to 512 wide).
Environment irradiance_latlong(const Environment& env, int width = 128);
Environment ggx_latlong(const Environment& env, double roughness, double tolerance = 0.01);

} // namespace texkit::env
