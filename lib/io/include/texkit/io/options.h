// What a read or a write is asked to do: limits, colour handling, format,
// compression, progress and notes. Plain data, shared by every codec.
#pragma once

#include <cstdint>
#include <string>

#include "texkit/core/image.h"
#include "texkit/core/limits.h"
#include "texkit/core/names.h"
#include "texkit/core/progress.h"

namespace texkit {

enum class FixNan {
    error, // refuse the input, saying how many values and where the first is
    black, // replace each non-finite value by 0
    box3,  // replace it by the mean of the finite values of its 3x3 block
};
inline constexpr Named<FixNan> fixnan_names[] = {
    { "error", FixNan::error },
    { "black", FixNan::black },
    { "box3", FixNan::box3 },
};

// How hard a GPU block encoder works: each encoder's effort levels
// (texkit's BC encoders: how many end points and partitions they try;
// astcenc's fast, medium and thorough presets).
enum class GpuQuality { fast, normal, best };
inline constexpr Named<GpuQuality> gpu_quality_names[] = {
    { "fast", GpuQuality::fast },
    { "normal", GpuQuality::normal },
    { "best", GpuQuality::best },
};

struct Limits {
    int max_dimension   = 65536;      // per axis, texels
    uint64_t max_memory = 8ull << 30; // bytes for one float image
};

struct ReadOptions {
    Limits limits;
    // false: a colour image. 8/16-bit inputs are taken as sRGB (float ones as
    // linear) unless the file or `colorspace` says otherwise, and the pixels
    // are converted to linear light.
    // true: a data image (heights, normals, tables): plain code values,
    // never colour-converted; Image::colorspace is "data".
    bool data = false;
    std::string colorspace; // overrides the file's colour tag ("" = trust file)
    FixNan fixnan = FixNan::error;
    // Colour (never data, never alpha) clamped in linear light as read:
    // negatives to 0 (`clamp_negative`), values above `clamp_max` to it
    // (0 = no bound), as cmgen --clamp tames HDRIs' negatives and suns.
    bool clamp_negative = false;
    double clamp_max    = 0;
    Progress progress; // read_image: the fraction of rows read
    Notes notes;       // one line on what the file holds, once its header is read
    // The caller reads the image in bands and holds no whole copy (a tool
    // that streams): the memory budget bounds each band read, and a whole
    // read, not the image as its header declares it. Whatever else the
    // caller holds it checks itself (check_memory_budget).
    bool in_bands = false;
};

struct WriteOptions {
    std::string format; // "exr", "tif", "png", ... ("" = from the extension)
    // unknown = the image's source_format if the format stores it, else float.
    DataFormat data_format = DataFormat::unknown;
    std::string compression; // OIIO names: "zip", "none", "piz", "dwaa:45" ...
    // Colour encoding to store ("" = the rule: integer outputs get the
    // input's encoding, sRGB for linear sources; float outputs are linear).
    std::string colorspace;
    int tile_width  = 0; // 0 = scanline file
    int tile_height = 0;
    std::string software; // provenance, stored as the "Software" attribute
    // KTX2 and DDS outputs (texkit/io/gpu.h): the GPU format by name ("" =
    // the default for what the image holds), the encoders' effort, and
    // whether the image is a normal map (x, y, z in [0, 1]: BC5 by default).
    std::string gpu_format;
    GpuQuality gpu_quality = GpuQuality::normal;
    int zstd_level         = 0; // > 0: KTX2 levels Zstandard-compressed at this level
    float uastc_rdo        = 0; // > 0: UASTC rate-distortion for zstd, this lambda
    bool normal_map        = false;
    // The colour is premultiplied by alpha: KTX2's DFD says so
    // (KHR_DF_FLAG_ALPHA_PREMULTIPLIED).
    bool premultiplied_alpha = false;
    // MIP textures (TextureWriter) in EXR or TIFF: store "oiio:SHA-1", a
    // hash of the texels and of what says how they are read, as maketx
    // does, so that renderers share identical textures.
    bool content_hash = false;
    Progress progress; // the fraction written (EXR as its chunks go; others at the end)
    Notes notes;       // one line on each file written: name, size, format
};

} // namespace texkit
