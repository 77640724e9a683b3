#include "texkit/app/bump2normal.h"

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
    ro.progress    = part(job.progress, 0, 0.45);
    Image src      = read_image(input, ro);

    WriteOptions wo = job.write;
    wo.colorspace   = "data";
    wo.normal_map   = !job.slopes;
    if (job.slopes && is_gpu_container(output, wo.format))
        throw usage_error("--slopes writes six float channels, more than a GPU format holds; "
                          "write an .exr");
    wo.progress = part(job.progress, 0.5, 1);
    if (wo.data_format == DataFormat::unknown)
        wo.data_format = src.source_format;
    // The wrap the map was made with goes with it (mkmip takes it as its
    // default), so a tileable map stays tileable down a pipe.
    const std::string wrapmodes = std::string(name_of(wrap_names, job.normal.wrap.s)) + ","
                                  + name_of(wrap_names, job.normal.wrap.t);
    if (job.slopes) {
        Image sl                         = bump_slopes(src, job.normal);
        sl.metadata.strings["wrapmodes"] = wrapmodes;
        if (wo.data_format != DataFormat::half)
            wo.data_format = DataFormat::float32; // slopes are signed, unbounded
        note(job.notes, "writing OpenImageIO's six bump-slope channels");
        report(job.progress, 0.5);
        write_image(output, sl, wo);
        return;
    }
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
    note(job.notes, "encoding normals as " + e + (e == "unorm" ? " (n * 0.5 + 0.5)" : " (n)")
                        + (job.two_channel ? ", x and y only" : ""));
    Image n = height_to_normals(src, job.normal, e == "unorm", job.two_channel);
    src     = Image();
    report(job.progress, 0.5);
    n.metadata.strings["wrapmodes"] = wrapmodes;
    write_image(output, n, wo);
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
