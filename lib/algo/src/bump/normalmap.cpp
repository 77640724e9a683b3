#include "texkit/algo/bump/normalmap.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "texkit/core/check.h"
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
        ch = nc <= 2 ? HeightChannel::r : HeightChannel::luminance;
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

NormalMapStream::NormalMapStream(const Image& source, const HeightToNormal& opts,
                                 NormalMapOutput out)
    : opts_(opts), out_(out), width_(source.width), height_(source.height)
{
    check_wrap(opts.wrap);
    // The channel is checked now, not at the first band.
    (void)extract_height(like(source, 0, 0), opts.channel);
    SeparableKernel k = kernel_taps(opts.kernel);
    diff_             = k.diff;
    smooth_           = k.smooth;
    radius_           = int(std::max(diff_.size(), smooth_.size()) / 2);
    xi_               = wrapped(width_, radius_, opts.wrap.s);
    yi_               = wrapped(height_, radius_, opts.wrap.t);
    tail_rows_        = opts.wrap.t == Wrap::periodic ? std::min(radius_, height_) : 0;
    switch (out.kind) {
    case NormalMapOutput::normals:
        proto_               = Image(0, 0, out.two_channel ? 2 : 3);
        proto_.channel_names = out.two_channel ? std::vector<std::string> { "R", "G" }
                                               : std::vector<std::string> { "R", "G", "B" };
        proto_.source_format = source.source_format;
        break;
    case NormalMapOutput::slopes:
        proto_ = Image(0, 0, 6);
        // maketx's names: EXR stores channels sorted by name, and these sort
        // in order.
        proto_.channel_names = { "b0_h",     "b1_dhds",  "b2_dhdt",
                                 "b3_dhds2", "b4_dhdt2", "b5_dh2dsdt" };
        proto_.source_format = DataFormat::float32;
        break;
    case NormalMapOutput::gradient:
        proto_               = Image(0, 0, 2);
        proto_.channel_names = { "dhdx", "dhdy" };
        break;
    }
    proto_.alpha_channel = -1;
    proto_.colorspace    = "data";
}

const Image& NormalMapStream::heights(const Image& band, Image& storage) const
{
    if (out_.kind == NormalMapOutput::gradient
        || (band.channels == 1
            && (opts_.channel == HeightChannel::automatic
                || opts_.channel == HeightChannel::r)))
        return band; // the height channel itself: no copy
    storage = extract_height(band, opts_.channel);
    return storage;
}

void NormalMapStream::give_last_rows(const Image& rows)
{
    TEXKIT_CHECK(rows.height == tail_rows_ && rows.width == width_,
                 "NormalMapStream: give_last_rows takes last_rows_needed() rows");
    Image storage;
    const Image& h = heights(rows, storage);
    tail_.assign(h.pixels.begin(), h.pixels.end());
}

const float* NormalMapStream::height_row(int y) const
{
    const std::size_t w = std::size_t(width_);
    const int held      = int(window_.size() / w);
    if (y >= window_first_ && y < window_first_ + held)
        return &window_[std::size_t(y - window_first_) * w];
    if (y < int(head_.size() / w))
        return &head_[std::size_t(y) * w];
    const int tail_first = height_ - int(tail_.size() / w);
    TEXKIT_CHECK(y >= tail_first, "NormalMapStream: a height row no longer held");
    return &tail_[std::size_t(y - tail_first) * w];
}

