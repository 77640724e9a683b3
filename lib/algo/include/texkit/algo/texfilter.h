// texfilter: a texture seen through a warp, with every classic texture
// filter, and each measured against the exact area-weighted answer.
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
#include <string>
#include <vector>

#include "texkit/core/image.h"
#include "texkit/core/progress.h"
#include "texkit/core/wrap.h"

namespace texkit::tf {

struct Vec2 {
    double x = 0, y = 0;
};

// A 3x3 projective matrix acting on column vectors (x, y, 1).
struct Mat3 {
    double m[3][3] = { { 1, 0, 0 }, { 0, 1, 0 }, { 0, 0, 1 } };
    Vec2 apply(Vec2 p) const;  // with the division by the third component
};
Mat3 inverse(const Mat3& a);  // throws Error when singular
Mat3 multiply(const Mat3& a, const Mat3& b);

// The projective map that sends the texture corners (0,0), (w,0), (0,h),
// (w,h) to q[0..3] (Heckbert's square-to-quad map, scaled to w x h).
// Throws a usage Error when three of the points are collinear.
Mat3 homography_from_quad(double w, double h, const std::array<Vec2, 4>& q);

// The pixel's pre-image.
struct Footprint {
    Vec2 centre;                    // pre-image of the sample point (texels)
    double dudx = 0, dvdx = 0;      // d(texel)/d(output pixel)
    double dudy = 0, dvdy = 0;
    int corners = 0;                // pre-image polygon, convex, at most 6
    Vec2 polygon[6];
    double coverage = 0;            // 0: nothing of the texture in this pixel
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
    virtual ~Warp() = default;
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
// any) is 0 sees nothing. Derivatives
// are central differences with the neighbours (one-sided at borders); the
// pre-image polygon joins the uv of the pixel's four corners, each the mean
// of the pixels around that corner.
class UVMapWarp : public Warp {
public:
    UVMapWarp(const Image& uv, int tex_width, int tex_height);
    Footprint footprint(int x, int y) const override;

private:
    const Image& uv_;
    double sx_, sy_;
    int u_ = 0, v_ = 1;  // the channels holding u and v
    Vec2 texel(int x, int y) const;    // the pixel's uv in texels
    bool valid(int x, int y) const;
};

enum class FilterKind { point, bilinear, box, mip_nearest, trilinear, sat, aniso, ewa, exact };
FilterKind parse_filter_kind(const std::string& name);  // throws a usage Error
const char* filter_kind_name(FilterKind f);

// How mip-nearest and trilinear choose the level from the Jacobian:
//   williams: log2 of the longer derivative vector, max(|dP/dx|, |dP/dy|)
//             (Williams 1983, Heckbert 1983; the default)
//   pbrt:     log2(2 max(|du/dx|, |dv/dx|, |du/dy|, |dv/dy|)) (pbrt-v3's
//             trilinear MIPMap::Lookup)
//   oiio:     log2(max(|du/dx|, |dv/dx|, |du/dy|, |dv/dy|)) (OIIO's
//             TextureSystem with mipmode trilinear)
enum class LodConvention { williams, pbrt, oiio };
LodConvention parse_lod_convention(const std::string& name);
double level_of_detail(const Footprint& f, LodConvention c);

// The pixel's footprint ellipse, the image of the unit circle under the
// Jacobian: its semi-axes (the singular values, major >= minor) and the unit
// direction of the major axis in texture space.
void ellipse_axes(const Footprint& f, double& major, double& minor, Vec2& dir);

// A summed-area table of texel integrals, (w+1) x (h+1) per channel in
// double, I(x, y) = sum over texels left of x and above y; the integral over
// any real rectangle (wrapped) is exact for the box-reconstructed texture.
struct AreaTable {
    int width = 0, height = 0, channels = 0;
    std::vector<double> sums;  // ((y * (width + 1)) + x) * channels + c
};
AreaTable area_table(const Image& img);
// From mksat's output (float or double table, with texkit:sat_offset if it
// has one); checked against `texture`, whose values it must sum.
AreaTable area_table_from_sat(const Image& sat, const Image& texture,
                              const std::string& sat_name);
// From mksat's uint32 table (8/16-bit code values summed modulo 2^32, read
// exactly): each texel's code is recovered from the differences of four
// entries (exact modulo 2^32), divided by `code_max` (255 or 65535) and
// summed again in double. Checked against `texture` the same way.
AreaTable area_table_from_uint32(const std::vector<uint32_t>& table, int width, int height,
                                 int channels, double code_max, const Image& texture,
                                 const std::string& sat_name);

// The texture as every filter sees it: its MIP levels (level 0 first), the
// wrap, and the tables the summed filters need (built by prepare()).
class Texture {
public:
    Texture(std::vector<Image> levels, Wrap2D wrap);
    // Builds what `filter` needs (row prefix sums, the area table); call
    // before rendering from several threads. `sat` replaces a built table.
    void prepare(FilterKind filter, const AreaTable* sat = nullptr);

