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

// --rotate and --exposure: the input turned about the up axis and scaled,
// before anything is made of it.
inline void add_rotate_exposure_options(CLI::App& app, double& rotate, double& exposure)
{
    app.add_option("--rotate", rotate,
                   "Turn the environment about the up axis (+Y) by DEGREES, "
                   "counter-clockwise seen from above (90: the lat-long's centre, +Z, "
                   "moves to +X)")
        ->type_name("DEGREES")
        ->check(texkit::cli::number_in(-36000, 36000));
    app.add_option("--exposure", exposure,
                   "Scale the environment by 2^EV (+1 doubles every texel)")
        ->type_name("EV")
        ->check(texkit::cli::number_in(-64, 64));
}

// --convention, --projection (its help says which side it is for),
// --samples, --rotate and --exposure.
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
    add_rotate_exposure_options(app, job.rotate, job.exposure);
}

// "input layout vstrip, 1024x512 output, 2x2 samples per texel"
inline std::string describe(const EnvReport& r)
{
    return std::string("input layout ") + name_of(layout_names, r.input_layout) + ", "
           + std::to_string(r.out_width) + "x" + std::to_string(r.out_height) + " output, "
           + std::to_string(r.samples) + "x" + std::to_string(r.samples) + " samples per texel";
}

} // namespace texkit::env
