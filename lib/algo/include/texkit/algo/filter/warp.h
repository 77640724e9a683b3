// Warps for texfilter: how each output pixel maps into the texture.
//
// Coordinates: texture positions are in level-0 texels, texel (i, j)
// covering [i, i+1] x [j, j+1] (centre at +0.5, row 0 at the top); output
// pixel (x, y) covers [x, x+1] x [y, y+1] in the same convention.
//
// A warp gives, per output pixel, its footprint: the pre-image of the pixel
// sample point (the pixel centre, or for a pixel the horizon crosses the
// centroid of its part in front), the Jacobian of the output-to-texture map
// there, and the pre-image polygon of the pixel square (convex). `coverage`
// is the fraction of the pixel in front of the horizon; every filter's
// colour is multiplied by it and it is the output alpha (times the
// texture's own alpha), so pixels beyond the horizon are 0 with alpha 0
// whatever the filter. The pre-image of a pixel the horizon crosses is
// unbounded; its polygon is the part at least HORIZON_MARGIN pixels from
// the horizon, and the area filters (box, sat, exact) take the limit
// instead: the texture's mean for periodic and mirror wraps, 0 when an axis
// is black.
#pragma once

#include <array>
#include <memory>
#include <vector>

#include "texkit/core/image.h"
#include "texkit/core/math.h"
#include "texkit/core/wrap.h"

namespace texkit::tf {

using Vec2 = Vec2d; // texel and pixel positions

// A 3x3 projective matrix acting on column vectors (x, y, 1).
struct Mat3 {
    double m[3][3] = { { 1, 0, 0 }, { 0, 1, 0 }, { 0, 0, 1 } };
    Vec2 apply(Vec2 p) const; // with the division by the third component
};
Mat3 inverse(const Mat3& a); // throws Error when singular
Mat3 multiply(const Mat3& a, const Mat3& b);

// The projective map that sends the texture corners (0,0), (w,0), (0,h),
// (w,h) to q[0..3] (Heckbert's square-to-quad map, scaled to w x h).
// Throws a usage Error when three of the points are collinear.
Mat3 homography_from_quad(double w, double h, const std::array<Vec2, 4>& q);

// The pixel's pre-image.
struct Footprint {
    Vec2 centre;               // pre-image of the sample point (texels)
    double dudx = 0, dvdx = 0; // d(texel)/d(output pixel)
    double dudy = 0, dvdy = 0;
    int corners = 0; // pre-image polygon, convex, at most 6
    Vec2 polygon[6];
    double coverage = 0; // 0: nothing of the texture in this pixel
    // The pixel reaches the horizon: its whole pre-image is unbounded (the
    // polygon is then the part at least HORIZON_MARGIN pixels from it).
    bool unbounded = false;
};

// The bounding rectangle of a footprint's polygon.
struct Bounds {
    double u0 = 0, v0 = 0, u1 = 0, v1 = 0;
};
Bounds bounds(const Footprint& f);

// The same footprint, moved and sized so that no filter's work depends on
// where the UVs put it or how large they make it: periodic and mirror
// footprints move by whole periods next to the texture, clamp and black ones
// lying wholly off one side move by whole texels up to that edge (the
// texels they cover keep their values), so every filter's result is the
// same. With `shrink`, a bounded footprint larger than the texture is
// scaled about its centre to the texture's size (as EWA shrinks its
// ellipse): the cost of box, sat and exact stays bounded by the texture.
Footprint bound_footprint(Footprint f, int width, int height, Wrap2D wrap, bool shrink);

// The part of an output pixel kept before the horizon, in pixels.
constexpr double HORIZON_MARGIN = 1.0 / 16.0;

class Warp {
public:
    virtual ~Warp()                                 = default;
    virtual Footprint footprint(int x, int y) const = 0;
};

// output = H(texture): H maps texel positions to output pixel positions.
class PerspectiveWarp : public Warp {
public:
    explicit PerspectiveWarp(const Mat3& texture_to_output);
    Footprint footprint(int x, int y) const override;

private:
    Mat3 to_texture_;   // output -> texture (homogeneous)
    double margin_ = 0; // q below which a point is too near the horizon
    Footprint at(Vec2 sample) const;
};

// A camera looking over an infinite ground plane that carries the texture
// (the classic checkerboard scene): camera `height` above the ground in
// texture widths, pitched `tilt` degrees below the horizon, vertical field
// of view `fov` degrees; the texture lies with its bottom edge below the
// camera, its top edge away from it, centred left to right.
struct Camera {
    double height = 0.1, tilt = 20, fov = 60;
};
// Throws a usage Error for a camera that cannot see the ground.
Mat3 plane_scene(const Camera& cam, int tex_width, int tex_height, int out_width,
                 int out_height);

// Per-pixel texture coordinates from a render's UV pass: the channels named
// u and v (else the first two that are not alpha), in [0, 1] (v = 0 at the
// texture's bottom row, as renderers store them); a pixel whose alpha (if
// any) is 0 sees nothing. Derivatives are central differences with the
// neighbours (one-sided at borders); the pre-image polygon joins the uv of
// the pixel's four corners, each the mean of the pixels around that corner.
class UVMapWarp : public Warp {
public:
    UVMapWarp(const Image& uv, int tex_width, int tex_height);
    Footprint footprint(int x, int y) const override;

private:
    const Image& uv_;
    double sx_, sy_;
    int u_ = 0, v_ = 1;             // the channels holding u and v
    Vec2 texel(int x, int y) const; // the pixel's uv in texels
    bool valid(int x, int y) const;
};

// The area of a polygon of n corners (either orientation).
double polygon_area(const Vec2* p, int n);

} // namespace texkit::tf
