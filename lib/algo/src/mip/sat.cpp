#include "texkit/algo/mip/sat.h"

#include <algorithm>
#include <cmath>

#include "texkit/algo/mip/pyramid.h"
#include "texkit/core/check.h"
#include "texkit/core/error.h"
#include "texkit/core/parallel.h"

namespace texkit {

namespace {

// Columns are summed in chunks of this width, whatever the thread count,
// so that float results do not depend on it.
constexpr int chunk_width = 256;

// The values summed for texel px into v[0 .. nout): code values for uint32,
// offset values for floats, then their squares when asked.
template <class Acc, int NC> struct Values {
    int nsrc;
    bool squared;
    float scale;
    const double* off;
    int count() const { return NC > 0 ? (squared ? 2 * NC : NC) : (squared ? 2 * nsrc : nsrc); }
    void operator()(const float* px, Acc* v) const
    {
        const int n = NC > 0 ? NC : nsrc;
        for (int c = 0; c < n; ++c) {
            if constexpr (std::is_same_v<Acc, uint32_t>)
                v[c] =
                    uint32_t(px[c] * scale + 0.5f); // exact codes: v*scale is near an integer
            else
                v[c] = double(px[c]) - off[c];
        }
        if (squared)
            for (int c = 0; c < n; ++c)
                v[n + c] = v[c] * v[c]; // uint32 wraps: exact modulo 2^32
    }
};

// Rows of the table for the input rows of `band`: pass 1 sums each row
// per chunk of columns; pass 2 runs each chunk down the band carrying its
// column sums (`col`, kept from band to band); a row's running sum starts
// from the chunks to its left. The same arithmetic for one band or many.
template <class Acc, class Out, int NC>
void sum_band(const Image& band, int nout, const Values<Acc, NC>& values, std::vector<Acc>& col,
              Out* out)
{
    const int w = band.width, h = band.height;
    const int nchunks = (w + chunk_width - 1) / chunk_width;
    std::vector<Acc> totals(std::size_t(h) * nchunks * nout, Acc(0));
    parallel_for(
        0, h,
        [&](int64_t y0, int64_t y1) {
            std::vector<Acc> v(nout);
            for (int64_t y = y0; y < y1; ++y)
                for (int k = 0; k < nchunks; ++k) {
                    Acc* t = &totals[(std::size_t(y) * nchunks + k) * nout];
                    int xe = std::min(w, (k + 1) * chunk_width);
                    for (int x = k * chunk_width; x < xe; ++x) {
                        values(band.at(x, int(y)), v.data());
                        for (int c = 0; c < nout; ++c)
                            t[c] += v[c];
                    }
                }
        },
        8);
    parallel_for(
        0, nchunks,
        [&](int64_t k0, int64_t k1) {
            std::vector<Acc> v(nout), run(nout);
            for (int64_t k = k0; k < k1; ++k) {
                int xb = int(k) * chunk_width, xe = std::min(w, xb + chunk_width);
                for (int y = 0; y < h; ++y) {
                    std::fill(run.begin(), run.end(), Acc(0));
                    const Acc* t = &totals[std::size_t(y) * nchunks * nout];
                    for (int kk = 0; kk < k; ++kk)
                        for (int c = 0; c < nout; ++c)
                            run[c] += t[std::size_t(kk) * nout + c];
                    Out* o  = &out[(std::size_t(y) * w + xb) * nout];
                    Acc* cs = &col[std::size_t(xb) * nout];
                    for (int x = xb; x < xe; ++x, o += nout, cs += nout) {
                        values(band.at(x, y), v.data());
                        for (int c = 0; c < nout; ++c) {
                            run[c] += v[c];
                            cs[c] += run[c];
                            o[c] = Out(cs[c]);
                        }
                    }
                }
            }
        },
        1);
}

template <class Acc, class Out>
void sum_band_any(const Image& band, int nout, double scale, const std::vector<double>& off,
                  std::vector<Acc>& col, Out* out)
{
    const bool sq = nout == 2 * band.channels;
    switch (band.channels) {
    case 1:
        sum_band<Acc, Out, 1>(band, nout, Values<Acc, 1> { 1, sq, float(scale), off.data() },
                              col, out);
        break;
    case 3:
        sum_band<Acc, Out, 3>(band, nout, Values<Acc, 3> { 3, sq, float(scale), off.data() },
                              col, out);
        break;
    case 4:
        sum_band<Acc, Out, 4>(band, nout, Values<Acc, 4> { 4, sq, float(scale), off.data() },
                              col, out);
        break;
    default:
        sum_band<Acc, Out, 0>(band, nout,
                              Values<Acc, 0> { band.channels, sq, float(scale), off.data() },
                              col, out);
    }
}

} // namespace

double SummedAreaTable::box_sum(int x0, int y0, int x1, int y1, int c) const
{
    auto at = [&](int x, int y) -> std::size_t {
        return (std::size_t(y) * width + x) * channels + c;
    };
    if (type == SatType::uint32) {
        auto S = [&](int x, int y) -> uint32_t {
            return (x < 0 || y < 0) ? 0u : u32[at(x, y)];
        };
        uint32_t s = S(x1, y1) - S(x0 - 1, y1) - S(x1, y0 - 1) + S(x0 - 1, y0 - 1);
        return double(s);
    }
    auto S = [&](int x, int y) -> double {
        if (x < 0 || y < 0)
            return 0.0;
        return type == SatType::float32 ? double(f32[at(x, y)]) : f64[at(x, y)];
    };
    double area = double(x1 - x0 + 1) * double(y1 - y0 + 1);
    return S(x1, y1) - S(x0 - 1, y1) - S(x1, y0 - 1) + S(x0 - 1, y0 - 1) + area * offset[c];
}

SatBuilder::SatBuilder(const Image& proto, const SatOptions& o, const std::vector<double>& mean)
    : type_(o.type), nsrc_(proto.channels),
      nout_(o.squared ? 2 * proto.channels : proto.channels),
      off_(std::size_t(proto.channels), 0.0), names_(proto.channel_names)
{
    if (o.squared)
        for (int c = 0; c < nsrc_; ++c)
            names_.push_back("sq." + proto.channel_names[std::size_t(c)]);
    if (o.type == SatType::uint32) {
        if (!is_integer(proto.source_format) || proto.source_format == DataFormat::uint32)
            throw usage_error(option("type")
                              + " uint32 sums 8-bit or 16-bit code values; "
                                "this input is "
                              + std::string(name_of(data_format_names, proto.source_format))
                              + " (use " + option("type") + " float)");
        scale_ = proto.source_format == DataFormat::uint16 ? 65535.0 : 255.0;
        offset_.assign(std::size_t(nout_), 0.0);
        col32_.assign(std::size_t(proto.width) * std::size_t(nout_), 0u);
        return;
    }
    if (o.offset_mean) {
        if (o.type == SatType::float64)
            throw usage_error(option("type")
                              + " double tables are written without an offset "
                                "(use "
                              + option("offset") + " none)");
        TEXKIT_CHECK(mean.size() == std::size_t(nsrc_), "a mean per channel");
        for (int c = 0; c < nsrc_; ++c)
            off_[std::size_t(c)] =
                double(float(mean[std::size_t(c)])); // exactly what is stored
    }
    offset_ = off_;
    offset_.resize(std::size_t(nout_), 0.0); // squares are of offset values; their offset is 0
    col_.assign(std::size_t(proto.width) * std::size_t(nout_), 0.0);
}

void SatBuilder::add_rows(const Image& band, void* out)
{
    if (type_ == SatType::uint32) {
        sum_band_any<uint32_t>(band, nout_, scale_, off_, col32_, static_cast<uint32_t*>(out));
    } else if (type_ == SatType::float32) {
        float* f = static_cast<float*>(out);
        sum_band_any<double>(band, nout_, 1.0, off_, col_, f);
        // Sums past a float's range would store Inf, and box sums from
        // them NaN: refused, with the table type that holds them.
        const std::size_t n = band.pixel_count() * std::size_t(nout_);
        const float* inf    = std::find_if(f, f + n, [](float v) { return std::isinf(v); });
        if (inf != f + n) {
            const std::size_t i = std::size_t(inf - f) / std::size_t(nout_);
            throw Error("", // the caller names the input
                        "the summed-area table's sums pass the largest float (3.4e38) at "
                        "texel ("
                            + std::to_string(i % std::size_t(band.width)) + ", "
                            + std::to_string(rows_done_ + i / std::size_t(band.width))
                            + "); use " + option("type") + " double (a .tif output)");
        }
    } else {
        sum_band_any<double>(band, nout_, 1.0, off_, col_, static_cast<double*>(out));
    }
    rows_done_ += band.height;
}

SummedAreaTable build_sat(const Image& img, const SatOptions& o)
{
    SatBuilder b(img, o,
                 o.offset_mean && o.type != SatType::uint32 ? channel_means(img)
                                                            : std::vector<double>());
    SummedAreaTable s;
    s.width             = img.width;
    s.height            = img.height;
    s.type              = o.type;
    s.channels          = b.channels();
    s.channel_names     = b.channel_names();
    s.offset            = b.offset();
    const std::size_t n = img.pixel_count() * std::size_t(s.channels);
    if (o.type == SatType::uint32) {
        s.u32.resize(n);
        b.add_rows(img, s.u32.data());
    } else if (o.type == SatType::float32) {
        s.f32.resize(n);
        b.add_rows(img, s.f32.data());
    } else {
        s.f64.resize(n);
        b.add_rows(img, s.f64.data());
    }
    return s;
}

SatCheck verify_sat(const SummedAreaTable& s, const Image& img, int boxes)
{
    const int nsrc     = img.channels;
    const double scale = s.type == SatType::uint32
                             ? (img.source_format == DataFormat::uint16 ? 65535.0 : 255.0)
                             : 1.0;
    // Reference: a double-precision table of the values themselves (exact
    // integers for code values up to 2^53).
    std::vector<double> ref(std::size_t(s.width) * s.height * s.channels, 0.0);
    for (int y = 0; y < s.height; ++y) {
        std::vector<double> run(s.channels, 0.0);
        for (int x = 0; x < s.width; ++x) {
            const float* px = img.at(x, y);
            for (int c = 0; c < s.channels; ++c) {
                double v = double(px[c % nsrc]);
                if (s.type == SatType::uint32)
                    v = std::round(v * scale);
                else if (c >= nsrc)
                    v -= s.offset[c % nsrc];
                run[c] += c < nsrc ? v : v * v;
                std::size_t i = (std::size_t(y) * s.width + x) * s.channels + c;
                ref[i] = run[c] + (y > 0 ? ref[i - std::size_t(s.width) * s.channels] : 0.0);
            }
        }
    }
    auto R = [&](int x, int y, int c) {
        return (x < 0 || y < 0) ? 0.0 : ref[(std::size_t(y) * s.width + x) * s.channels + c];
    };
    SatCheck check;
    uint32_t state = 2463534242u;
    auto next      = [&](int n) {
        state ^= state << 13;
        state ^= state >> 17;
        state ^= state << 5;
        return int(state % uint32_t(n));
    };
    for (int b = 0; b < boxes; ++b) {
        int xa = next(s.width), xb = next(s.width), ya = next(s.height), yb = next(s.height);
        int x0 = std::min(xa, xb), x1 = std::max(xa, xb);
        int y0 = std::min(ya, yb), y1 = std::max(ya, yb);
        int c       = next(s.channels);
        double want = R(x1, y1, c) - R(x0 - 1, y1, c) - R(x1, y0 - 1, c) + R(x0 - 1, y0 - 1, c);
        double got  = s.box_sum(x0, y0, x1, y1, c);
        if (s.type == SatType::uint32 && want >= 4294967296.0)
            continue; // beyond 32 bits: not promised
        double rel = std::abs(got - want) / std::max(std::abs(want), 1e-30);
        if (want == 0.0)
            rel = std::abs(got);
        check.worst_relative = std::max(check.worst_relative, rel);
        ++check.boxes;
    }
    return check;
}

} // namespace texkit