Image NormalMapStream::push(const Image& band)
{
    TEXKIT_CHECK(band.width == width_ && next_in_ + band.height <= height_
                     && int(tail_.size()) == tail_rows_ * width_,
                 "NormalMapStream: bands in order, after give_last_rows()");
    const std::size_t w = std::size_t(width_);
    Image storage;
    const Image& h = heights(band, storage);
    window_.insert(window_.end(), h.pixels.begin(), h.pixels.end());
    // A periodic wrap reaches the first rows from the bottom.
    const std::size_t head_want = std::size_t(tail_rows_) * w;
    if (head_.size() < head_want)
        head_.insert(head_.end(), h.pixels.begin(),
                     h.pixels.begin()
                         + std::ptrdiff_t(std::min(head_want - head_.size(), h.pixels.size())));
    next_in_ += band.height;
    // Row y needs the rows to y + r: all read, or the map's last.
    const int y0 = next_out_;
    const int y1 = next_in_ == height_ ? height_ : std::max(y0, next_in_ - radius_);
    Image result = like_for_writing(proto_, width_, y1 - y0);

    const int n  = 2 * radius_ + 1;
    const int rd = int(diff_.size() / 2), rs = int(smooth_.size() / 2);
    const double s = opts_.invert ? -opts_.scale : opts_.scale;
    // y down the rows: dB/dy_up = -dB/dy_down, so OpenGL's n_y = +s dB/dy_down.
    const double gy = opts_.convention == NormalConvention::opengl ? 1.0 : -1.0;
    const double a = out_.unorm ? 0.5 : 1.0, b = out_.unorm ? 0.5 : 0.0;
    const int nc = proto_.channels;
    parallel_for(
        y0, y1,
        [&](int64_t r0, int64_t r1) {
            std::vector<double> dx(w), dy(w);
            std::vector<float> fx(out_.kind == NormalMapOutput::slopes ? w : 0), fy(fx.size());
            for (int64_t y = r0; y < r1; ++y) {
                // The gradient of row y straight from the height rows around
                // it: each row is one task's work.
                std::fill(dx.begin(), dx.end(), 0.0);
                std::fill(dy.begin(), dy.end(), 0.0);
                const int* iy = &yi_[std::size_t(y) * n];
                for (int j = -radius_; j <= radius_; ++j) {
                    // Weight of height row y+j: smooth across for dx, diff for dy.
                    double ws = std::abs(j) <= rs ? smooth_[j + rs] : 0.0;
                    double wd = std::abs(j) <= rd ? diff_[j + rd] : 0.0;
                    if (ws == 0.0 && wd == 0.0)
                        continue;
                    const float* row = height_row(iy[j + radius_]);
                    if (ws != 0.0) { // dx += ws * (row convolved with diff along x)
                        for (std::size_t x = 0; x < w; ++x) {
                            const int* ix = &xi_[x * n];
                            double sum    = 0;
                            for (int k = -rd; k <= rd; ++k)
                                sum += diff_[k + rd] * row[ix[k + radius_]];
                            dx[x] += ws * sum;
                        }
                    }
                    if (wd != 0.0) { // dy += wd * (row smoothed along x)
                        for (std::size_t x = 0; x < w; ++x) {
                            const int* ix = &xi_[x * n];
                            double sum    = 0;
                            for (int k = -rs; k <= rs; ++k)
                                sum += smooth_[k + rs] * row[ix[k + radius_]];
                            dy[x] += wd * sum;
                        }
                    }
                }
                float* o = result.row(int(y - y0));
                if (out_.kind == NormalMapOutput::gradient) {
                    for (std::size_t x = 0; x < w; ++x) {
                        o[2 * x]     = float(dx[x]);
                        o[2 * x + 1] = float(dy[x]);
                    }
                } else if (out_.kind == NormalMapOutput::slopes) {
                    // The float gradient, as height_gradient() stores it: in
                    // memory, since GCC 12's SLP vectoriser drops a
                    // double(float(v)) round trip.
                    for (std::size_t x = 0; x < w; ++x) {
                        fx[x] = float(dx[x]);
                        fy[x] = float(dy[x]);
                    }
                    const float* hr = height_row(int(y));
                    for (std::size_t x = 0; x < w; ++x) {
                        double ds = s * fx[x], dt = s * fy[x];
                        float* p = o + 6 * x;
                        p[0]     = float(s * hr[x]);
                        p[1]     = float(ds);
                        p[2]     = float(dt);
                        p[3]     = float(ds * ds);
                        p[4]     = float(dt * dt);
                        p[5]     = float(ds * dt);
                    }
                } else {
                    for (std::size_t x = 0; x < w; ++x) {
                        double nx = -s * dx[x], ny = gy * s * dy[x];
                        double inv    = 1.0 / std::sqrt(nx * nx + ny * ny + 1.0);
                        o[x * nc]     = float(a * nx * inv + b);
                        o[x * nc + 1] = float(a * ny * inv + b);
                        if (nc == 3)
                            o[x * nc + 2] = float(a * inv + b);
                    }
                }
            }
        },
        8);
    next_out_ = y1;
    // Rows above y1 - r - 1 are not needed again (a mirror reflects within
    // r rows; a periodic wrap reads the head and tail copies).
    const int keep_from = std::max(window_first_, y1 - radius_ - 1);
    window_.erase(window_.begin(),
                  window_.begin() + std::ptrdiff_t(std::size_t(keep_from - window_first_) * w));
    window_first_ = keep_from;
    return result;
}

namespace {

Image whole(const Image& img, const HeightToNormal& o, NormalMapOutput out)
{
    NormalMapStream stream(img, o, out);
    if (stream.last_rows_needed() > 0) {
        const int t = stream.last_rows_needed();
        Image last  = like_for_writing(img, img.width, t);
        std::copy(img.row(img.height - t), img.row(img.height - t) + last.value_count(),
                  last.pixels.begin());
        stream.give_last_rows(last);
    }
    return stream.push(img);
}

} // namespace

Image height_gradient(const Image& height, Kernel kernel, Wrap2D wrap)
{
    HeightToNormal o;
    o.kernel = kernel;
    o.wrap   = wrap;
    return whole(height, o, { NormalMapOutput::gradient });
}

Image height_to_normals(const Image& img, const HeightToNormal& o, bool unorm, bool two_channel)
{
    return whole(img, o, { NormalMapOutput::normals, unorm, two_channel });
}

Image bump_slopes(const Image& img, const HeightToNormal& o)
{
    return whole(img, o, { NormalMapOutput::slopes });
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
