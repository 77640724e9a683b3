#include "texkit/app/measure.h"

#include <cstdio>

#include "texkit/core/names.h"

namespace texkit::tf {

std::string MeasureOptions::resolved() const
{
    if (!reference.empty())
        parse_named(filter_kind_names, reference, "--reference");
    if ((stats || !compare.empty()) && reference.empty())
        return "exact";
    return reference;
}

void add_measure_options(CLI::App& app, MeasureOptions& m)
{
    app.add_option("--reference", m.reference,
                   "The filter --stats and --compare measure against (default exact)")
        ->type_name("NAME");
    app.add_flag("--stats", m.stats,
                 "Print time and texel reads per pixel of both, and RMSE/PSNR against "
                 "the reference");
    app.add_option("--compare", m.compare,
                   "Also write result | reference | error heat map side by side")
        ->type_name("FILE");
}

std::vector<std::string> measure_report(const std::string& filter, const std::string& reference,
                                        const RenderStats& result, const RenderStats& ref,
                                        const Difference& diff, int width, int height)
{
    const double pixels = double(width) * height;
    auto per_pixel      = [&](const RenderStats& s) {
        char buf[96];
        std::snprintf(buf, sizeof buf, "%.3g us/pixel, %.1f reads/pixel",
                           s.seconds * 1e6 / pixels, s.reads_per_pixel);
        return std::string(buf);
    };
    char buf[128];
    std::snprintf(buf, sizeof buf, "%s vs %s: RMSE %.6f, PSNR %.2f dB", filter.c_str(),
                  reference.c_str(), diff.rmse, diff.psnr);
    return { filter + ": " + std::to_string(width) + "x" + std::to_string(height) + ", "
                 + per_pixel(result),
             reference + " (reference): " + per_pixel(ref), buf };
}

} // namespace texkit::tf