    const std::vector<Image>& levels() const { return levels_; }
    const Image& base() const { return levels_[0]; }
    Wrap2D wrap() const { return wrap_; }
    int channels() const { return levels_[0].channels; }

    // Each filter, writing channels() floats to out; returns the number of
    // texel (or table) values it read.
    long point(const Footprint& f, float* out) const;
    long bilinear(const Footprint& f, float* out) const;
    long box(const Footprint& f, float* out) const;
    long mip_nearest(const Footprint& f, LodConvention c, float* out) const;
    long trilinear(const Footprint& f, LodConvention c, float* out) const;
    long sat(const Footprint& f, float* out) const;
    long aniso(const Footprint& f, int max_aniso, float* out) const;
    long ewa(const Footprint& f, int max_aniso, float* out) const;
    long exact(const Footprint& f, float* out) const;

private:
    std::vector<Image> levels_;
    Wrap2D wrap_;
    std::vector<double> row_prefix_;  // (w+1) per row and channel: texel sums
    AreaTable table_;
    std::vector<double> mean_;  // per channel, for unbounded footprints
    bool limit(const Footprint& f, float* out) const;
    long bilinear_at(int level, double u, double v, double* acc, double weight) const;
    long trilinear_at(double lod, double u, double v, double* acc, double weight) const;
    long ewa_level(int level, const Footprint& f, double axes[4], double* acc) const;
    double row_integral(int row, double x, int c) const;   // wrapped, texel units
    double table_integral(double x, double y, int c) const;
};

// The Gaussian weights of the EWA filter, w(r^2) = exp(-alpha r^2) -
// exp(-alpha) over r^2 in [0, 1) (Greene & Heckbert 1986; alpha = 2).
constexpr int EWA_TABLE_SIZE = 256;
const float* ewa_weights();
// The ellipse radius, in pixels, that gives those weights the second
// moments of the pixel square (1/12 per axis): about 0.78.
double ewa_radius();

struct RenderOptions {
    FilterKind filter = FilterKind::ewa;
    LodConvention lod = LodConvention::williams;
    int max_aniso = 16;
    Progress progress;  // the fraction of pixels rendered
};
struct RenderStats {
    double seconds = 0;
    double reads_per_pixel = 0;  // texel or table values read
};

// The texture through the warp: width x height, the texture's channels plus
// alpha (coverage) if it has none.
Image render(const Texture& tex, const Warp& warp, int width, int height,
             const RenderOptions& opts, RenderStats* stats = nullptr);

// RMSE and PSNR (peak 1) of a against b over their colour channels (alpha
// left out).
struct Difference {
    double rmse = 0, psnr = 0;
};
Difference difference(const Image& a, const Image& b);

// Result, reference and a heat map of |result - reference| (black, red,
// yellow, white at 0, 1/12, 1/6 and 1/4 and above) side by side.
Image comparison_sheet(const Image& result, const Image& reference);

}  // namespace texkit::tf
