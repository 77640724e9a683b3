// cube2latlong: cube maps (any layout) and probes to latitude-longitude maps.
#include <texkit/cli.h>
#include <texkit/envmap.h>

int main(int argc, char** argv)
{
    namespace env = texkit::env;
    texkit::cli::Tool tool("cube2latlong",
                           "Turn a cube map (or light probe) into a latitude-longitude "
                           "environment map, each texel the solid-angle average of the "
                           "input over it.");
    CLI::App& app = tool.app();
    std::string layout = "auto", convention = "openexr", projection = "equirect";
    env::EnvJob job;
    app.add_option("--layout", layout,
                   "Input layout: auto (envmap attribute, then aspect ratio), vstrip, "
                   "hstrip, 3x2, hcross, vcross, angular, mirrorball, latlong; a name "
                   "with % is six face files")
        ->type_name("L")->capture_default_str();
    app.add_option("--convention", convention,
                   "Cube face frame: openexr or gl (y-up, +Z forward, OpenGL faces)")
        ->type_name("C")->capture_default_str();
    app.add_option("--width", job.width, "Output width W (height W/2; default 4 x face size)")
        ->type_name("W")->check(CLI::Range(2, 65536));
    app.add_option("--projection", projection,
                   "equirect (rows linear in latitude) or cylindrical (equal-area)")
        ->type_name("P")->capture_default_str();
    app.add_option("--samples", job.samples,
                   "N x N samples per output texel (default: from the size ratio)")
        ->type_name("N")->check(CLI::Range(1, 64));
    return tool.run(argc, argv, [&] {
        job.in_layout      = env::parse_layout(layout);
        job.convention     = env::parse_convention(convention);
        job.out_projection = env::parse_projection(projection);
        job.out_layout     = env::Layout::latlong;
        job.read           = tool.read_options(false);
        job.write          = tool.write_options();
        env::EnvReport r   = env::convert_environment(tool.input(), tool.output(), job);
        tool.note(std::string("input layout ") + env::layout_name(r.input_layout) + ", "
                  + std::to_string(r.out_width) + "x" + std::to_string(r.out_height)
                  + " output, " + std::to_string(r.samples) + "x"
                  + std::to_string(r.samples) + " samples per texel");
    });
}
