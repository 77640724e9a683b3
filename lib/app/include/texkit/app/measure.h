// What texfilter and texrender share on their command lines: measuring a
// filter against a reference filter (--reference, --stats, --compare).
#pragma once

#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "texkit/algo/filter/texfilter.h"

namespace texkit::tf {

struct MeasureOptions {
    std::string reference; // as given ("" = none)
    std::string compare;   // --compare's file
    bool stats = false;
    // The reference to render: as given, else exact when --stats or
    // --compare asks for one, else none (""). Throws a usage Error for an
    // unknown filter name.
    std::string resolved() const;
};
void add_measure_options(CLI::App& app, MeasureOptions& m);

// --stats' three lines: the filter's time and reads a pixel, the
// reference's, and the difference between them.
std::vector<std::string> measure_report(const std::string& filter, const std::string& reference,
                                        const RenderStats& result, const RenderStats& ref,
                                        const Difference& diff, int width, int height);

} // namespace texkit::tf
