// texfilter's whole run: read, build what the filters need, render, compare,
// write.
#include "texkit/algo/filter/texfilter.h"

#include <algorithm>
#include <cmath>
#include <iterator>
#include <memory>

#include "texkit/algo/mip/pyramid.h"
#include "texkit/app/texfilter_run.h"
#include "texkit/core/error.h"

namespace texkit::tf {

namespace {

bool needs_pyramid(FilterKind f)
{
    return f == FilterKind::mip_nearest || f == FilterKind::trilinear || f == FilterKind::aniso
           || f == FilterKind::ewa;
}

// The lower levels of a MIP-mapped EXR (mkmip's output), used as they are
// when they are a whole chain of texkit's level sizes and level 0 needed no
// conversion on reading; otherwise none, and the pyramid is built.
bool usable_levels(const std::string& path, const std::vector<Image>& levels)
{
    const Image& base = levels[0];
    auto sizes        = mip_sizes(base.width, base.height);
    if (levels.size() != sizes.size() || base.colorspace != base.source_colorspace)
        return false;
    for (std::size_t l = 1; l < levels.size(); ++l)
        if (levels[l].width != sizes[l].first || levels[l].height != sizes[l].second)
            return false;
    for (std::size_t l = 1; l < levels.size(); ++l)
        for (float v : levels[l].pixels)
            if (!std::isfinite(v))
                throw Error(path, "a MIP level holds NaN or Inf values; rebuild it with "
                                  "mkmip --fixnan");
    return true;
}

// mksat's table of `base`, read once: float tables as images (with the
// subtracted means, texkit:sat_offset), uint32 ones as exact integers.
AreaTable read_sat(const std::string& path, const Image& base, const ReadOptions& opts)
{
    ReadOptions r = opts;
    r.data        = true;
    RowReader reader(path, r);
    const Image& h = reader.header();
    if (h.source_format != DataFormat::uint32) {
        Image table           = reader.read_band(h.height);
        table.metadata.floats = reader.texkit_floats();
        return area_table_from_sat(table, base, path);
    }
    if (base.source_format != DataFormat::uint8 && base.source_format != DataFormat::uint16)
        throw Error(path, "is a uint32 table of 8-bit or 16-bit codes, but the texture is "
                          "not 8-bit or 16-bit");
    const uint64_t bytes = uint64_t(h.width) * uint64_t(h.height) * h.channels * 4;
    if (bytes > opts.limits.max_memory)
        throw Error(path, "is over the memory budget; raise --max-memory");
    std::vector<uint32_t> values(std::size_t(h.width) * h.height * h.channels);
    reader.read_uint32(values.data());
    double code_max = base.source_format == DataFormat::uint8 ? 255.0 : 65535.0;
    return area_table_from_uint32(values, h.width, h.height, h.channels, code_max, base, path);
}

} // namespace

std::vector<Image> read_texture_levels(const std::string& path, const ReadOptions& read,
                                       const std::vector<FilterKind>& filters)
{
    RowReader reader(path, read);
    std::vector<Image> levels;
    levels.push_back(reader.read_band(reader.header().height));
    if (std::any_of(filters.begin(), filters.end(), needs_pyramid)) {
        std::vector<Image> lower = reader.read_lower_levels(levels[0]);
        std::move(lower.begin(), lower.end(), std::back_inserter(levels));
    }
    return levels;
}

Texture make_texture(const std::string& path, std::vector<Image> levels,
                     const ReadOptions& read, Wrap2D wrap,
                     const std::vector<FilterKind>& filters, const AreaTable* sat)
{
    bool pyramid = false, tables = false, area = false;
    for (FilterKind f : filters) {
        pyramid = pyramid || needs_pyramid(f);
        tables  = tables || f == FilterKind::box || f == FilterKind::exact;
        area    = area || (f == FilterKind::sat && !sat);
    }
    // The tables: double per texel and channel (row sums, area table).
    const Image& base = levels[0];
    const uint64_t table_bytes =
        uint64_t(base.width + 1) * uint64_t(base.height + 1) * base.channels * sizeof(double);
    if ((tables || area)
        && table_bytes * ((tables ? 1 : 0) + (area ? 1 : 0)) > read.limits.max_memory)
        throw Error(path, "is too large for the box, sat and exact filters' tables under "
                          "--max-memory");
    if (!pyramid || !usable_levels(path, levels))
        levels.resize(1);
    if (pyramid && levels.size() == 1) {
        PyramidOptions po;
        po.filter = Filter::box;
        po.wrap   = wrap;
        levels    = build_pyramid(std::move(levels[0]), po);
    }
    Texture tex(std::move(levels), wrap);
    for (FilterKind f : filters)
        tex.prepare(f, sat);
    return tex;
}

TexFilterReport texfilter(const std::string& texture, const std::string& output,
                          const TexFilterJob& job)
{
    const bool have_reference = !job.reference.empty();
    const double result_end = have_reference ? 0.3 : 0.9; // the reference is mostly exact: slow
    ReadOptions read        = job.read;
    read.progress           = part(job.progress, 0, 0.05);
    const FilterKind ref_filter =
        have_reference ? parse_named(filter_kind_names, job.reference, "--reference")
                       : FilterKind::exact;
    std::vector<FilterKind> filters { job.render.filter };
    if (have_reference)
        filters.push_back(ref_filter);
    std::vector<Image> levels = read_texture_levels(texture, read, filters);
    const Image& base         = levels[0];

    Image uv;
    if (!job.uvmap.empty()) {
        ReadOptions r = job.read;
        r.data        = true;
        uv            = read_image(job.uvmap, r);
    }
    int width = job.width, height = job.height;
    if (!job.uvmap.empty()) {
        if ((width && width != uv.width) || (height && height != uv.height))
            throw usage_error("--size must be the --uvmap image's size ("
                              + std::to_string(uv.width) + "x" + std::to_string(uv.height)
                              + ") or left out");
        width  = uv.width;
        height = uv.height;
    }
    if (!width) {
        width  = base.width;
        height = base.height;
    }
    const Limits& lim    = job.read.limits;
    const int channels   = base.channels + (base.alpha_channel < 0 ? 1 : 0);
    const uint64_t bytes = uint64_t(width) * uint64_t(height) * channels * sizeof(float);
    if (width > lim.max_dimension || height > lim.max_dimension || bytes > lim.max_memory)
        throw usage_error("a " + std::to_string(width) + "x" + std::to_string(height)
                          + " output is over the limits (--max-memory, 65536 per axis); "
                            "choose a smaller --size or raise --max-memory");
    const Wrap2D wrap = job.wrap;
    std::unique_ptr<Warp> warp;
    if (!job.uvmap.empty())
        try {
            warp = std::make_unique<UVMapWarp>(uv, base.width, base.height);
        } catch (const Error& e) {
            throw Error(job.uvmap, e.what());
        }
    else if (job.have_quad)
        warp = std::make_unique<PerspectiveWarp>(
            homography_from_quad(base.width, base.height, job.quad));
    else
        warp = std::make_unique<PerspectiveWarp>(
            plane_scene(job.camera, base.width, base.height, width, height));

    AreaTable from_file;
    if (!job.sat_file.empty())
        from_file = read_sat(job.sat_file, base, job.read);
    Texture tex = make_texture(texture, std::move(levels), job.read, wrap, filters,
                               job.sat_file.empty() ? nullptr : &from_file);

    TexFilterReport report;
    report.width     = width;
    report.height    = height;
    RenderOptions ro = job.render;
    ro.progress      = part(job.progress, 0.05, result_end);
    Image result     = render(tex, *warp, width, height, ro, &report.result);
    OutputGroup outputs; // --compare and -o: both or neither
    if (have_reference) {
        ro.filter             = ref_filter;
        ro.progress           = part(job.progress, result_end, 0.9);
        Image ref             = render(tex, *warp, width, height, ro, &report.reference);
        report.have_reference = true;
        report.diff           = difference(result, ref);
        if (!job.compare_file.empty())
            write_image(job.compare_file, comparison_sheet(result, ref), job.write);
    }
    WriteOptions wo = job.write;
    wo.progress     = part(job.progress, 0.9, 1);
    write_image(output, result, wo);
    outputs.publish();
    return report;
}

} // namespace texkit::tf
