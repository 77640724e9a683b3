#include "texkit/app/mksat.h"

#include <sys/stat.h>

#include "texkit/algo/mip/pyramid.h"
#include "texkit/core/error.h"

namespace texkit {

namespace {

// A regular file can be read twice (the means, then the table); a stream
// ("-", a pipe) is read once, whole.
bool rereadable(const std::string& path)
{
    struct stat st;
    return path != "-" && stat(path.c_str(), &st) == 0 && S_ISREG(st.st_mode);
}

// The summing's own errors (sums past a float) name the input.
template <class F> void naming_input(const std::string& input, F f)
{
    try {
        f();
    } catch (const Error& e) {
        if (!e.file().empty() || e.kind() != Error::Kind::runtime)
            throw;
        throw Error(input, e.what());
    }
}

} // namespace

SatCheck make_sat(const std::string& input, const std::string& output, const SatJob& job)
{
    std::string fmt = output_format_name(output, job.write.format);
    if (fmt != "openexr" && fmt != "tiff")
        throw usage_error("a summed-area table must be written as .exr or .tif");
    ReadOptions ro = job.read;
    ro.data        = true;
    ro.progress    = {};
    // An EXR table streams: the budget bounds the bands read (a whole read,
    // below, checks the image). A TIFF gathers the table: the image's own
    // check bounds it.
    ro.in_bands     = fmt == "openexr";
    auto reader     = std::make_unique<RowReader>(input, ro);
    const Image hdr = reader->header();

    SatOptions o;
    bool integer_input =
        hdr.source_format == DataFormat::uint8 || hdr.source_format == DataFormat::uint16;
    o.type        = job.type.value_or(integer_input ? SatType::uint32 : SatType::float32);
    o.offset_mean = job.offset_mean.value_or(o.type == SatType::float32);
    o.squared     = job.squared;
    if (o.type == SatType::float64 && fmt == "openexr")
        throw usage_error("EXR has no double type; write a .tif for --type double");
    if (o.type == SatType::uint32 && o.offset_mean)
        throw usage_error("uint32 tables have no offset (use --offset none)");
    if (o.offset_mean && fmt != "openexr")
        throw usage_error("a mean-offset table stores its offsets in the "
                          "texkit:sat_offset attribute, which only EXR carries; "
                          "write an .exr, or use --offset none");
    note(job.notes, std::string("summing into a ") + name_of(sat_type_names, o.type) + " table"
                        + (o.offset_mean ? ", each channel's mean subtracted first" : "")
                        + (o.squared ? ", with the tables of squares" : "")
                        + (o.type == SatType::uint32 ? " (exact)" : ""));

    // The input in bands, read once, or twice for the means of a file (a
    // stream, or --verify, which samples boxes of the whole image, reads
    // it whole and builds the whole table): the table never needs the
    // image held.
    const bool whole = job.verify_boxes > 0 || (o.offset_mean && !rereadable(input));
    Image img;
    SummedAreaTable held; // the whole table, when the image is held
    std::unique_ptr<SatBuilder> builder;
    if (whole) {
        img = reader->read_band(hdr.height);
        naming_input(input, [&] { held = build_sat(img, o); });
    } else {
        std::vector<double> mean;
        if (o.offset_mean) {
            mean.assign(std::size_t(hdr.channels), 0.0);
            for (int y = 0; y < hdr.height;) {
                const Image band = reader->read_band(rows_within_budget(hdr, 256, ro.limits));
                add_channel_sums(band, mean);
                y += band.height;
                report(job.progress, 0.2 * y / hdr.height);
            }
            for (double& m : mean)
                m /= double(hdr.pixel_count());
            reader = std::make_unique<RowReader>(input, ro);
        }
        naming_input(input, [&] { builder = std::make_unique<SatBuilder>(hdr, o, mean); });
    }
    const std::vector<double>& offset = whole ? held.offset : builder->offset();

    Image proto;
    proto.width         = hdr.width;
    proto.height        = hdr.height;
    proto.channels      = whole ? held.channels : builder->channels();
    proto.channel_names = whole ? held.channel_names : builder->channel_names();
    proto.colorspace    = "data";
    proto.metadata.strings["texkit:sat"] = "inclusive";
    if (o.offset_mean)
        proto.metadata.floats["texkit:sat_offset"] =
            std::vector<float>(offset.begin(), offset.begin() + hdr.channels);
    WriteOptions wo = job.write;
    wo.progress     = {};
    DataFormat df   = o.type == SatType::uint32    ? DataFormat::uint32
                      : o.type == SatType::float32 ? DataFormat::float32
                                                   : DataFormat::float64;
    TableWriter writer(output, proto, df, wo);
    SatCheck check;
    if (whole) {
        if (job.verify_boxes > 0)
            check = verify_sat(held, img, job.verify_boxes);
        writer.write_band(0, hdr.height,
                          o.type == SatType::uint32 ? static_cast<const void*>(held.u32.data())
                          : o.type == SatType::float32
                              ? static_cast<const void*>(held.f32.data())
                              : static_cast<const void*>(held.f64.data()));
    } else {
        const std::size_t value_bytes = df == DataFormat::float64 ? 8 : 4;
        const int rows                = std::max(writer.band_rows(), 64);
        // The writer's bands (whole groups of chunks) read in bands that
        // fit the budget.
        const int read_rows = rows_within_budget(hdr, rows, ro.limits);
        const std::size_t row_bytes =
            std::size_t(hdr.width) * std::size_t(builder->channels()) * value_bytes;
        std::vector<unsigned char> table;
        for (int y0 = 0; y0 < hdr.height;) {
            const int n = std::min(rows, hdr.height - y0);
            table.resize(std::size_t(n) * row_bytes);
            for (int y = 0; y < n;) {
                const Image band = reader->read_band(std::min(read_rows, n - y));
                naming_input(input, [&] {
                    builder->add_rows(band, table.data() + std::size_t(y) * row_bytes);
                });
                y += band.height;
            }
            writer.write_band(y0, n, table.data());
            y0 += n;
            report(job.progress, 0.2 + 0.8 * y0 / hdr.height);
        }
    }
    writer.finish();
    return check;
}

} // namespace texkit
