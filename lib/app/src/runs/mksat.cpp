#include "texkit/app/mksat.h"

#include "texkit/core/error.h"

namespace texkit {

SatCheck make_sat(const std::string& input, const std::string& output, const SatJob& job)
{
    std::string fmt = output_format_name(output, job.write.format);
    if (fmt != "openexr" && fmt != "tiff")
        throw usage_error("a summed-area table must be written as .exr or .tif");
    ReadOptions ro = job.read;
    ro.data        = true;
    ro.progress    = part(job.progress, 0, 0.45);
    Image img      = read_image(input, ro);

    SatOptions o;
    bool integer_input =
        img.source_format == DataFormat::uint8 || img.source_format == DataFormat::uint16;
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
    SummedAreaTable s;
    try {
        s = build_sat(img, o);
    } catch (const Error& e) {
        if (!e.file().empty() || e.kind() != Error::Kind::runtime)
            throw;
        throw Error(input, e.what());
    }
    report(job.progress, 0.5);
    Image proto;
    proto.width                          = s.width;
    proto.height                         = s.height;
    proto.channels                       = s.channels;
    proto.channel_names                  = s.channel_names;
    proto.colorspace                     = "data";
    proto.metadata.strings["texkit:sat"] = "inclusive";
    if (o.offset_mean)
        proto.metadata.floats["texkit:sat_offset"] =
            std::vector<float>(s.offset.begin(), s.offset.begin() + img.channels);
    WriteOptions wo  = job.write;
    DataFormat df    = o.type == SatType::uint32    ? DataFormat::uint32
                       : o.type == SatType::float32 ? DataFormat::float32
                                                    : DataFormat::float64;
    const void* data = o.type == SatType::uint32    ? static_cast<const void*>(s.u32.data())
                       : o.type == SatType::float32 ? static_cast<const void*>(s.f32.data())
                                                    : static_cast<const void*>(s.f64.data());
    SatCheck check;
    if (job.verify_boxes > 0)
        check = verify_sat(s, img, job.verify_boxes);
    wo.progress = part(job.progress, 0.55, 1);
    write_table(output, proto, df, data, wo);
    return check;
}

} // namespace texkit
