// diffuse-convolve: irradiance environment maps (Miller & Hoffman 1984),
// exact or by spherical harmonics (Ramamoorthi & Hanrahan 2001).
#include <cstdio>

#include <texkit/app/cli.h>
#include <texkit/app/diffuse.h>
#include <texkit/app/envmap_options.h>
#include <texkit/core/error.h>
#include <unistd.h>

int main(int argc, char** argv)
{
    namespace env = texkit::env;
    texkit::cli::Tool tool("diffuse-convolve",
                           "Convolve an environment map with the clamped cosine: the "
                           "light a diffuse surface receives, indexed by its normal. "
                           "Output is E/pi (a white Lambertian surface's radiance) "
                           "unless --irradiance.");
    CLI::App& app      = tool.app();
    std::string method = "sh", layout = "latlong", input_layout = "auto",
                convention = "openexr";
    env::IrradianceJob job;
    app.add_option("--method", method,
                   "sh (spherical harmonics up to --order; default), exact (every "
                   "input texel, no approximation; for --ggx and --mips, which are "
                   "otherwise within --tolerance of it) or tree (irradiance within "
                   "--tolerance of exact, from the tree GGX uses; --bundle's, one tree for "
                   "both)")
        ->type_name("M")
        ->capture_default_str();
    app.add_option("--order", job.order, "SH order (default 2: nine coefficients)")
        ->type_name("L")
        ->check(texkit::cli::number_in(0, 16, true))
        ->capture_default_str();
    app.add_flag("--irradiance", job.irradiance, "Write E(n) itself rather than E(n)/pi");
    app.add_option("--phong", job.phong,
                   "The specular map of a normalised Phong lobe of this exponent, "
                   "indexed by the reflection vector (1 = the diffuse map; 0 to 1e6)")
        ->type_name("EXP")
        ->check(texkit::cli::number_in(0, 1e6));
    app.add_option("--ggx", job.ggx,
                   "The split-sum prefiltered radiance of GGX at this roughness "
                   "(alpha = roughness^2; 0.03 to 1), indexed by the reflection vector")
        ->type_name("R")
        ->check(texkit::cli::number_in(0.03, 1));
    app.add_option("--tolerance", job.tolerance,
                   "--ggx, --mips and --method tree: the relative error allowed against the "
                   "texel-by-texel integral (0 to 0.1; 0 is that integral)")
        ->type_name("T")
        ->check(texkit::cli::number_in(0, 0.1))
        ->capture_default_str();
    app.add_option("--min-size", job.min_size,
                   "--mips: stop the roughness levels at this size (a face's side, a "
                   "lat-long's height; cmgen stops at 16); an EXR/TIFF chain goes on "
                   "below it with area averages")
        ->type_name("N")
        ->check(texkit::cli::number_in(1, 32768, true))
        ->capture_default_str();
    std::string roughness_mapping = "linear";
    app.add_option("--roughness-mapping", roughness_mapping,
                   "--mips: the roughness of each level as the consumer reads it: linear "
                   "(k/(levels-1); glTF Sample Viewer), filament (cmgen), threejs (PMREM) or "
                   "unreal (reflection captures); the last two for cube maps")
        ->type_name("M")
        ->capture_default_str();
    app.add_flag("--mips", job.mips,
                 "Write a MIP chain (EXR/TIFF; lat-long or vstrip): level 0 the "
                 "environment, level k GGX at the roughness --roughness-mapping gives it");
    std::string view = "0,0,1";
    app.add_option("--shade", job.shade,
                   "Shade a normal image (or 'sphere'): I = kd D(N) + ks S(R), D the "
                   "diffuse map, S the --phong or --ggx lobe at the reflected view")
        ->type_name("NORMALS");
    app.add_option("--shade-size", job.shade_size, "The size of --shade sphere")
        ->type_name("N")
        ->check(texkit::cli::number_in(1, 16384, true))
        ->capture_default_str();
    app.add_option("--kd", job.kd, "Diffuse weight for --shade (0 to 1000)")
        ->type_name("K")
        ->check(texkit::cli::number_in(0, 1000))
        ->capture_default_str();
    app.add_option("--ks", job.ks, "Specular weight for --shade (0 to 1000)")
        ->type_name("K")
        ->check(texkit::cli::number_in(0, 1000))
        ->capture_default_str();
    app.add_option("--view", view,
                   "Direction towards the viewer for --shade, X,Y,Z, or an image of "
                   "per-pixel view vectors the normals' size")
        ->type_name("V")
        ->capture_default_str();
    app.add_option("--layout", layout,
                   "Output layout: latlong (default) or vstrip, hstrip, 3x2, hcross, "
                   "vcross; an output name with % writes six face files; cubeuv: the whole "
                   "GGX chain as three.js's PMREM atlas (envMap with CubeUVReflectionMapping; "
                   "--size its top face, default 256)")
        ->type_name("L")
        ->capture_default_str();
    app.add_option("--input-layout", input_layout,
                   "Input layout: auto, latlong, or any cube or probe layout")
        ->type_name("L")
        ->capture_default_str();
    env::add_convention_option(app, convention);
    env::add_rotate_exposure_options(app, job.rotate, job.exposure);
    std::string face_names;
    env::add_face_names_option(app, face_names);
    app.add_option("--width", job.width, "Lat-long output width W (height W/2)")
        ->type_name("W")
        ->check(texkit::cli::number_in(2, 65536, true))
        ->capture_default_str();
    std::string size;
    app.add_option("--size", size,
                   "Cube output face size N, 1 to 32768 (default "
                       + std::to_string(job.face_size)
                       + "; --dfg: the table's, default 128); NxN too, as other tools' WxH")
        ->type_name("N");
    app.add_option("--sh-out", job.sh_out,
                   "Also write the radiance SH coefficients L_lm, one 'l m R G B' line "
                   "each ('-': standard output)")
        ->type_name("FILE");
    std::string sh_format = "texkit";
    app.add_option(
           "--sh-format", sh_format,
           "--sh-out's form: texkit ('l m R G B' lines of L_lm), filament (the "
           "pre-scaled irradiance cmgen prints for shaders), threejs (a LightProbe's JSON) or "
           "gltf (EXT_lights_image_based irradianceCoefficients)")
        ->type_name("F")
        ->capture_default_str();
    std::string sh_window = "no";
    app.add_option("--sh-window", sh_window,
                   "cmgen's SH ringing window: no (default), its cutoff W in bands (band "
                   "l times sinc(l/W)^4, none from W on) or auto (cmgen's default: the widest "
                   "W, 3 to 13, leaving no negative irradiance)")
        ->type_name("W")
        ->capture_default_str();
    app.add_option("--sh-in", job.sh_in,
                   "Render the map from such a file instead of an input image")
        ->type_name("FILE");
    std::string dfg;
    app.add_option("--dfg", dfg,
                   "Write the split-sum DFG table instead (no input): karis (Schlick-Smith "
                   "G), filament or filament-multiscatter (cmgen --ibl-dfg's); --size N "
                   "(default 128)")
        ->type_name("MODEL");
    std::string bundle;
    static bool bundling = false;
    app.add_option("--bundle", bundle,
                   "Write a real-time renderer's whole set into folder DIR: skybox, GGX "
                   "chain, irradiance cube, DFG table (KTX2), the SH in every form and a "
                   "glTF EXT_lights_image_based light")
        ->type_name("DIR")
        ->each([](const std::string&) { bundling = true; });
    std::string bundle_for = "gltf";
    app.add_option("--bundle-for", bundle_for,
                   "--bundle's consumer: gltf (KTX2 cubes in the GPU's frame and the glTF "
                   "light: Vulkan, OpenGL, Babylon.js), threejs (pmrem.ktx2, three.js's "
                   "PMREM atlas for envMap and background, and sh_threejs.json) or filament "
                   "(what cmgen --format=ktx --deploy writes: NAME_ibl.ktx, NAME_skybox.ktx, "
                   "sh.txt)")
        ->type_name("C")
        ->capture_default_str();
    bool no_gltf = false;
    app.add_flag("--no-gltf", no_gltf,
                 "--bundle without its glTF light (ibl.gltf and its PNGs; with a "
                 "--roughness-mapping other than linear they cost a second chain)");
    tool.output_optional_when(&bundling);
    tool.input_optional_when([&] { return !job.sh_in.empty() || !dfg.empty(); });
    // A usage error naming the first of `others` that was given.
    auto refuse = [&](const char* why, const char* for_what,
                      std::initializer_list<const char*> others) {
        for (const char* other : others)
            if (app.count(other) > 0)
                throw texkit::usage_error(std::string(why) + other + for_what);
    };
    return tool.run(argc, argv, [&] {
        if (!size.empty())
            job.face_size = texkit::cli::parse_square_size("--size", size, 32768);
        if (!bundle.empty()) {
            if (!tool.output().empty())
                throw texkit::usage_error("--bundle writes into its folder; it takes no -o");
            refuse("--bundle chooses its outputs; ", " is for one map",
                   { "--ggx", "--phong", "--mips", "--shade", "--sh-out", "--sh-in", "--width",
                     "--layout", "--irradiance", "--method", "--sh-format" });
        }
        const auto consumer =
            texkit::parse_named(env::bundle_for_names, bundle_for, "--bundle-for");
        if (app.count("--bundle-for") > 0 && bundle.empty())
            throw texkit::usage_error("--bundle-for says whose files --bundle writes");
        if (consumer == env::BundleFor::threejs)
            refuse("--bundle-for threejs has three.js's levels and no glTF light; ",
                   " does not apply",
                   { "--roughness-mapping", "--min-size", "--no-gltf", "--dfg" });
        if (consumer == env::BundleFor::filament)
            refuse("--bundle-for filament writes cmgen's KTX files and sh.txt, no glTF light "
                   "or DFG table; ",
                   " does not apply", { "--no-gltf", "--dfg" });
        if (no_gltf && bundle.empty())
            throw texkit::usage_error("--no-gltf leaves the glTF light out of --bundle");
        if (!dfg.empty() && bundle.empty()) {
            if (!tool.common().inputs.empty() || !job.sh_in.empty())
                throw texkit::usage_error("--dfg takes no input: the table depends on the "
                                          "BRDF alone");
            refuse("--dfg writes a table alone; ", " is for environment maps",
                   { "--ggx", "--phong", "--mips", "--shade", "--sh-out", "--width", "--layout",
                     "--irradiance", "--method", "--rotate", "--exposure" });
            const auto model = texkit::parse_named(env::dfg_model_names, dfg, "--dfg");
            const int size   = app.count("--size") > 0 ? job.face_size : 128;
            tool.note("computing the " + dfg + " DFG table, " + std::to_string(size) + "x"
                      + std::to_string(size));
            texkit::WriteOptions wo = tool.write_options();
            wo.progress             = tool.progress();
            env::write_dfg_table(tool.output(), model, size, wo,
                                 tool.read_options(true).limits);
            return;
        }
        job.method  = texkit::parse_named(env::irradiance_method_names, method, "--method");
        job.sh_form = texkit::parse_named(env::sh_form_names, sh_format, "--sh-format");
        if (sh_window == "auto")
            job.sh_window_auto = true;
        else if (sh_window != "no")
            try {
                job.sh_window = texkit::cli::parse_number("--sh-window", sh_window, 0.5, 64);
            } catch (const texkit::Error&) {
                throw texkit::usage_error(
                    "--sh-window: '" + sh_window
                    + "' is not no, auto or a cutoff from 0.5 to 64 bands");
            }
        job.roughness_mapping = texkit::parse_named(env::roughness_mapping_names,
                                                    roughness_mapping, "--roughness-mapping");
        if (layout == "cubeuv") {
            refuse("--layout cubeuv has three.js's levels; ", " does not apply",
                   { "--roughness-mapping", "--min-size", "--ggx", "--phong", "--shade",
                     "--irradiance" });
            job.cube_uv           = true;
            job.mips              = true;
            job.roughness_mapping = env::RoughnessMapping::threejs;
            if (app.count("--size") == 0)
                job.face_size = 256;
            layout = "vstrip"; // its faces' frame and sizes are a cube's
        }
        job.out_layout = texkit::parse_named(env::layout_names, layout, "--layout");
        // An output name with % is six faces, as in latlong2cube.
        if (app.count("--layout") == 0 && tool.output().find('%') != std::string::npos)
            job.out_layout = env::Layout::faces;
        job.in_layout  = texkit::parse_named(env::layout_names, input_layout, "--input-layout");
        job.convention = texkit::parse_named(env::convention_names, convention, "--convention");
        job.convention_given = app.count("--convention") > 0;
        if (job.out_layout != env::Layout::latlong && !env::is_cube(job.out_layout))
            throw texkit::usage_error("--layout must be latlong or a cube layout");
        if (!job.sh_in.empty() && !tool.common().inputs.empty())
            throw texkit::usage_error(
                "--sh-in replaces the input image; give one or the other");
        if (!job.sh_in.empty() && app.count("--sh-window") > 0)
            throw texkit::usage_error("--sh-window acts on the coefficients of an input image, "
                                      "not on --sh-in's");
        if (!job.sh_in.empty() && (app.count("--rotate") > 0 || app.count("--exposure") > 0))
            throw texkit::usage_error("--rotate and --exposure act on an input image, not on "
                                      "--sh-in coefficients");
        // An image of per-pixel view vectors if such a file exists, else a
        // direction X,Y,Z.
        if (access(view.c_str(), F_OK) == 0) {
            job.view_image = view;
        } else {
            auto v = texkit::cli::parse_numbers("--view", view, 3, -1e6, 1e6,
                                                "X,Y,Z (or an image file of view vectors)");
            if (v[0] * v[0] + v[1] * v[1] + v[2] * v[2] == 0)
                throw texkit::usage_error("--view needs a nonzero direction");
            job.view = { float(v[0]), float(v[1]), float(v[2]) };
        }
        env::set_face_names(face_names, job.in_face_names, job.out_face_names);
        job.read     = tool.read_options(false);
        job.write    = tool.write_options();
        job.progress = tool.progress();
        if (!bundle.empty()) {
            env::BundleGiven given;
            given.size              = app.count("--size") > 0;
            given.min_size          = app.count("--min-size") > 0;
            given.roughness_mapping = app.count("--roughness-mapping") > 0;
            given.sh_window         = app.count("--sh-window") > 0;
            job                     = env::bundle_defaults(job, consumer, given);
            const auto model        = dfg.empty()
                                          ? env::DfgModel::filament
                                          : texkit::parse_named(env::dfg_model_names, dfg, "--dfg");
            tool.note("writing the " + std::to_string(job.face_size) + "^2 bundle into "
                      + bundle);
            env::write_bundle(tool.input(), bundle, job, model, !no_gltf, consumer);
            return;
        }
        // What is computed, and how.
        const std::string ggx_how = job.method == env::IrradianceMethod::exact
                                        ? "the exact integral"
                                        : "within " + texkit::cli::number_text(job.tolerance)
                                              + " of the exact integral";
        std::string what =
            job.cube_uv ? "three.js's PMREM atlas (each level " + ggx_how + ")"
            : job.mips  ? "a GGX MIP chain (each level " + ggx_how + ")"
            : job.ggx >= 0
                ? "GGX at roughness " + texkit::cli::number_text(job.ggx) + " (" + ggx_how + ")"
            : job.phong > 0 ? "Phong lobe of exponent " + texkit::cli::number_text(job.phong)
                                  + (method == "sh" && job.sh_in.empty()
                                         ? " by SH of order " + std::to_string(job.order)
                                     : job.sh_in.empty() ? " (exact integral)"
                                                         : " by SH from " + job.sh_in)
            : !job.sh_in.empty() ? "irradiance by SH from " + job.sh_in
            : method == "sh"     ? "irradiance by SH of order " + std::to_string(job.order)
            : method == "tree"   ? "irradiance (" + ggx_how + ")"
                                 : "irradiance (exact integral)";
        if (!job.shade.empty())
            what += ", shading " + job.shade;
        tool.note("computing " + what);
        static const std::string none;
        env::IrradianceReport r =
            env::diffuse_convolve(job.sh_in.empty() ? tool.input() : none, tool.output(), job);
        if (r.sh_window > 0) {
            char text[64];
            std::snprintf(text, sizeof text, "SH ringing window: cutoff %.2f bands (auto)",
                          r.sh_window);
            tool.note(text);
        }
    });
}
