// texrender's scene: one object seen by one camera, the surface's own
// parameterisation (s, t) for texture mapping, and Perlin's solid textures.
//
// World frame: texkit's (+Y up, right-handed; the environment tools' frame,
// envmap.h), units of the object's size. Every object's parameterisation is
// oriented so that N = Ps x Pt points out of it, as Blinn's bump formula
// assumes.
#pragma once

#include <cmath>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "texkit/algo/filter/warp.h"
#include "texkit/core/names.h"

namespace texkit::scene {

using V3 = Vec3d; // points, normals and ray directions

// The objects, each centred on the origin:
//   plane:  the ground y = 0, infinite; s = x + 1/2, t = -z / aspect (one
//           texture width per unit, texels square: aspect is the texture's
//           height over its width), so that texfilter's --scene plane is
//           this plane seen from (0, height, 0) looking towards -Z.
//   sphere: radius 1; s the longitude (0 and 1 at -Z, 1/2 facing +Z,
//           growing towards +X there), t the latitude (0 at the south pole).
//   torus:  around +Y, radii 1 (to the tube's centre) and 0.4 (the tube);
//           s around the axis (as the sphere's), t around the tube (0 at
//           the outer equator, 1/4 at its top).
//   cube:   [-1, 1]^3, each face carrying the whole texture, upright (t up)
//           seen from outside, the top face with t towards -Z.
//   teapot: Newell's 32 bicubic Bezier patches, each carrying the whole
//           texture over its own (s, t) (as Catmull mapped his patches);
//           half size, upright (+Y), spout towards +X, centred in height.
//           Hit through a tessellation (16 x 16 cells a patch) refined by
//           Newton's method on the patch itself, so the hit, its normal
//           and its derivatives are the exact surface's.
enum class ObjectKind { plane, sphere, torus, cube, teapot };
inline constexpr Named<ObjectKind> object_kind_names[] = {
    { "plane", ObjectKind::plane },   { "sphere", ObjectKind::sphere },
    { "torus", ObjectKind::torus },   { "cube", ObjectKind::cube },
    { "teapot", ObjectKind::teapot },
};

// A point of the surface: where, its outward unit normal, the derivatives
// of the position along s and t, and its parameters (face: the cube's).
struct SurfacePoint {
    V3 P, N, Ps, Pt;
    double s = 0, t = 0;
    int face = 0;
};

// Cook's displacement mapping: every point moved along its normal by
// scale x height(face, s, t) before visibility, so silhouettes change. The
// displaced surface is tessellated (resolution x resolution cells a face)
// for visibility; the hit's position, normal and derivatives are then the
// displaced surface's own at the hit's (s, t) (derivatives by central
// differences of the displaced position).
struct Displacement {
    std::function<double(int face, double s, double t)> height; // empty: none
    double scale   = 0;
    int resolution = 256;
};

struct Mesh; // the tessellation and its bounding-volume hierarchy

class Object {
public:
    // Throws a usage Error for a displaced plane (it is infinite).
    explicit Object(ObjectKind kind, double plane_aspect = 1, Displacement displacement = {});
    ~Object();
    Object(Object&&) noexcept;
    ObjectKind kind() const { return kind_; }
    int faces() const; // parameter domains: 6 for the cube, 32 for the teapot
    // The nearest hit of the ray o + d l (l > 1e-9, d of any length) with
    // its distance l; false when it misses.
    bool intersect(V3 o, V3 d, double& l, SurfacePoint& hit) const;
    // The surface at (face, s, t).
    SurfacePoint at(int face, double s, double t) const;
    // The radius of a sphere about the origin holding it (plane: 0).
    double bounding_radius() const;

private:
    ObjectKind kind_;
    double aspect_;
    Displacement disp_;
    std::unique_ptr<Mesh> mesh_; // teapot or displaced objects
    std::vector<bool> flip_;     // teapot patches whose s runs backwards
    double radius_ = 0;
    SurfacePoint surface(int face, double s, double t) const; // undisplaced
    SurfacePoint patch(int face, double s, double t) const;   // teapot
    void build_mesh();
    void orient_patches(); // flip_: each patch's Ps x Pt pointing out
    bool intersect_mesh(V3 o, V3 d, double& l, SurfacePoint& hit) const;
};

// Blinn's perturbed normal (1978) for a height B over the surface at sp
// with derivatives Bs = dB/ds, Bt = dB/dt: N' = N + (Bs (N x Pt) - Bt (N x
// Ps)) / |N|, N = Ps x Pt, normalised (sp.N where Ps x Pt vanishes).
V3 blinn_normal(const SurfacePoint& sp, double Bs, double Bt);

// A pinhole camera at `eye` looking at `target` (up: +Y, or +Z looking
// straight down or up) with a vertical field of view in degrees; or an
// orthographic one looking along -Z whose frame's shorter side spans
// 2 `half_size` units.
struct CameraSpec {
    bool orthographic = false;
    V3 eye { 0, 0, 4 }, target { 0, 0, 0 };
    double fov       = 35;
    double half_size = 1;
};

class View {
public:
    // Throws a usage Error for a degenerate camera (eye on the target, a
    // field of view outside (0, 180)).
    View(const CameraSpec& cam, int width, int height);
    // The ray through film position (x, y) in pixels (pixel (i, j) covers
    // [i, i+1] x [j, j+1], row 0 at the top): origin and direction (unit).
    void ray(double x, double y, V3& origin, V3& dir) const;
    // The map from a texture plane to the film: texel (u, v) at world point
    // q + u pu + v pv, as the homography texfilter's warps take
    // (texture -> output pixels).
    tf::Mat3 texture_to_film(V3 q, V3 pu, V3 pv) const;
    bool orthographic() const { return ortho_; }
    V3 eye() const { return eye_; }

private:
    bool ortho_;
    V3 eye_, fwd_, right_, up_;
    double focal_ = 1, scale_ = 1; // pixels per unit at distance 1 / per unit
    double cx_ = 0, cy_ = 0;
};

// Perlin's improved gradient noise (2002: quintic fade, his 12 edge
// gradients; a fixed permutation of 0..255 made by a seeded shuffle): in [-1, 1], 0 at every
// lattice point, C2 continuous.
double perlin(V3 p);
// Sum over octaves k of |perlin(2^k p)| / 2^k, band-limited: octaves whose
// wavelength is below two `footprint`s (world units at p, frequency 1 in
// octave 0) are left out, the last one faded in, so a receding surface
// does not alias.
double turbulence(V3 p, double footprint, int octaves = 8);

// Solid textures evaluated at a 3D point (Perlin 1985, Peachey 1985), RGB
// in [0, 1]: marble (veins of sin(x + turbulence)), wood (rings about +Y
// perturbed by noise), noise (0.5 + perlin/2, grey), turbulence (grey).
enum class SolidKind { none, marble, wood, noise, turbulence };
inline constexpr Named<SolidKind> solid_kind_names[] = {
    { "marble", SolidKind::marble },
    { "wood", SolidKind::wood },
    { "noise", SolidKind::noise },
    { "turbulence", SolidKind::turbulence },
};
void solid_texture(SolidKind kind, V3 p, double footprint, float rgb[3]);

} // namespace texkit::scene
