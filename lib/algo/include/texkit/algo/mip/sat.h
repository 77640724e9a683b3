// Summed-area tables (Crow 1984).
//
// S(x, y) is the sum of every texel (i, j) with i <= x and j <= y, per
// channel (inclusive sums, same size as the input), so the sum over the box
// [x0, x1] x [y0, y1] is S(x1,y1) - S(x0-1,y1) - S(x1,y0-1) + S(x0-1,y0-1),
// a term dropped where x0 or y0 is 0.
//
// Precision is the point:
//  * uint32 tables sum integer code values (0..255, 0..65535) with
//    wrap-around arithmetic: every box sum whose true value fits in 32 bits
//    comes out exact, even where the table itself has overflowed.
//  * float tables subtract each channel's mean first (Hensley 2005), so the
//    table stays near zero and box sums keep their precision on large
//    images; a reader adds area * offset back (offsets are stored as the
//    float-array attribute "texkit:sat_offset"). Sums are accumulated in
//    double and rounded once.
// The result is the same for any thread count: rows are summed in fixed
// chunks of columns, in a fixed order.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "texkit/core/image.h"
#include "texkit/core/names.h"
#include "texkit/core/progress.h"

namespace texkit {

enum class SatType { uint32, float32, float64 };
inline constexpr Named<SatType> sat_type_names[] = {
    { "uint32", SatType::uint32 },
    { "float", SatType::float32 },
    { "double", SatType::float64 },
};

struct SatOptions {
    SatType type     = SatType::float32;
    bool offset_mean = true;  // float types only
    bool squared     = false; // add the tables of squares ("sq.R", ...)
};

struct SummedAreaTable {
    int width = 0, height = 0, channels = 0; // channels: doubled with squares
    SatType type = SatType::float32;
    LargeVector<uint32_t> u32; // the values, for the type in use
    LargeVector<float> f32;
    LargeVector<double> f64;
    std::vector<double> offset; // subtracted per table channel (0: none)
    std::vector<std::string> channel_names;

    // The sum over texels [x0, x1] x [y0, y1] (inclusive) of channel c, with
    // the offset added back. uint32 sums are taken modulo 2^32.
    double box_sum(int x0, int y0, int x1, int y1, int c) const;
};

// `img`: the input as read for a data image (integer inputs as code values
// normalised to [0, 1], float inputs as they are).
SummedAreaTable build_sat(const Image& img, const SatOptions& opts);

// build_sat's table band by band, top to bottom, for an input too large
// to hold (mksat on a 32K texture): the same values, holding one row of
// column sums. `mean`: the input's channel means (channel_means, or the
// same sums band by band) when opts.offset_mean; else empty.
class SatBuilder {
public:
    // `proto`: the input's channels, names and source format. Throws a
    // usage Error for options build_sat refuses.
    SatBuilder(const Image& proto, const SatOptions& opts, const std::vector<double>& mean);
    int channels() const { return nout_; } // doubled with squares
    SatType type() const { return type_; }
    const std::vector<double>& offset() const { return offset_; } // per table channel
    const std::vector<std::string>& channel_names() const { return names_; }
    // The table's rows for the next band of input rows, written to `out`:
    // band.width * band.height * channels() values of type() (uint32_t,
    // float or double), interleaved. Throws Error (naming no file) when a
    // float sum passes the largest float.
    void add_rows(const Image& band, void* out);

private:
    SatType type_;
    int nsrc_, nout_;
    double scale_  = 1;
    int rows_done_ = 0;
    std::vector<double> off_, offset_;
    std::vector<std::string> names_;
    std::vector<uint32_t> col32_; // the column sums so far
    std::vector<double> col_;
};

struct SatCheck {
    double worst_relative = 0; // |table - reference| / |reference|
    int boxes             = 0;
};
// Compares `boxes` pseudo-random box sums (fixed seed) with a direct double
// (or exact integer) computation from img.
SatCheck verify_sat(const SummedAreaTable& sat, const Image& img, int boxes);

} // namespace texkit
