// texfilter's filters: a texture seen through a warp (warp.h), with every
// classic texture filter, and each measured against the exact
// area-weighted answer. Coordinates and footprints: warp.h.
#pragma once

#include <array>
#include <memory>
#include <string>
#include <vector>

#include "texkit/algo/filter/area_table.h"
#include "texkit/algo/filter/warp.h"
#include "texkit/core/image.h"
#include "texkit/core/names.h"
#include "texkit/core/progress.h"
#include "texkit/core/wrap.h"

namespace texkit::tf {

enum class FilterKind { point, bilinear, box, mip_nearest, trilinear, sat, aniso, ewa, exact };
inline constexpr Named<FilterKind> filter_kind_names[] = {
    { "point", FilterKind::point },
    { "bilinear", FilterKind::bilinear },
    { "box", FilterKind::box },
    { "mip-nearest", FilterKind::mip_nearest },
    { "trilinear", FilterKind::trilinear },
    { "sat", FilterKind::sat },
    { "aniso", FilterKind::aniso },
    { "ewa", FilterKind::ewa },
    { "exact", FilterKind::exact },
};

// How mip-nearest and trilinear choose the level from the Jacobian:
//   williams: log2 of the longer derivative vector, max(|dP/dx|, |dP/dy|)
//             (Williams 1983, Heckbert 1983; the default)
//   pbrt:     log2(2 max(|du/dx|, |dv/dx|, |du/dy|, |dv/dy|)) (pbrt-v3's
//             trilinear MIPMap::Lookup)
//   oiio:     log2(max(|du/dx|, |dv/dx|, |du/dy|, |dv/dy|)) (OIIO's
//             TextureSystem with mipmode trilinear)
enum class LodConvention { williams, pbrt, oiio };
inline constexpr Named<LodConvention> lod_convention_names[] = {
    { "williams", LodConvention::williams },
    { "pbrt", LodConvention::pbrt },
    { "oiio", LodConvention::oiio },
};
double level_of_detail(const Footprint& f, LodConvention c);

// The pixel's footprint ellipse, the image of the unit circle under the
// Jacobian: its semi-axes (the singular values, major >= minor) and the unit
// direction of the major axis in texture space.
void ellipse_axes(const Footprint& f, double& major, double& minor, Vec2& dir);

// A summed-area table of texel integrals, (w+1) x (h+1) per channel in
// double, I(x, y) = sum over texels left of x and above y; the integral over
// any real rectangle (wrapped) is exact for the box-reconstructed texture.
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
    std::vector<double> row_prefix_; // (w+1) per row and channel: texel sums
    AreaTable table_;
    std::vector<double> mean_; // per channel, for unbounded footprints
    bool limit(const Footprint& f, float* out) const;
    long bilinear_at(int level, double u, double v, double* acc, double weight) const;
    long trilinear_at(double lod, double u, double v, double* acc, double weight) const;
    long ewa_level(int level, const Footprint& f, double axes[4], double* acc) const;
    double row_integral(int row, double x, int c) const; // wrapped, texel units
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
    int max_aniso     = 16;
    Progress progress; // the fraction of pixels rendered
};
struct RenderStats {
    double seconds         = 0;
    double reads_per_pixel = 0; // texel or table values read
};

// One pixel's filtered value (channels() floats into v) over footprint f
// (moved and sized by bound_footprint first); returns the values read.
long filter_footprint(const Texture& tex, const RenderOptions& o, Footprint f, float* v);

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

} // namespace texkit::tf
