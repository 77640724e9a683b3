#include "texkit/algo/bump/normalmap.h"

#include <cmath>
#include <vector>

#include "texkit/core/error.h"
#include "texkit/core/parallel.h"

namespace texkit {

namespace {

// A separable derivative kernel: `diff` along the derivative's axis and
// `smooth` across it, both of odd length, centred.
struct SeparableKernel {
    std::vector<double> diff, smooth;
};

SeparableKernel kernel_taps(Kernel k)
{
    switch (k) {
    case Kernel::central: return { { -0.5, 0, 0.5 }, { 1 } };
    case Kernel::sobel: return { { -0.5, 0, 0.5 }, { 0.25, 0.5, 0.25 } };
    case Kernel::scharr: return { { -0.5, 0, 0.5 }, { 3 / 16.0, 10 / 16.0, 3 / 16.0 } };
    case Kernel::prewitt: return { { -0.5, 0, 0.5 }, { 1 / 3.0, 1 / 3.0, 1 / 3.0 } };
    case Kernel::k5x5:
        return { { 1 / 12.0, -8 / 12.0, 0, 8 / 12.0, -1 / 12.0 },
                 { 1 / 16.0, 4 / 16.0, 6 / 16.0, 4 / 16.0, 1 / 16.0 } };
    case Kernel::k7x7:
        return { { -1 / 60.0, 9 / 60.0, -45 / 60.0, 0, 45 / 60.0, -9 / 60.0, 1 / 60.0 },
                 { 1 / 64.0, 6 / 64.0, 15 / 64.0, 20 / 64.0, 15 / 64.0, 6 / 64.0, 1 / 64.0 } };
    }
    return { { -0.5, 0, 0.5 }, { 1 } };
}

// Wrapped indices i + k for every i in [0, n) and k in [-r, r].
std::vector<int> wrapped(int n, int r, Wrap w)
{
    std::vector<int> idx(std::size_t(n) * (2 * r + 1));
    for (int i = 0; i < n; ++i)
        for (int k = -r; k <= r; ++k)
            idx[std::size_t(i) * (2 * r + 1) + (k + r)] = wrap_index(i + k, n, w);
    return idx;
}

// Convolves a one-channel image with taps along x (axis 0) or y (axis 1).
std::vector<double> convolve(const std::vector<double>& src, int w, int h,
                             const std::vector<double>& taps, int axis, Wrap wrap)
{
    const int r = int(taps.size() / 2);
    std::vector<double> dst(src.size());
    if (axis == 0) {
        std::vector<int> xi = wrapped(w, r, wrap);
        parallel_for(
            0, h,
            [&](int64_t y0, int64_t y1) {
                for (int64_t y = y0; y < y1; ++y) {
                    const double* row = &src[std::size_t(y) * w];
                    double* out       = &dst[std::size_t(y) * w];
                    for (int x = 0; x < w; ++x) {
                        const int* ix = &xi[std::size_t(x) * (2 * r + 1)];
                        double s      = 0;
                        for (int k = 0; k <= 2 * r; ++k)
                            s += taps[k] * row[ix[k]];
                        out[x] = s;
                    }
                }
            },
            8);
    } else {
        std::vector<int> yi = wrapped(h, r, wrap);
        parallel_for(
            0, h,
            [&](int64_t y0, int64_t y1) {
                for (int64_t y = y0; y < y1; ++y) {
                    double* out   = &dst[std::size_t(y) * w];
                    const int* iy = &yi[std::size_t(y) * (2 * r + 1)];
                    for (int x = 0; x < w; ++x)
                        out[x] = 0;
                    for (int k = 0; k <= 2 * r; ++k) {
                        const double* row = &src[std::size_t(iy[k]) * w];
                        const double t    = taps[k];
                        for (int x = 0; x < w; ++x)
                            out[x] += t * row[x];
                    }
                }
            },
            8);
    }
    return dst;
}

void check_wrap(Wrap2D w)
{
    if (w.s == Wrap::black || w.t == Wrap::black)
        throw usage_error("height maps wrap by clamp, periodic or mirror, not black");
}

} // namespace

Image extract_height(const Image& img, HeightChannel ch)
{
    const int nc = img.channels;
    if (ch == HeightChannel::automatic)
        ch = nc == 1 ? HeightChannel::r : HeightChannel::luminance;
    int single = -1;
    switch (ch) {
    case HeightChannel::r: single = 0; break;
    case HeightChannel::g: single = 1; break;
    case HeightChannel::b: single = 2; break;
    case HeightChannel::a: single = img.alpha_channel; break;
    default: break;
    }
    if ((ch == HeightChannel::luminance || ch == HeightChannel::average) && nc < 3)
        throw usage_error(
            option("channel") + " "
            + std::string(ch == HeightChannel::luminance ? "luminance" : "average")
            + " needs 3 channels; the image has " + std::to_string(nc) + " (use "
            + option("channel") + " r)");
    if ((ch != HeightChannel::luminance && ch != HeightChannel::average)
        && (single < 0 || single >= nc))
        throw usage_error("the image has no such channel (it has " + std::to_string(nc) + ")");
    Image h(img.width, img.height, 1);
    h.colorspace    = "data";
    h.source_format = img.source_format;
    parallel_for(
        0, img.height,
        [&](int64_t y0, int64_t y1) {
            for (int64_t y = y0; y < y1; ++y)
                for (int x = 0; x < img.width; ++x) {
                    const float* p = img.at(x, int(y));
                    float v;
                    if (ch == HeightChannel::luminance)
                        v = float(0.2126 * p[0] + 0.7152 * p[1] + 0.0722 * p[2]);
                    else if (ch == HeightChannel::average)
                        v = float((double(p[0]) + p[1] + p[2]) / 3.0);
                    else
                        v = p[single];
                    *h.at(x, int(y)) = v;
                }
        },
        16);
    return h;
}

namespace {

// The gradient of one output row, straight from the height rows around it:
// no whole-image intermediates, so each row is one task's work.
class RowGradient {
public:
    RowGradient(const Image& height, Kernel kernel, Wrap2D wrap)
        : h_(height), k_(kernel_taps(kernel)),
          r_(int(std::max(k_.diff.size(), k_.smooth.size()) / 2)),
          xi_(wrapped(height.width, r_, wrap.s)), yi_(wrapped(height.height, r_, wrap.t))
    {}
    // dx, dy: width floats each, for row y (dy down the rows).
    void row(int y, std::vector<double>& dx, std::vector<double>& dy) const
    {
        const int w = h_.width, n = 2 * r_ + 1;
        const int rd = int(k_.diff.size() / 2), rs = int(k_.smooth.size() / 2);
        std::fill(dx.begin(), dx.end(), 0.0);
        std::fill(dy.begin(), dy.end(), 0.0);
        const int* iy = &yi_[std::size_t(y) * n];
        for (int j = -r_; j <= r_; ++j) {
            // Weight of height row y+j: smooth across for dx, diff for dy.
            double ws = std::abs(j) <= rs ? k_.smooth[j + rs] : 0.0;
            double wd = std::abs(j) <= rd ? k_.diff[j + rd] : 0.0;
            if (ws == 0.0 && wd == 0.0)
                continue;
            const float* row = h_.row(iy[j + r_]);
            if (ws != 0.0) { // dx += ws * (row convolved with diff along x)
                for (int x = 0; x < w; ++x) {
                    const int* ix = &xi_[std::size_t(x) * n];
                    double s      = 0;
                    for (int k = -rd; k <= rd; ++k)
                        s += k_.diff[k + rd] * row[ix[k + r_]];
                    dx[x] += ws * s;
                }
            }
            if (wd != 0.0) { // dy += wd * (row smoothed along x)
                for (int x = 0; x < w; ++x) {
                    const int* ix = &xi_[std::size_t(x) * n];
                    double s      = 0;
                    for (int k = -rs; k <= rs; ++k)
                        s += k_.smooth[k + rs] * row[ix[k + r_]];
                    dy[x] += wd * s;
                }
            }
        }
    }

private:
    const Image& h_;
    SeparableKernel k_;
    int r_;
    std::vector<int> xi_, yi_;
};

// The height channel itself when the image is a single channel (no copy).
const Image& height_of(const Image& img, HeightChannel ch, Image& storage)
{
    if (img.channels == 1 && (ch == HeightChannel::automatic || ch == HeightChannel::r))
        return img;
    storage = extract_height(img, ch);
    return storage;
}

} // namespace

Image height_gradient(const Image& height, Kernel kernel, Wrap2D wrap)
{
    check_wrap(wrap);
    RowGradient grad(height, kernel, wrap);
    const int w     = height.width;
    Image g         = image_for_writing(w, height.height, 2);
    g.channel_names = { "dhdx", "dhdy" };
    g.alpha_channel = -1;
    g.colorspace    = "data";
    parallel_for(
        0, height.height,
        [&](int64_t y0, int64_t y1) {
            std::vector<double> dx(w), dy(w);
            for (int64_t y = y0; y < y1; ++y) {
                grad.row(int(y), dx, dy);
                float* out = g.row(int(y));
                for (int x = 0; x < w; ++x) {
                    out[2 * x]     = float(dx[x]);
                    out[2 * x + 1] = float(dy[x]);
                }
            }
        },
        8);
    return g;
}

Image height_to_normals(const Image& img, const HeightToNormal& o, bool unorm, bool two_channel)
{
    check_wrap(o.wrap);
    Image storage;
    const Image& height = height_of(img, o.channel, storage);
    RowGradient grad(height, o.kernel, o.wrap);
    const double s = o.invert ? -o.scale : o.scale;
    // y down the rows: dB/dy_up = -dB/dy_down, so OpenGL's n_y = +s dB/dy_down.
    const double gy = o.convention == NormalConvention::opengl ? 1.0 : -1.0;
    const int nc    = two_channel ? 2 : 3;
    const double a = unorm ? 0.5 : 1.0, b = unorm ? 0.5 : 0.0;
    Image n         = image_for_writing(img.width, img.height, nc);
    n.channel_names = two_channel ? std::vector<std::string> { "R", "G" }
                                  : std::vector<std::string> { "R", "G", "B" };
    n.alpha_channel = -1;
    n.colorspace    = "data";
    n.source_format = img.source_format;
    const int w     = img.width;
    parallel_for(
        0, img.height,
        [&](int64_t y0, int64_t y1) {
            std::vector<double> dx(w), dy(w);
            for (int64_t y = y0; y < y1; ++y) {
                grad.row(int(y), dx, dy);
                float* out = n.row(int(y));
                for (int x = 0; x < w; ++x) {
                    double nx = -s * dx[x], ny = gy * s * dy[x];
                    double inv      = 1.0 / std::sqrt(nx * nx + ny * ny + 1.0);
                    out[x * nc]     = float(a * nx * inv + b);
                    out[x * nc + 1] = float(a * ny * inv + b);
                    if (!two_channel)
                        out[x * nc + 2] = float(a * inv + b);
                }
            }
        },
        8);
    return n;
}

Image bump_slopes(const Image& img, const HeightToNormal& o)
{
    Image storage;
    const Image& height = height_of(img, o.channel, storage);
    Image g             = height_gradient(height, o.kernel, o.wrap);
    const double s      = o.invert ? -o.scale : o.scale;
    Image out(img.width, img.height, 6);
    // maketx's names: EXR stores channels sorted by name, and these sort in
    // order.
    out.channel_names = { "b0_h", "b1_dhds", "b2_dhdt", "b3_dhds2", "b4_dhdt2", "b5_dh2dsdt" };
    out.alpha_channel = -1;
    out.colorspace    = "data";
    out.source_format = DataFormat::float32;
    for (std::size_t i = 0; i < out.pixel_count(); ++i) {
        double h  = s * height.pixels[i];
        double ds = s * g.pixels[2 * i], dt = s * g.pixels[2 * i + 1];
        float* p = &out.pixels[6 * i];
        p[0]     = float(h);
        p[1]     = float(ds);
        p[2]     = float(dt);
        p[3]     = float(ds * ds);
        p[4]     = float(dt * dt);
        p[5]     = float(ds * dt);
    }
    return out;
}

IntegrabilityReport check_integrability(const Image& n, Wrap2D wrap)
{
    if (n.channels < 3)
        throw Error("", "a normal map needs 3 channels (x, y, z); this image has "
                            + std::to_string(n.channels));
    check_wrap(wrap);
    const int w = n.width, h = n.height;
    // Slopes with y pointing down the rows: p = dB/dx, q = dB/dy_down.
    std::vector<double> p(n.pixel_count()), q(n.pixel_count());
    std::size_t valid = 0;
    for (std::size_t i = 0; i < n.pixel_count(); ++i) {
        const float* v = &n.pixels[i * n.channels];
        double z       = v[2] > 1e-3f ? v[2] : 1e-3;
        p[i]           = -v[0] / z;
        q[i]           = v[1] / z; // OpenGL: n_y = +s dB/dy_down
        ++valid;
    }
    const std::vector<double> d = { -0.5, 0, 0.5 };
    std::vector<double> dpdy    = convolve(p, w, h, d, 1, wrap.t);
    std::vector<double> dqdx    = convolve(q, w, h, d, 0, wrap.s);
    IntegrabilityReport r;
    r.texels = valid;
    for (std::size_t i = 0; i < p.size(); ++i) {
        r.mean_abs_slope += std::abs(p[i]) + std::abs(q[i]);
        r.mean_abs_curl += std::abs(dpdy[i] - dqdx[i]);
        r.mean_abs_curl_flipped += std::abs(dpdy[i] + dqdx[i]);
    }
    if (valid) {
        r.mean_abs_slope /= double(valid);
        r.mean_abs_curl /= double(valid);
        r.mean_abs_curl_flipped /= double(valid);
    }
    return r;
}

} // namespace texkit
