// The command-line options the environment tools share.
#pragma once

#include <string>

#include <CLI/CLI.hpp>

#include "texkit/app/envmap.h"

namespace texkit::env {

struct SharedOptions {
    std::string convention = "openexr";
    std::string projection = "equirect";
};

// --convention, the cube face frame (every environment tool has it).
inline void add_convention_option(CLI::App& app, std::string& convention)
{
    app.add_option("--convention", convention,
                   "Cube face frame: openexr or gl (y-up, +Z forward, OpenGL faces); "
                   "a cube input texkit wrote says its own (texkit:convention)")
        ->type_name("C")
        ->capture_default_str();
}

// --convention, --projection (its help says which side it is for) and
// --samples.
inline void add_shared_options(CLI::App& app, SharedOptions& o, EnvJob& job,
                               const std::string& projection_help)
{
    add_convention_option(app, o.convention);
    app.add_option("--projection", o.projection, projection_help)
        ->type_name("P")
        ->capture_default_str();
    app.add_option("--samples", job.samples,
                   "N x N samples per output texel (default: from the size ratio)")
        ->type_name("N")
        ->check(texkit::cli::number_in(1, 64, true));
}

// "input layout vstrip, 1024x512 output, 2x2 samples per texel"
inline std::string describe(const EnvReport& r)
{
    return std::string("input layout ") + name_of(layout_names, r.input_layout) + ", "
           + std::to_string(r.out_width) + "x" + std::to_string(r.out_height) + " output, "
           + std::to_string(r.samples) + "x" + std::to_string(r.samples) + " samples per texel";
}

} // namespace texkit::env
