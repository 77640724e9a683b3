// The command-line options the environment tools share.
#pragma once

#include <string>

#include <CLI/CLI.hpp>

#include "texkit/app/cli.h"
#include "texkit/app/env_files.h"

namespace texkit::env {

struct SharedOptions {
    std::string convention = "openexr";
    std::string projection = "equirect";
    std::string face_names; // "" = find the inputs', +X for outputs
    std::string filter = "area";
};

// --convention, the cube face frame (every environment tool has it).
inline void add_convention_option(CLI::App& app, std::string& convention)
{
    app.add_option("--convention", convention,
                   "Cube face frame: openexr, gl (the GPU's face table: texture(cube, d) "
                   "returns the radiance from d; Vulkan, OpenGL, Filament) or threejs "
                   "(three.js's lookup, x mirrored); GPU cubes are gl unless threejs; a "
                   "cube input texkit wrote says its own (texkit:convention)")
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

// --face-names: what '%' stands for in six-face file names.
inline void add_face_names_option(CLI::App& app, std::string& names)
{
    app.add_option("--face-names", names,
                   "Six face files' names for '%': +X (+X -X +Y -Y +Z -Z), px (px nx py ny "
                   "pz nz: three.js, cmgen), posx (posx negx ... negz) or right (right "
                   "left top bottom front back); inputs find theirs by default")
        ->type_name("N");
}
// The names for inputs and for outputs: as given, else found (inputs)
// and +X (outputs).
inline void set_face_names(const std::string& given, FaceNames& in, FaceNames& out)
{
    if (given.empty())
        return;
    in = out = parse_named(face_names_names, given, "--face-names");
    if (out == FaceNames::automatic)
        out = FaceNames::signed_axes;
}

// --convention, --projection (its help says which side it is for),
// --filter, --samples, --rotate and --exposure.
inline void add_shared_options(CLI::App& app, SharedOptions& o, EnvJob& job,
                               const std::string& projection_help)
{
    add_convention_option(app, o.convention);
    app.add_option("--projection", o.projection, projection_help)
        ->type_name("P")
        ->capture_default_str();
    app.add_option("--filter", o.filter,
                   "Resampling: area (each texel the solid-angle average over it), or the "
                   "sharper bilinear, bicubic (Catmull-Rom) or lanczos3 kernels, clamped "
                   "so that nothing rings")
        ->type_name("F")
        ->capture_default_str();
    app.add_option("--samples", job.samples,
                   "N x N samples per output texel (default: from the size ratio; with a "
                   "kernel filter, per output texel of its support)")
        ->type_name("N")
        ->check(texkit::cli::number_in(1, 64, true));
    add_rotate_exposure_options(app, job.rotate, job.exposure);
    add_face_names_option(app, o.face_names);
}

// The options every conversion parses the same way: --convention,
// --filter, --face-names.
inline void parse_shared_options(const SharedOptions& o, EnvJob& job)
{
    job.convention = parse_named(convention_names, o.convention, "--convention");
    job.filter     = parse_named(resampling_names, o.filter, "--filter");
    set_face_names(o.face_names, job.in_face_names, job.out_face_names);
}

} // namespace texkit::env
