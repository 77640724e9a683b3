// gltf2ktx2's library entry point: a glTF 2.0 asset (.gltf with its files,
// or .glb) in, the same asset with every material image as a KTX2
// (KHR_texture_basisu: UASTC, Zstandard) out.
#pragma once

#include <string>

#include "texkit/core/progress.h"
#include "texkit/io/options.h"

namespace texkit {

struct GltfTextureOptions {
    ReadOptions read;   // limits, notes
    WriteOptions write; // gpu_quality, zstd_level (0 = none), notes
    // Keep each original PNG/JPEG as the texture's source, for viewers
    // without KHR_texture_basisu; false replaces them (the extension is then
    // in extensionsRequired).
    bool fallback = true;
    // Normal maps in UASTC's normal mode (X in RGB, Y in alpha: a shader
    // rebuilds Z) or, with normal_rgb, as RGB that any glTF viewer samples.
    bool normal_rgb = false;
    // Level 0's size: "mult4" (KHR_texture_basisu's rule) or "pow2".
    std::string resize = "mult4";
    // "glb" or "gltf" (a .gltf and a .bin beside it); "" = by the output's
    // extension, GLB for anything but .gltf.
    std::string container;
    Progress progress; // by images converted
};

// Reads `input` ("-": a GLB on standard input), converts every image a
// material samples (base colour, emissive, sheen and specular colour as
// sRGB; normal maps as normals; the rest as linear data), each once however
// many textures use it, and writes `output` (GLB, or a .gltf with its .bin;
// all or nothing). Throws Error.
void convert_gltf_textures(const std::string& input, const std::string& output,
                           const GltfTextureOptions& opts);

} // namespace texkit
