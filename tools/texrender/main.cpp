// texrender: one object rendered with a texture filtered per pixel, bump or
// normal mapping, solid textures and environment lighting, so that a
// texture can be judged where it will be used.
#include <cmath>
#include <cstdio>

#include <texkit/app/cli.h>
#include <texkit/app/envmap_options.h>
#include <texkit/app/measure.h>
#include <texkit/app/texrender_run.h>
#include <texkit/core/error.h>

namespace {

texkit::scene::V3 unit_vector(const std::string& option, const std::string& text)
{
    auto v = texkit::cli::parse_numbers(option, text, 3, -1e6, 1e6, "X,Y,Z");
    texkit::scene::V3 d { v[0], v[1], v[2] };
    if (!(texkit::length(d) > 0))
        throw texkit::usage_error(option + " needs a nonzero direction");
    return texkit::normalize(d);
}

} // namespace

int main(int argc, char** argv)
{
    namespace sc  = texkit::scene;
    namespace tf  = texkit::tf;
    namespace env = texkit::env;
    texkit::cli::Tool
        tool("texrender",
             "Render one object (plane, sphere, torus, cube, Newell's teapot) with TEXTURE "
             "filtered per pixel by any of texfilter's filters, bump or normal "
             "mapped, with solid textures and environment lighting; measure the "
             "filter against a reference on the object itself.");
    CLI::App& app = tool.app();
    sc::TexRenderJob job;
    std::string object = "sphere", camera, size, filter = "ewa", lod = "williams", uv_scale,
                solid, env_layout = "auto", convention = "openexr", light;
    tf::MeasureOptions measure;
    std::string albedo;
    texkit::cli::WrapOptions wrap;
    app.add_option("--albedo", albedo, "The colour texture (the same as giving it as INPUT)")
        ->type_name("FILE");
    app.add_option("--object", object, "plane, sphere, torus, cube or teapot")
        ->type_name("NAME")
        ->capture_default_str();
    app.add_option("--camera", camera,
                   "EX,EY,EZ,TX,TY,TZ,FOV: eye, target and vertical field of view in "
                   "degrees; or orthographic (looking down -Z, the object filling the "
                   "frame); default: the object from the front and a little above (the "
                   "plane: texfilter's --scene plane view)")
        ->type_name("CAM");
    app.add_option("--size", size, "Image size, WxH or N for N x N (default 512x512)")
        ->type_name("WxH");
    app.add_option("--filter", filter, texkit::choices(tf::filter_kind_names))
        ->type_name("NAME")
        ->capture_default_str();
    app.add_option("--lod-convention", lod, "MIP level rule of mip-nearest and trilinear")
        ->type_name("C")
        ->capture_default_str();
    app.add_option("--max-aniso", job.render.max_aniso, "Largest anisotropy of aniso and ewa")
        ->type_name("N")
        ->check(texkit::cli::number_in(1, 256, true))
        ->capture_default_str();
    texkit::cli::add_wrap_options(app, wrap,
                                  "Outside the textures: black, clamp, periodic (default) or "
                                  "mirror");
    app.add_option("--uv-scale", uv_scale, "Texture repeats along s and t (one number: both)")
        ->type_name("S[,T]");
    app.add_option("--bump", job.bump, "Height map for Blinn's bump mapping (first channel)")
        ->type_name("FILE");
    app.add_option("--displace", job.displace,
                   "Height map for Cook's displacement mapping (first channel): the surface "
                   "moved along its normal before visibility, silhouettes and all")
        ->type_name("FILE");
    app.add_option("--bump-scale", job.bump_scale,
                   "Height of a texel value of 1 for --bump and --displace, in object units")
        ->type_name("K")
        ->check(texkit::cli::number_in(-1e3, 1e3))
        ->capture_default_str();
    app.add_option("--normal-map", job.normal_map,
                   "Tangent-space normal map as bump2normal writes it (green towards +t; "
                   "8/16-bit: rgb = n/2+1/2, float or snorm: n)")
        ->type_name("FILE");
    app.add_option("--opacity", job.opacity,
                   "Transparency map (Gardner): its alpha, else its first channel; 0 shows "
                   "what is behind the surface")
        ->type_name("FILE");
    app.add_option("--solid", solid, "Solid texture: marble, wood, noise or turbulence")
        ->type_name("NAME");
    app.add_option("--solid-scale", job.solid_scale, "Solid texture frequency per object unit")
        ->type_name("F")
        ->check(texkit::cli::number_in(1e-6, 1e6))
        ->capture_default_str();
    app.add_flag("--no-solid-antialias", job.solid_aliased,
                 "Every octave of the solid texture whatever the pixel's size (to see "
                 "the aliasing the band-limiting removes)");
    app.add_option("--kd", job.kd, "Diffuse weight")
        ->type_name("K")
        ->check(texkit::cli::number_in(0, 1000))
        ->capture_default_str();
    app.add_option("--ks", job.ks, "Specular (reflection, highlight) weight")
        ->type_name("K")
        ->check(texkit::cli::number_in(0, 1000))
        ->capture_default_str();
    app.add_option("--exponent", job.exponent, "Phong exponent of --light's highlight")
        ->type_name("N")
        ->check(texkit::cli::number_in(0, 1e6))
        ->capture_default_str();
    app.add_option("--light", light, "A distant white light in direction X,Y,Z (towards it)")
        ->type_name("X,Y,Z");
    app.add_option("--env", job.env,
                   "Environment (any layout the environment tools read): background, "
                   "mirror reflection, and the exact irradiance for the diffuse term")
        ->type_name("FILE");
    app.add_option("--env-layout", env_layout, "The environment's layout (default: detected)")
        ->type_name("L");
    env::add_convention_option(app, convention);
    env::add_rotate_exposure_options(app, job.rotate, job.exposure);
    app.add_option("--diffuse-map", job.diffuse_map,
                   "D(N) from diffuse-convolve's irradiance map (E/pi) instead of the exact "
                   "irradiance")
        ->type_name("FILE");
    app.add_option("--specular-map", job.specular_map,
                   "S(R) from a prefiltered map (diffuse-convolve --ggx or --phong) instead "
                   "of the mirror reflection")
        ->type_name("FILE");
    app.add_option("--roughness", job.roughness,
                   "S(R) from a GGX prefiltered map of this roughness (alpha = r^2, Karis's "
                   "split sum) made from --env, instead of the mirror reflection")
        ->type_name("R")
        ->check(texkit::cli::number_in(0, 1));
    app.add_option("--samples", job.samples, "Samples per pixel along each axis (N x N)")
        ->type_name("N")
        ->check(texkit::cli::number_in(1, 64, true))
        ->capture_default_str();
    tf::add_measure_options(app, measure);
    // No colour texture: a white object (with --solid its colours), lit.
    tool.input_optional_when([&] {
        return !albedo.empty() || !solid.empty() || !job.env.empty() || !light.empty();
    });
    return tool.run(argc, argv, [&] {
        job.read          = tool.read_options(false);
        job.write         = tool.write_options();
        job.object        = texkit::parse_named(sc::object_kind_names, object, "--object");
        job.render.filter = texkit::parse_named(tf::filter_kind_names, filter, "--filter");
        job.render.lod = texkit::parse_named(tf::lod_convention_names, lod, "--lod-convention");
        if (!solid.empty())
            job.solid = texkit::parse_named(sc::solid_kind_names, solid, "--solid");
        if (!size.empty()) {
            auto wh    = texkit::cli::parse_dimensions("--size", size);
            job.width  = wh.first;
            job.height = wh.second;
        }
        if (camera == "orthographic") {
            job.camera       = sc::default_camera(job.object, true);
            job.camera_given = true;
        } else if (!camera.empty()) {
            auto c            = texkit::cli::parse_numbers("--camera", camera, 7, -1e6, 1e6,
                                                           "EX,EY,EZ,TX,TY,TZ,FOV (or orthographic)");
            job.camera.eye    = { c[0], c[1], c[2] };
            job.camera.target = { c[3], c[4], c[5] };
            job.camera.fov    = c[6];
            job.camera_given  = true;
        }
        if (!uv_scale.empty()) {
            bool two = uv_scale.find(',') != std::string::npos;
            auto v = texkit::cli::parse_numbers("--uv-scale", uv_scale, two ? 2 : 1, 1e-6, 1e6,
                                                "S[,T]");
            job.uv_scale_s = v[0];
            job.uv_scale_t = two ? v[1] : v[0];
        }
        job.wrap = wrap.resolve(texkit::Wrap::periodic);
        if (!light.empty()) {
            job.light     = true;
            job.light_dir = unit_vector("--light", light);
        }
        job.env_layout = texkit::parse_named(env::layout_names, env_layout, "--env-layout");
        job.convention = texkit::parse_named(env::convention_names, convention, "--convention");
        job.reference  = measure.resolved();
        job.compare_file = measure.compare;
        job.progress     = tool.progress();
        if (!albedo.empty() && !tool.common().inputs.empty())
            throw texkit::usage_error("give the colour texture once: as INPUT or --albedo");
        const std::string input = !albedo.empty()                ? albedo
                                  : tool.common().inputs.empty() ? ""
                                                                 : tool.input();
        tool.note(object + " " + std::to_string(job.width) + "x" + std::to_string(job.height)
                  + ", filter " + filter + (job.env.empty() && !job.light ? ", unlit" : "")
                  + (job.reference.empty() ? "" : ", reference " + job.reference));
        sc::TexRenderReport r = sc::texrender(input, tool.output(), job);
        if (measure.stats)
            for (const std::string& line :
                 tf::measure_report(filter, job.reference, r.result, r.reference, r.diff,
                                    r.width, r.height))
                tool.print(line);
    });
}
