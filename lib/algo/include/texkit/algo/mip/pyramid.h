// MIP-map pyramids (Williams 1983): downsampling filters and level chains.
//
// Level sizes follow OIIO's maketx and OpenEXR's ROUND_DOWN rule: each level
// is floor(previous / 2) per axis, at least 1, down to 1x1
// (1000 -> 500 -> 250 -> 125 -> 62 -> 31 -> 15 -> 7 -> 3 -> 1).
// Each level is computed from the one before it, separably (rows, then
// columns), accumulating in double: a constant image stays exactly constant
// (for filters whose weights are positive or sum to 1: all of them), and
// the box filter keeps each level's mean equal to the source mean.
#pragma once

#include <string>
#include <vector>

#include "texkit/core/image.h"
#include "texkit/core/names.h"
#include "texkit/core/progress.h"
#include "texkit/core/wrap.h"

namespace texkit {

enum class Filter {
    box,         // exact area average; odd sizes use fractional area weights
    triangle,    // tent, radius 1 output texel
    lanczos3,    // sinc windowed by sinc, radius 3; sharp, slight ringing
    kaiser,      // sinc windowed by Kaiser (alpha 4), radius 3
    mitchell,    // Mitchell-Netravali B = C = 1/3, radius 2
    catmull_rom, // Catmull-Rom spline (B = 0, C = 1/2), radius 2
};

inline constexpr Named<Filter> filter_names[] = {
    { "box", Filter::box },           { "triangle", Filter::triangle },
    { "lanczos3", Filter::lanczos3 }, { "kaiser", Filter::kaiser },
    { "mitchell", Filter::mitchell }, { "catmull-rom", Filter::catmull_rom },
};
// The filter's support radius in output texels (box: 0.5).
double filter_radius(Filter f);
// The continuous filter kernel at x (output texels), not normalised.
double filter_eval(Filter f, double x);

// One axis of a resampling: output texel i is the sum over k of
// weight[offset[i] + k] * input[index[offset[i] + k]], k < count[i].
// Indices are already wrapped; taps falling on black are left out.
struct Resample1D {
    int in_size = 0, out_size = 0;
    std::vector<int> offset, count, index;
    std::vector<double> weight;
};
Resample1D make_resample(int in_size, int out_size, Filter f, Wrap w);

// Resizes img to width x height with the filter (intended for shrinking;
// an axis whose size does not change is copied exactly).
Image resample(const Image& img, int width, int height, Filter f, Wrap2D wrap);

// Resamples an image whose rows arrive in bands, top to bottom, holding
// only the input rows still needed (already filtered along x), so that a
// pipeline never needs the whole input. Gives the same result as resample().
class RowResampler {
public:
    RowResampler(const Image& proto, int in_width, int in_height, int out_width, int out_height,
                 Filter f, Wrap2D wrap);
    // Rows [y0, y0 + band.height) of the input; bands in order.
    void add_rows(int y0, const Image& band);
    // How many rows from the top of the result are complete, and the result
    // so far (its first rows_ready() rows are final).
    int rows_ready() const { return ready_top_; }
    const Image& partial() const { return out_; }
    // The result, once every input row has been added.
    Image finish();

private:
    Resample1D rx_, ry_;
    bool same_x_;
    Image out_;
    std::vector<PixelVector> cache_; // filtered input rows still needed
    std::vector<int> users_;         // pending uses of each input row
    std::vector<int> need_max_;      // the last input row each output needs
    std::vector<char> done_;
    int arrived_   = 0;
    int ready_top_ = 0;
};

// The MIP sizes for a w x h image, level 0 first, ending at 1x1.
std::vector<std::pair<int, int>> mip_sizes(int width, int height);

struct PyramidOptions {
    Filter filter = Filter::box;
    Wrap2D wrap; // border handling of the wider filters
    // Straight (unassociated) alpha: colour is filtered weighted by alpha
    // (as premultiplied colour is), so transparent texels do not darken
    // the partly covered ones; see weight_by_alpha.
    bool alpha_weighted = false;
    Progress progress;
};

// Every level of the pyramid, level 0 (the input, moved in) first.
std::vector<Image> build_pyramid(Image level0, const PyramidOptions& opts);

// Alpha-weighted filtering of straight colour, as two steps around any
// linear filter: weight_by_alpha turns each texel into (c w, w) with
// w = e + (1 - e) a (e = 2^-16, so fully transparent texels keep a
// colour of their own, weighted by e); unweight_by_alpha turns the filtered
// (C, W) back into (C / W, (W - e) / (1 - e)). An opaque texel (a = 1) is
// unchanged exactly both ways. No-ops without an alpha channel.
void weight_by_alpha(Image& img);
void unweight_by_alpha(Image& img);
// Colour times alpha (straight to premultiplied); no-op without alpha.
void premultiply_alpha(Image& img);
// Colour divided by alpha (premultiplied to straight); colour 0 where alpha
// is 0 (nothing is left to divide); no-op without alpha.
void unpremultiply_alpha(Image& img);

// The share of texels whose alpha is above `ref` (alpha testing's
// coverage); 0 without an alpha channel.
double alpha_coverage(const Image& img, double ref);
// Scales the level's alpha (clamped to [0, 1]) so that its coverage at
// `ref` is `target` as nearly as its texels allow (within one texel, ties
// apart), as texconv -keepcoverage and nvtt do for alpha-tested MIPs.
void keep_alpha_coverage(Image& img, double ref, double target);

// How a normal map stores its unit vectors.
enum class NormalEncoding {
    unorm, // rgb = n * 0.5 + 0.5 (integer files)
    snorm, // rgb = n, in [-1, 1] (float files)
};

// A pyramid of a unit normal map (xyz in channels 0-2): the vectors are
// averaged (each level from the unnormalised means of the one before, so a
// level's mean is the mean over its footprint in level 0), then each level
// is renormalised. With variance_alpha, the alpha channel (added if absent)
// holds Toksvig's 1 - |mean normal|: 0 where the normals agree, growing
// where detail was averaged away. The levels are stored `out` (a GPU
// format's unorm), or as the input was.
std::vector<Image> build_normal_pyramid(Image level0, NormalEncoding in, NormalEncoding out,
                                        bool variance_alpha, const PyramidOptions& opts);
inline std::vector<Image> build_normal_pyramid(Image level0, NormalEncoding enc,
                                               bool variance_alpha, const PyramidOptions& opts)
{
    return build_normal_pyramid(std::move(level0), enc, enc, variance_alpha, opts);
}

// Decodes normals stored with `enc` to vectors in [-1, 1] (channels 0-2).
// A two-channel map (x and y, as BC5 and bump2normal --two-channel store
// them) becomes three, z = sqrt(1 - x^2 - y^2) rebuilt as a shader would.
void decode_normals(Image& img, NormalEncoding enc);
// The header of the decoded normals: a two-channel map's gains z.
Image normal_proto(const Image& header);
// One output level of a normal-map pyramid from its unnormalised mean
// vectors: renormalised, re-encoded, with Toksvig alpha if asked.
Image normal_level(const Image& raw, NormalEncoding enc, bool variance_alpha);

// Williams' (1983) packed layout of a pyramid in one 2W x 2H single-channel
// image: level 0's R plane top-left, G top-right, B bottom-left, and the
// next level recursively in the bottom-right quadrant. One-channel images
// use the same values in all three planes.
Image williams_layout(const std::vector<Image>& levels);

// Per-channel mean of an image, summed in double in a fixed order.
std::vector<double> channel_means(const Image& img);
// Adds img's per-channel sums to `sums` (sized to the channel count), row
// sums first, then rows in order: the same total for any thread count.
void add_channel_sums(const Image& img, std::vector<double>& sums);

} // namespace texkit
