// bump2normal: height maps to tangent-space normal maps (Blinn 1978).
#include <cstdio>
#include <utility>

#include <texkit/app/bump2normal.h>
#include <texkit/app/cli.h>
#include <texkit/core/error.h>

int main(int argc, char** argv)
{
    texkit::cli::Tool tool("bump2normal", "Turn a height map into a tangent-space normal map "
                                          "(or check a normal map with --check).");
    CLI::App& app       = tool.app();
    std::string channel = "auto", kernel = "central", convention = "opengl";
    texkit::NormalMapJob job;
    bool check = false;
    app.add_option("--channel", channel,
                   "Height source: " + texkit::choices(texkit::height_channel_names)
                       + " (auto: the only channel, the first of two, else luminance)")
        ->type_name("CH");
    app.add_option("--scale", job.normal.scale,
                   "Height units per texel: a height of 1.0 rises S texels")
        ->type_name("S")
        ->check(texkit::cli::number_in(-1e6, 1e6))
        ->capture_default_str();
    app.add_flag("--invert", job.normal.invert, "Depth map: higher values are lower");
    app.add_option("--kernel", kernel,
                   "Finite differences: " + texkit::choices(texkit::kernel_names)
                       + " (all of unit gain)")
        ->type_name("K")
        ->capture_default_str();
    texkit::cli::WrapOptions wrap;
    texkit::cli::add_wrap_options(
        app, wrap, "Borders: clamp (default), periodic (tileable maps) or mirror");
    app.add_option("--normal-convention,--convention", convention,
                   "opengl or gl (+green faces the top of the image; glTF, Blender) or "
                   "directx or dx (green flipped); --convention is the old name (the other "
                   "tools' --convention is the cube face frame)")
        ->type_name("NAME")
        ->capture_default_str();
    app.add_option("--encoding", job.encoding,
                   "unorm (n*0.5+0.5; default for 8/16-bit), snorm (signed), "
                   "float (n in [-1,1]; default for float)")
        ->type_name("ENC");
    app.add_flag("--two-channel", job.two_channel,
                 "Write only x and y (BC5-style; the reader rebuilds z)");
    app.add_flag("--slopes", job.slopes,
                 "Write the 6-channel bump-slopes image of OIIO's TextureSystem "
                 "(as maketx --bumpslopes)");
    app.add_flag("--check", check,
                 "Read a normal map and report on stdout how far it is from "
                 "integrable (a flipped green channel shows)");
    tool.output_optional_when(&check);

    return tool.run(argc, argv, [&] {
        job.normal.channel =
            texkit::parse_named(texkit::height_channel_names, channel, "--channel");
        job.normal.kernel     = texkit::parse_named(texkit::kernel_names, kernel, "--kernel");
        job.normal.wrap       = wrap.resolve(texkit::Wrap::clamp);
        job.normal.convention = texkit::parse_named(texkit::normal_convention_names, convention,
                                                    "--normal-convention");
        job.read              = tool.read_options(true);
        job.write             = tool.write_options();
        job.progress          = tool.progress();
        job.notes             = tool.notes();
        if (check) {
            auto r = texkit::check_normal_map_file(tool.input(), job.read, job.encoding,
                                                   job.normal.wrap);
            if (job.normal.convention == texkit::NormalConvention::directx)
                std::swap(r.mean_abs_curl, r.mean_abs_curl_flipped);
            double rel  = r.mean_abs_slope > 0 ? r.mean_abs_curl / r.mean_abs_slope : 0;
            double relf = r.mean_abs_slope > 0 ? r.mean_abs_curl_flipped / r.mean_abs_slope : 0;
            std::printf("texels %zu\nmean_abs_slope %.6g\nmean_abs_curl %.6g\n"
                        "relative_curl %.6g\nrelative_curl_green_flipped %.6g\n",
                        r.texels, r.mean_abs_slope, r.mean_abs_curl, rel, relf);
            if (relf < 0.5 * rel)
                std::printf("verdict green-flipped (the map follows the other "
                            "convention than --normal-convention %s)\n",
                            convention.c_str());
            else if (rel < 0.05)
                std::printf("verdict integrable\n");
            else
                std::printf("verdict not-integrable\n");
            return;
        }
        tool.note("heights from channel " + channel + (job.normal.invert ? " (inverted)" : "")
                  + ", " + kernel + " differences, scale "
                  + texkit::cli::number_text(job.normal.scale) + ", wrap "
                  + texkit::name_of(texkit::wrap_names, job.normal.wrap.s) + ","
                  + texkit::name_of(texkit::wrap_names, job.normal.wrap.t) + ", " + convention
                  + " normals");
        texkit::make_normal_map(tool.input(), tool.output(), job);
    });
}
