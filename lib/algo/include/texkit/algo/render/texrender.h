// texrender: one object rendered with the mapping techniques texkit is made
// of. Every pixel is computed alone (the same bytes for any thread count):
//
//   texture filtering: the pixel's pre-image in the texture is the pixel
//     square mapped through the surface's tangent plane at the hit (its
//     projective map to the film, from the parameterisation's Ps and Pt:
//     ray differentials, exact for the plane), and texfilter's filters take
//     that footprint as they take a warp's;
//   bump mapping (Blinn 1978): N' = N + (Bs (N x Pt) - Bt (N x Ps)) / |N|
//     with N = Ps x Pt and Bs, Bt the height's central differences over the
//     footprint's extent (each height filtered like the colour);
//   normal maps: bump2normal's tangent-space normals (green towards +t; rgb
//     = n/2 + 1/2, or n itself in a float map) in the frame (Ps, N x Ps, N);
//   solid textures (Perlin 1985, Peachey 1985) at the 3D hit point,
//     band-limited by the pixel's size on the surface;
//   environment mapping (Blinn & Newell 1976, Miller & Hoffman 1984):
//     I = kd albedo D(N') + ks S(R), D an irradiance map (E/pi) looked up,
//     S a specular map looked up, or the mirror
//     reflection averaged by solid angle over the cone of the reflected
//     rays through the pixel's four corners; misses see the environment
//     through the cone of their own corner rays;
//   a distant light: kd albedo max(0, N'.L) + ks max(0, R.L)^exponent;
//   transparency (Gardner 1985): an opacity map's value a at the footprint,
//     the surface a over what the ray meets behind it (1 - a), up to four
//     surfaces deep.
// Without light or environment the object shows its texture unlit, so that
// a plane renders exactly as texfilter's --scene plane does.
#pragma once

#include "texkit/algo/env/envmap.h"
#include "texkit/algo/filter/texfilter.h"
#include "texkit/algo/render/scene.h"

namespace texkit::scene {

struct Material {
    const tf::Texture* albedo = nullptr;     // none: white
    double uv_scale_s = 1, uv_scale_t = 1;   // texture repeats along s and t
    const tf::Texture* bump       = nullptr; // height in its first channel
    double bump_scale             = 0.05;    // object units per unit of height
    const tf::Texture* normal_map = nullptr;
    bool normals_signed           = false;   // n as stored (float maps), else 2c - 1
    const tf::Texture* opacity    = nullptr; // its alpha, else its first channel
    SolidKind solid               = SolidKind::none;
    double solid_scale            = 1;    // solid texture frequency per object unit
    bool solid_antialias          = true; // band-limited by the pixel's size
    double kd = 1, ks = 0, exponent = 40;
};

struct Lighting {
    const env::Environment* env          = nullptr; // background and reflections
    const env::Environment* diffuse_map  = nullptr; // D(N): E(N)/pi looked up
    const env::Environment* specular_map = nullptr; // S(R) looked up
    bool light                           = false;
    V3 light_dir; // towards the light, unit
};

struct SceneOptions {
    tf::RenderOptions filter; // the filter, its LOD rule and anisotropy
    int samples = 1;          // per pixel along each axis
    Progress progress;
};

// RGBA: colour, and the object's coverage as alpha (premultiplied over
// black); with an environment the background is composited in and alpha
// is 1.
Image render_scene(const Object& object, const View& view, const Material& material,
                   const Lighting& lighting, int width, int height, const SceneOptions& opts,
                   tf::RenderStats* stats = nullptr);

} // namespace texkit::scene
