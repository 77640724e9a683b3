// Height maps to tangent-space normal maps (Blinn 1978 bump mapping).
//
// A height map B(x, y) (texel units; row 0 at the top) displaces a flat
// surface. Its gradient is taken by finite differences with a separable
// kernel of unit gain: on a ramp B = a*x every kernel gives dB/dx = a
// exactly (GIMP's plug-in and nvtt overstate slopes by their kernel sums;
// texkit does not). With s the height scale, the unit normal is
//     n = normalize(-s dB/dx, -s dB/dy_up, 1),
// y_up pointing to the top row (OpenGL / glTF / Blender convention: +green
// means the surface faces the top of the image). DirectX flips green.
#pragma once

#include <string>
#include <vector>

#include "texkit/core/image.h"
#include "texkit/core/names.h"
#include "texkit/core/wrap.h"

namespace texkit {

enum class Kernel {
    central, // (h[x+1] - h[x-1]) / 2
    sobel,   // central difference, smoothed [1 2 1]/4 across
    scharr,  // central difference, smoothed [3 10 3]/16 across
    prewitt, // central difference, smoothed [1 1 1]/3 across
    k5x5,    // 4th-order difference [1 -8 0 8 -1]/12, smoothed [1 4 6 4 1]/16
    k7x7,    // 6th-order difference [-1 9 -45 0 45 -9 1]/60, smoothed binomial/64
};
inline constexpr Named<Kernel> kernel_names[] = {
    { "central", Kernel::central }, { "sobel", Kernel::sobel }, { "scharr", Kernel::scharr },
    { "prewitt", Kernel::prewitt }, { "5x5", Kernel::k5x5 },    { "7x7", Kernel::k7x7 },
};

enum class NormalConvention { opengl, directx };
inline constexpr Named<NormalConvention> normal_convention_names[] = {
    { "opengl", NormalConvention::opengl },
    { "directx", NormalConvention::directx },
    { "gl", NormalConvention::opengl },
    { "dx", NormalConvention::directx },
};

enum class HeightChannel { automatic, r, g, b, a, luminance, average };
inline constexpr Named<HeightChannel> height_channel_names[] = {
    { "auto", HeightChannel::automatic },
    { "r", HeightChannel::r },
    { "g", HeightChannel::g },
    { "b", HeightChannel::b },
    { "a", HeightChannel::a },
    { "luminance", HeightChannel::luminance },
    { "average", HeightChannel::average },
};

// The height as one channel: `automatic` takes the only channel, the first
// of two (a grey height with alpha), else Rec.709 luminance of the first three (plain code
// values, no colour conversion: a height map is data).
Image extract_height(const Image& img, HeightChannel channel);

// Per-texel gradient (dB/dx, dB/dy) of a one-channel image, y pointing
// down the rows, in height units per texel. Wrap: clamp, periodic, mirror.
Image height_gradient(const Image& height, Kernel kernel, Wrap2D wrap);

struct HeightToNormal {
    HeightChannel channel = HeightChannel::automatic;
    double scale          = 1.0;   // a height of 1.0 rises `scale` texels
    bool invert           = false; // depth maps: higher values are lower
    Kernel kernel         = Kernel::central;
    Wrap2D wrap; // clamp by default; periodic for tileable maps
    NormalConvention convention = NormalConvention::opengl;
};

// Unit normals: 3 float channels (x, y, z) in [-1, 1], or n*0.5+0.5 with
// `unorm`; only x and y with `two_channel`.
Image height_to_normals(const Image& img, const HeightToNormal& opts, bool unorm = false,
                        bool two_channel = false);

// OIIO's TextureSystem bump-slopes image (maketx --bumpslopes): channels
// h, dh/ds, dh/dt, (dh/ds)^2, (dh/dt)^2, dh/ds*dh/dt, in height units per
// texel (t down the rows), scaled by opts.scale. With --kernel sobel and
// clamp wrap the values equal maketx's.
Image bump_slopes(const Image& img, const HeightToNormal& opts);

// What a height map becomes, texel by texel.
struct NormalMapOutput {
    enum Kind {
        normals,  // height_to_normals()
        slopes,   // bump_slopes()
        gradient, // height_gradient() of a one-channel image
    } kind           = normals;
    bool unorm       = false; // normals: n*0.5+0.5
    bool two_channel = false; // normals: x and y only
};

// The same maps from a height map given in bands of rows, top to bottom,
// for maps larger than memory: it holds the kernel's rows around each band
// (and, wrapped periodically along t, the first and last rows), never the
// whole map. The texels equal the whole-image functions' exactly.
class NormalMapStream {
public:
    // `source`: the height map's size, channels and source format (no
    // pixels needed). Throws a usage Error for a black wrap or a missing
    // channel.
    NormalMapStream(const Image& source, const HeightToNormal& opts, NormalMapOutput out);
    // Rows at the bottom (as source rows) that give_last_rows() must have
    // before the first band: a periodic t wrap reaches them from the top.
    // 0 for clamp and mirror.
    int last_rows_needed() const { return tail_rows_; }
    void give_last_rows(const Image& rows);
    // The next rows of the source; returns the output rows this completes
    // (perhaps none: the kernel looks below a band), in order. After the
    // last source row every output row has been returned.
    Image push(const Image& band);
    // The output's size, channels, names and colour space (no pixels).
    const Image& proto() const { return proto_; }

private:
    const float* height_row(int y) const;
    const Image& heights(const Image& band, Image& storage) const; // one channel
    HeightToNormal opts_;
    NormalMapOutput out_;
    int width_, height_, radius_, tail_rows_;
    Image proto_;
    std::vector<double> diff_, smooth_;
    std::vector<int> xi_, yi_; // wrapped indices: x + k, y + k for k in [-r, r]
    // Height rows [window_first_, window_first_ + window rows) as read,
    // the first rows (for a periodic wrap at the bottom) and the last ones.
    std::vector<float> window_, head_, tail_;
    int window_first_ = 0, next_in_ = 0, next_out_ = 0;
};

// How far a unit normal map (x, y, z in [-1, 1]) is from being the normal
// map of some height field: the slopes p = -nx/nz, q = -ny/nz (y up) of an
// integrable field have zero curl dp/dy - dq/dx.
struct IntegrabilityReport {
    double mean_abs_slope        = 0; // mean |p| + |q|
    double mean_abs_curl         = 0; // as given
    double mean_abs_curl_flipped = 0; // with green flipped
    std::size_t texels           = 0;
};
IntegrabilityReport check_integrability(const Image& normals, Wrap2D wrap);

} // namespace texkit
