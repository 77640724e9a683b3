// texfilter: a texture through a perspective warp with every classic filter,
// measured against the exact area-weighted reference.
#include <cmath>
#include <cstdio>
#include <sstream>

#include <texkit/app/cli.h>
#include <texkit/app/measure.h>
#include <texkit/app/texfilter_run.h>
#include <texkit/core/error.h>

int main(int argc, char** argv)
{
    namespace tf = texkit::tf;
    texkit::cli::Tool tool("texfilter",
                           "Render a texture seen through a perspective warp with one "
                           "of the classic texture filters, and measure it against the "
                           "exact area-weighted reference.");
    CLI::App& app = tool.app();
    std::string quad, size, filter = "ewa", scene = "plane", camera, lod = "williams";
    tf::MeasureOptions measure;
    texkit::cli::WrapOptions wrap;
    tf::TexFilterJob job;
    app.add_option("--filter", filter, texkit::choices(tf::filter_kind_names))
        ->type_name("NAME")
        ->capture_default_str();
    app.add_option("--quad", quad,
                   "Where the texture's corners (0,0) (w,0) (0,h) (w,h) land in the "
                   "output, in pixels: X0,Y0,X1,Y1,X2,Y2,X3,Y3")
        ->type_name("POINTS");
    app.add_option("--scene", scene,
                   "plane: a camera over an infinite textured ground plane (the "
                   "default warp)")
        ->type_name("NAME")
        ->capture_default_str();
    app.add_option("--camera", camera,
                   "For --scene plane: HEIGHT,TILT,FOV (height in texture widths, "
                   "degrees below the horizon, vertical field of view; default "
                   "0.1,20,60)")
        ->type_name("H,T,F");
    app.add_option("--uvmap", job.uvmap,
                   "Per-pixel texture coordinates (u,v in [0,1], v up) from a render's "
                   "UV pass; the output has its size")
        ->type_name("FILE");
    app.add_option("--size", size, "Output size, WxH or N for N x N (default: the texture's)")
        ->type_name("WxH");
    texkit::cli::add_wrap_options(app, wrap,
                                  "Outside the texture: black, clamp, periodic (the plane "
                                  "tiles to the horizon) or mirror; default black for "
                                  "--quad, periodic otherwise");
    app.add_option("--lod-convention", lod,
                   "MIP level for mip-nearest and trilinear: williams (longer "
                   "derivative vector), pbrt (2 x largest component) or oiio (largest "
                   "component)")
        ->type_name("C")
        ->capture_default_str();
    app.add_option("--max-aniso", job.render.max_aniso,
                   "Largest anisotropy of aniso (probes) and ewa (ellipse clamp)")
        ->type_name("N")
        ->check(texkit::cli::number_in(1, 256, true))
        ->capture_default_str();
    app.add_option("--sat", job.sat_file,
                   "For --filter sat: mksat's float table of this texture instead of "
                   "building one")
        ->type_name("FILE");
    tf::add_measure_options(app, measure);
    return tool.run(argc, argv, [&] {
        job.read          = tool.read_options(false);
        job.write         = tool.write_options();
        job.render.filter = texkit::parse_named(tf::filter_kind_names, filter, "--filter");
        job.render.lod = texkit::parse_named(tf::lod_convention_names, lod, "--lod-convention");
        if (scene != "plane")
            throw texkit::usage_error("unknown --scene '" + scene + "' (use plane)");
        int warps = !quad.empty() + !job.uvmap.empty();
        if (warps > 1)
            throw texkit::usage_error("give one warp: --quad or --uvmap");
        if (!camera.empty() && warps)
            throw texkit::usage_error(
                "--camera is for --scene plane, not with --quad or --uvmap");
        if (!quad.empty()) {
            std::vector<double> q = texkit::cli::parse_numbers("--quad", quad, 8, -1e9, 1e9,
                                                               "X0,Y0,X1,Y1,X2,Y2,X3,Y3");
            for (int k = 0; k < 4; ++k)
                job.quad[k] = { q[2 * k], q[2 * k + 1] };
            job.have_quad = true;
        }
        if (!camera.empty()) {
            std::vector<double> c =
                texkit::cli::parse_numbers("--camera", camera, 3, -1e9, 1e9, "HEIGHT,TILT,FOV");
            job.camera = { c[0], c[1], c[2] };
        }
        if (!size.empty()) {
            auto wh    = texkit::cli::parse_dimensions("--size", size);
            job.width  = wh.first;
            job.height = wh.second;
        }
        job.wrap = wrap.resolve(job.have_quad ? texkit::Wrap::black : texkit::Wrap::periodic);
        if (!job.sat_file.empty() && job.render.filter != tf::FilterKind::sat
            && measure.reference != "sat")
            throw texkit::usage_error("--sat is for --filter sat");
        job.reference    = measure.resolved();
        job.compare_file = measure.compare;
        job.progress     = tool.progress();
        tool.note("filter " + filter + " (LOD " + lod + ", max anisotropy "
                  + std::to_string(job.render.max_aniso) + "), warp "
                  + (job.have_quad ? "--quad " + quad
                     : !job.uvmap.empty()
                         ? "--uvmap " + job.uvmap
                         : "plane camera " + (camera.empty() ? "0.1,20,60" : camera))
                  + ", wrap " + texkit::name_of(texkit::wrap_names, job.wrap.s) + ","
                  + texkit::name_of(texkit::wrap_names, job.wrap.t)
                  + (job.reference.empty() ? "" : ", reference " + job.reference));
        tf::TexFilterReport r = tf::texfilter(tool.input(), tool.output(), job);
        if (measure.stats)
            for (const std::string& line :
                 tf::measure_report(filter, job.reference, r.result, r.reference, r.diff,
                                    r.width, r.height))
                tool.print(line);
    });
}
