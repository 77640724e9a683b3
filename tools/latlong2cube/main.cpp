// latlong2cube: latitude-longitude maps (or any environment) to cube maps.
#include <texkit/app/cli.h>
#include <texkit/app/envmap_options.h>
#include <texkit/core/error.h>

int main(int argc, char** argv)
{
    namespace env = texkit::env;
    texkit::cli::Tool tool("latlong2cube",
                           "Turn a latitude-longitude environment map (or any layout "
                           "cube2latlong reads) into a cube map, each texel the "
                           "solid-angle average of the input over it.");
    CLI::App& app      = tool.app();
    std::string layout = "vstrip", input_layout = "auto";
    env::SharedOptions shared;
    env::EnvJob job;
    app.add_option("--layout", layout,
                   "Output layout: vstrip (OpenEXR's 1x6), hstrip, 3x2, hcross, vcross; "
                   "an output name with % writes six face files; or a light probe: "
                   "mirrorball, angular")
        ->type_name("L")
        ->capture_default_str();
    app.add_option("--input-layout", input_layout,
                   "Input layout: auto, latlong, or any cube or probe layout")
        ->type_name("L")
        ->capture_default_str();
    std::string size;
    app.add_option("--size", size,
                   "Face size N, 1 to 32768 (default: input width / 4); a probe's N x N "
                   "(default: input width / 2); NxN too, as other tools' WxH")
        ->type_name("N");
    env::add_shared_options(app, shared, job,
                            "Input lat-long projection: equirect or cylindrical (equal-area)");
    return tool.run(argc, argv, [&] {
        job.out_layout = texkit::parse_named(env::layout_names, layout, "--layout");
        job.in_layout  = texkit::parse_named(env::layout_names, input_layout, "--input-layout");
        env::parse_shared_options(shared, job);
        job.in_projection =
            texkit::parse_named(env::projection_names, shared.projection, "--projection");
        if (!env::is_cube(job.out_layout) && !env::is_probe(job.out_layout))
            throw texkit::usage_error("--layout must be a cube layout (vstrip, hstrip, "
                                      "3x2, hcross, vcross, faces) or a probe (mirrorball, "
                                      "angular)");
        if (!size.empty())
            job.face_size = texkit::cli::parse_square_size("--size", size, 32768);
        job.read     = tool.read_options(false);
        job.write    = tool.write_options();
        job.progress = tool.progress();
        env::convert_environment(tool.input(), tool.output(), job);
    });
}
