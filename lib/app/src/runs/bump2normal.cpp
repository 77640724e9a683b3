#include "texkit/app/bump2normal.h"

#include <algorithm>
#include <cmath>

#include "texkit/algo/mip/pyramid.h"
#include "texkit/core/error.h"
#include "texkit/io/gpu.h"

namespace texkit {

namespace {

void check_wrap(Wrap2D w)
{
    if (w.s == Wrap::black || w.t == Wrap::black)
        throw usage_error("bump2normal wraps by clamp, periodic or mirror, not black");
}

// Bands of about 4 MiB of source floats (at least 64 rows: OpenEXR
// decodes a band's chunks on its threads).
int band_rows_for(const Image& src)
{
    const std::size_t row = std::size_t(src.width) * std::size_t(src.channels) * sizeof(float);
    return int(std::clamp<std::size_t>((std::size_t(4) << 20) / std::max<std::size_t>(row, 1),
                                       64, std::size_t(std::max(src.height, 64))));
}

} // namespace

void make_normal_map(const std::string& input, const std::string& output,
                     const NormalMapJob& job)
{
    const std::string& enc = job.encoding;
    if (!enc.empty() && enc != "unorm" && enc != "snorm" && enc != "float")
        throw usage_error("unknown --encoding '" + enc + "' (use unorm, snorm or float)");
    check_wrap(job.normal.wrap);
    if (job.normal.scale == 0 || !std::isfinite(job.normal.scale))
        throw usage_error("--scale must be a finite non-zero number");
    if (job.slopes && (job.two_channel || !enc.empty()))
        throw usage_error(
            std::string("--slopes writes the six float slope channels; it takes no ")
            + (job.two_channel ? "--two-channel" : "--encoding"));
    ReadOptions ro = job.read;
    ro.data        = true;
    ro.progress    = {}; // the writer reports the rows done
    // An EXR output streams: the budget bounds the bands read. Other
    // outputs gather the map, which the image's own check bounds.
    ro.in_bands = output_format_name(output, job.write.format) == "openexr"
                  && !is_gpu_container(output, job.write.format);
    RowReader reader(input, ro);
    const Image& src = reader.header();

    WriteOptions wo = job.write;
    wo.colorspace   = "data";
    wo.normal_map   = !job.slopes;
    if (job.slopes && is_gpu_container(output, wo.format))
        throw usage_error("--slopes writes six float channels, more than a GPU format holds; "
                          "write an .exr");
    wo.progress = {}; // reported here: the rows to 0.9, then the file's completion
    if (wo.data_format == DataFormat::unknown)
        wo.data_format = src.source_format;
    NormalMapOutput out { NormalMapOutput::slopes };
    if (job.slopes) {
        if (wo.data_format != DataFormat::half)
            wo.data_format = DataFormat::float32; // slopes are signed, unbounded
        note(job.notes, "writing OpenImageIO's six bump-slope channels");
    } else {
        DataFormat df = resolve_data_format(output, like(src, 0, 0), wo);
        std::string e = enc.empty() ? (is_integer(df) ? "unorm" : "float") : enc;
        if (e == "float" && is_integer(df))
            throw usage_error("--encoding float needs a float or half output "
                              "(-d float, or an .exr); use unorm for 8/16-bit files");
        if (e == "snorm" && is_integer(df)) {
            // Signed normalised integers: TIFF's int8/int16.
            if (output_format_name(output, wo.format) != "tiff")
                throw usage_error("--encoding snorm with integer data needs a TIFF "
                                  "output (int8/int16), or use -d half/float");
            wo.data_format = (df == DataFormat::uint16 || df == DataFormat::int16)
                                 ? DataFormat::int16
                                 : DataFormat::int8;
        }
        note(job.notes, "encoding normals as " + e
                            + (e == "unorm" ? " (n * 0.5 + 0.5)" : " (n)")
                            + (job.two_channel ? ", x and y only" : ""));
        out = { NormalMapOutput::normals, e == "unorm", job.two_channel };
    }
    // Band by band: the kernel's rows around each band are held, not the
    // map (an EXR output streams too; other formats gather the output).
    NormalMapStream stream(src, job.normal, out);
    if (stream.last_rows_needed() > 0)
        stream.give_last_rows(reader.read_rows(src.height - stream.last_rows_needed(),
                                               stream.last_rows_needed()));
    Image proto  = like(stream.proto(), 0, 0);
    proto.width  = src.width;
    proto.height = src.height;
    // The wrap the map was made with goes with it (mkmip takes it as its
    // default), so a tileable map stays tileable down a pipe.
    proto.metadata.strings["wrapmodes"] = std::string(name_of(wrap_names, job.normal.wrap.s))
                                          + "," + name_of(wrap_names, job.normal.wrap.t);
    ImageWriter writer(output, proto, wo);
    for (int y = 0; y < src.height;) {
        const Image band =
            reader.read_band(rows_within_budget(src, band_rows_for(src), ro.limits));
        y += band.height;
        writer.write_rows(stream.push(band));
        report(job.progress, 0.9 * y / src.height);
    }
    writer.finish();
    report(job.progress, 1.0);
}

IntegrabilityReport check_normal_map_file(const std::string& input, const ReadOptions& read,
                                          const std::string& encoding, Wrap2D wrap)
{
    ReadOptions ro = read;
    ro.data        = true;
    Image n        = read_image(input, ro);
    if (n.channels < 3)
        throw Error(input, "a normal map needs 3 channels (x, y, z); this image has "
                               + std::to_string(n.channels));
    bool unorm = encoding.empty() ? is_integer(n.source_format) : encoding == "unorm";
    decode_normals(n, unorm ? NormalEncoding::unorm : NormalEncoding::snorm);
    return check_integrability(n, wrap);
}

} // namespace texkit
