// mkmip's library entry point: an image file in, a MIP-mapped texture out.
#pragma once

#include <string>
#include <vector>

#include "texkit/algo/mip/pyramid.h"
#include "texkit/io/io.h"

namespace texkit {

struct MipTextureOptions {
    ReadOptions read;   // read.data is set by the options below
    WriteOptions write; // tiles default to 64x64, compression to zip
    PyramidOptions pyramid;
    bool linear = false; // store linear light even for sRGB inputs
    // The input is a unit normal map: filter vectors and renormalise.
    bool normal_map     = false;
    bool variance_alpha = false; // with normal_map: Toksvig 1-|mean n| in alpha
    // "" = by storage type: integer files unorm (n*0.5+0.5), float snorm.
    std::string normal_encoding;
    // Write Williams' packed single-image layout instead of a MIP file.
    bool williams = false;
    // Also write each level to its own file, '#' replaced by the level number.
    std::string levels_pattern;
    // A lat-long environment map (forced here, or the input's envmap
    // attribute says so): written as OIIO's "LatLong Environment", which
    // TextureSystem::environment() looks up, wrapped periodic in s and
    // clamp in t unless `wrap_given`.
    bool envlatl    = false;
    bool wrap_given = false; // pyramid.wrap was asked for, not a default
    bool nomipmap   = false; // level 0 alone (maketx --nomipmap)
    // > 0: keep each level's alpha-test coverage at this reference equal to
    // level 0's (keep_alpha_coverage).
    double alpha_coverage = 0;
    // Store colour premultiplied by alpha (else straight, as read).
    bool premultiplied = false;
    // Store straight colour from a premultiplied input (EXR): divided by
    // alpha after filtering.
    bool unpremult = false;
    // --colorconvert's OUT: the colour space stored ("" = the input's); its
    // IN is read.colorspace.
    std::string output_colorspace;
    // Level 0 resampled first: "pow2", "mult4" or "WxH" ("" = as read);
    // the size it means, set from the input's.
    std::string resize;
    int resize_width = 0, resize_height = 0;
    // maketx's detections (make_mip_texture's apply_detections).
    bool opaque_detect = false, monochrome_detect = false, constant_color_detect = false;
    // --swizzle: a letter per output channel (r g b a, x y z w, 0, 1);
    // swizzle_from is what make_mip_texture makes of it.
    std::string swizzle;
    std::vector<int> swizzle_from;
    // --pack: 2 to 4 sources (FILE, FILE:r|g|b|a, or a number), one per
    // channel, read as data, instead of the input.
    std::vector<std::string> pack;
    Notes notes; // what is made: levels, filter, wrap, kind
};

// Reads `input`, builds every level, writes `output` (atomically; "-" for
// stdout). Throws Error.
void make_mip_texture(const std::string& input, const std::string& output,
                      const MipTextureOptions& opts);

// The same from an image file's bytes held in memory (the glTF pass's
// embedded images); `name` is what messages call it.
void make_mip_texture_from_memory(std::vector<unsigned char> bytes, const std::string& name,
                                  const std::string& output, const MipTextureOptions& opts);

// The same for every tile of a UDIM set when `input` holds a UDIM token
// (<UDIM>, %(UDIM)d or _MAPID_; `output` and a --levels pattern then name
// each tile's files with one too); else make_mip_texture.
void make_mip_texture_set(const std::string& input, const std::string& output,
                          const MipTextureOptions& opts);
bool is_udim_pattern(const std::string& name);

// PATTERN with every '#' replaced by `level` (no printf formatting).
std::string level_file_name(const std::string& pattern, int level);

} // namespace texkit
