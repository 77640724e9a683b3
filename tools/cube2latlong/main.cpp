// cube2latlong: cube maps (any layout) and probes to latitude-longitude maps.
#include <texkit/app/cli.h>
#include <texkit/app/envmap_options.h>

int main(int argc, char** argv)
{
    namespace env = texkit::env;
    texkit::cli::Tool tool("cube2latlong",
                           "Turn a cube map (or light probe) into a latitude-longitude "
                           "environment map, each texel the solid-angle average of the "
                           "input over it.");
    CLI::App& app      = tool.app();
    std::string layout = "auto";
    env::SharedOptions shared;
    env::EnvJob job;
    // --layout, the older name, stays: the output here is always a lat-long.
    app.add_option("--input-layout,--layout", layout,
                   "Input layout: auto (envmap attribute, then aspect ratio), vstrip, "
                   "hstrip, 3x2, hcross, vcross, angular, mirrorball, latlong; a name "
                   "with % is six face files")
        ->type_name("L")
        ->capture_default_str();
    app.add_option("--width", job.width, "Output width W (height W/2; default 4 x face size)")
        ->type_name("W")
        ->check(texkit::cli::number_in(2, 65536, true));
    env::add_shared_options(app, shared, job,
                            "Output projection: equirect (rows linear in latitude) or "
                            "cylindrical (equal-area)");
    return tool.run(argc, argv, [&] {
        job.in_layout = texkit::parse_named(env::layout_names, layout, "--input-layout");
        env::parse_shared_options(shared, job);
        job.convention_given = app.count("--convention") > 0;
        job.out_projection =
            texkit::parse_named(env::projection_names, shared.projection, "--projection");
        job.out_layout = env::Layout::latlong;
        job.read       = tool.read_options(false);
        job.write      = tool.write_options();
        job.progress   = tool.progress();
        env::convert_environment(tool.input(), tool.output(), job);
    });
}
