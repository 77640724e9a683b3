// mkmip: MIP-map pyramids (Williams 1983) as tiled multi-level EXR/TIFF.
#include <texkit/app/cli.h>
#include <texkit/app/mkmip.h>
#include <texkit/core/error.h>

int main(int argc, char** argv)
{
    texkit::cli::Tool tool("mkmip", "Build a pre-filtered MIP-map texture (every level down "
                                    "to 1x1) that renderers and OIIO's TextureSystem read.");
    CLI::App& app      = tool.app();
    std::string filter = "box", layout = "mip";
    texkit::cli::WrapOptions wrap;
    wrap.both = "clamp";
    std::vector<int> tile;
    texkit::MipTextureOptions o;
    app.add_option("--filter", filter,
                   "Downsampling filter: " + texkit::choices(texkit::filter_names)
                       + " (box: the exact area average)")
        ->type_name("NAME")
        ->capture_default_str();
    texkit::cli::add_wrap_options(app, wrap,
                                  "Border handling of wider filters, both axes: black, "
                                  "clamp, periodic, mirror; also stored as the texture's "
                                  "wrap mode");
    app.add_option("--tile", tile, "Tile size in texels, 1 to 4096 each (default 64 64)")
        // expected(1, 2), checked below: CLI11 prints "W H x 2" for expected(2).
        ->type_name("W H")
        ->expected(1, 2)
        ->check(texkit::cli::number_in(1, 4096, true));
    app.add_flag("--linear", o.linear,
                 "Store linear light, even for sRGB inputs (default: the input's "
                 "encoding)");
    app.add_option("--layout", layout,
                   "mip (a multi-level texture file) or williams (one image in "
                   "Williams' 1983 packed layout)")
        ->type_name("NAME")
        ->capture_default_str();
    app.add_option("--levels", o.levels_pattern,
                   "Also write each level to its own file; '#' in PATTERN "
                   "becomes the level number")
        ->type_name("PATTERN");
    app.add_flag("--normal-map", o.normal_map,
                 "The input is a unit normal map: filter vectors, renormalise "
                 "each level");
    app.add_flag("--variance-alpha", o.variance_alpha,
                 "With --normal-map: store Toksvig's 1 - |mean normal| in alpha");
    app.add_flag("--nomipmap", o.nomipmap,
                 "Level 0 alone, no smaller levels (as maketx --nomipmap)");
    app.add_flag("--envlatl", o.envlatl,
                 "The input is a lat-long environment map (the default when its envmap "
                 "attribute says so): write a \"LatLong Environment\" texture wrapped "
                 "periodic in s, clamp in t");
    app.add_option("--alpha-coverage", o.alpha_coverage,
                   "Keep the share of texels an alpha test at REF passes the same in "
                   "every level (alpha scaled per level, as texconv -keepcoverage): "
                   "foliage that does not thin out with distance; REF between 0 and 1, "
                   "e.g. 0.5")
        ->type_name("REF")
        ->check(texkit::cli::number_in(0, 1));
    app.add_flag("--premultiplied", o.premultiplied,
                 "Store colour premultiplied by alpha (default: straight alpha, as PNG "
                 "and most engines' GPU textures hold it; colour is filtered weighted "
                 "by alpha either way)");
    bool hash = false;
    app.add_flag("--hash", hash,
                 "Store a SHA-1 of the texels and of how they are read as oiio:SHA-1 (as "
                 "maketx), by which renderers share identical textures");
    app.add_flag("--unpremult", o.unpremult,
                 "Store straight colour from a premultiplied input (EXR): colour divided by "
                 "alpha after filtering (colour conversions of premultiplied colour always "
                 "go through straight colour, as maketx --unpremult)");
    std::vector<std::string> colorconvert;
    app.add_option("--colorconvert", colorconvert,
                   "Convert colour from IN to OUT and store OUT (as maketx; OCIO names from "
                   "--colorconfig, e.g. sRGB ACEScg)")
        ->type_name("IN OUT")
        ->expected(1, 2);
    app.add_option("--swizzle", o.swizzle,
                   "Channels to store, one letter each: r g b a (or x y z w) for the "
                   "input's, 0 or 1 for a constant; e.g. rgb1 (opaque), rrr1 (grey), gggr")
        ->type_name("SPEC");
    app.add_option("--pack", o.pack,
                   "Instead of an input: one channel from each of 2 to 4 files into R, G, B "
                   "(and A), read as data; FILE (its first channel), FILE:r|g|b|a, or a "
                   "number for a constant; e.g. an ORM: --pack ao.png rough.png metal.png")
        ->type_name("SOURCE...")
        ->expected(1, 4);
    app.add_option("--resize", o.resize,
                   "Resample level 0 first, with --filter: pow2 (each side up to a power of "
                   "two), mult4 (up to a multiple of 4, as block formats and "
                   "KHR_texture_basisu want) or WxH")
        ->type_name("SIZE");
    app.add_flag("--opaque-detect", o.opaque_detect,
                 "Store no alpha when it is 1 everywhere (as maketx)");
    app.add_flag("--monochrome-detect", o.monochrome_detect,
                 "Store one channel when R = G = B everywhere (as maketx)");
    app.add_flag("--constant-color-detect", o.constant_color_detect,
                 "Store a one-colour image as one tile (as maketx)");
    app.add_option("--normal-encoding", o.normal_encoding,
                   "With --normal-map: unorm (n*0.5+0.5) or snorm (n); default "
                   "unorm for integer files, snorm for float")
        ->type_name("ENC");

    tool.input_optional_when([&] { return !o.pack.empty(); });
    return tool.run(argc, argv, [&] {
        o.read               = tool.read_options(false);
        o.write              = tool.write_options();
        o.write.content_hash = hash;
        o.pyramid.filter     = texkit::parse_named(texkit::filter_names, filter, "--filter");
        o.pyramid.wrap       = wrap.resolve(texkit::Wrap::clamp);
        o.wrap_given = app.count("--wrap") + app.count("--swrap") + app.count("--twrap") > 0;
        o.pyramid.progress = tool.progress();
        o.notes            = tool.notes();
        if (layout != "mip" && layout != "williams")
            throw texkit::usage_error("unknown --layout '" + layout
                                      + "' (use mip or williams)");
        o.williams = layout == "williams";
        if (o.variance_alpha && !o.normal_map)
            throw texkit::usage_error("--variance-alpha needs --normal-map");
        if (app.count("--alpha-coverage") && !(o.alpha_coverage > 0 && o.alpha_coverage < 1))
            throw texkit::usage_error("--alpha-coverage: the alpha test's reference, "
                                      "between 0 and 1 (not either), e.g. 0.5");
        if (o.normal_map && (app.count("--alpha-coverage") || o.premultiplied))
            throw texkit::usage_error(
                "--alpha-coverage and --premultiplied are for colour with alpha, not "
                "--normal-map");
        if (!colorconvert.empty()) {
            if (colorconvert.size() != 2)
                throw texkit::usage_error("--colorconvert takes two colour spaces, IN OUT "
                                          "(e.g. sRGB ACEScg)");
            if (!o.read.colorspace.empty())
                throw texkit::usage_error("--colorconvert IN OUT names the input's colour "
                                          "space; give no --colorspace");
            o.read.colorspace   = colorconvert[0];
            o.output_colorspace = colorconvert[1];
        }
        if (o.unpremult && o.premultiplied)
            throw texkit::usage_error("--unpremult stores straight colour, --premultiplied "
                                      "premultiplied: give one");
        if (!tile.empty()) {
            if (tile.size() != 2)
                throw texkit::usage_error("--tile takes two sizes, W H (1 to 4096 each)");
            if (tile[0] < 1 || tile[1] < 1 || tile[0] > 4096 || tile[1] > 4096)
                throw texkit::usage_error("--tile sizes must be 1 to 4096");
            o.write.tile_width  = tile[0];
            o.write.tile_height = tile[1];
        }
        if (!o.pack.empty() && !tool.common().inputs.empty())
            throw texkit::usage_error("--pack takes the place of the input; give one or the "
                                      "other");
        if (!o.pack.empty() && o.normal_map)
            throw texkit::usage_error("--pack packs data channels, not a --normal-map");
        texkit::make_mip_texture_set(o.pack.empty() ? tool.input() : std::string(),
                                     tool.output(), o);
    });
}
