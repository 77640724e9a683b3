// gltf2ktx2: a glTF asset's material images to KTX2 (KHR_texture_basisu).
#include <texkit/app/cli.h>
#include <texkit/app/gltf_textures.h>
#include <texkit/core/error.h>

int main(int argc, char** argv)
{
    texkit::cli::Tool tool("gltf2ktx2",
                           "Convert every image a glTF asset's materials sample to a KTX2 in "
                           "Basis Universal's UASTC (KHR_texture_basisu) with its MIP chain: "
                           "base colour and emissive as sRGB, normal maps in UASTC's normal "
                           "mode, the rest as linear data. Writes a GLB (or a .gltf and its "
                           ".bin).");
    tool.output_is_not_an_image();
    CLI::App& app = tool.app();
    texkit::GltfTextureOptions o;
    bool no_fallback = false, no_zstd = false;
    app.add_flag("--no-fallback", no_fallback,
                 "Replace the PNG/JPEG images instead of keeping them as the fallback for "
                 "viewers without KHR_texture_basisu (then in extensionsRequired)");
    app.add_flag("--normal-rgb", o.normal_rgb,
                 "Normal maps as RGB UASTC, which every glTF viewer samples as it is "
                 "(default: UASTC's normal mode, X in RGB and Y in alpha, for a shader that "
                 "rebuilds Z)");
    app.add_option("--resize", o.resize,
                   "Level 0's size: mult4 (the next multiples of 4, as KHR_texture_basisu "
                   "requires) or pow2")
        ->type_name("RULE")
        ->capture_default_str();
    app.add_flag("--no-zstd", no_zstd,
                 "Leave the KTX2s without Zstandard supercompression (default: --zstd 18)");
    return tool.run(argc, argv, [&] {
        const auto& c = tool.common();
        if (!c.gpu_format.empty())
            throw texkit::usage_error("--gpu-format: gltf2ktx2 picks each image's format by "
                                      "what the materials sample it as (uastc-srgb, "
                                      "uastc-normal, uastc)");
        if (!c.compression.empty() || !c.data_format.empty() || c.data)
            throw texkit::usage_error(
                "--compression, --data-format and --data are for image outputs; gltf2ktx2 "
                "writes UASTC, colour or data by each image's use");
        if (!c.format.empty() && c.format != "glb" && c.format != "gltf")
            throw texkit::usage_error("--format is glb or gltf");
        if (no_zstd && c.zstd != 0)
            throw texkit::usage_error("--zstd and --no-zstd together");
        o.container = c.format;
        o.fallback  = !no_fallback;
        o.read      = tool.read_options(false);
        o.write     = tool.write_options();
        o.write.format.clear();
        o.write.zstd_level = no_zstd ? 0 : c.zstd != 0 ? c.zstd : 18;
        o.progress         = tool.progress();
        texkit::convert_gltf_textures(tool.input(), tool.output(), o);
    });
}
