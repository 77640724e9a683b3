// texfilter's run: a texture file through a warp with one filter, the
// result (and a comparison sheet) out, measured against a reference filter.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "texkit/algo/filter/texfilter.h"
#include "texkit/io/io.h"

namespace texkit::tf {

struct TexFilterJob {
    ReadOptions read;
    WriteOptions write;
    int width = 0, height = 0; // 0: the texture's size
    bool have_quad = false;
    std::array<Vec2, 4> quad;
    Camera camera; // when neither quad nor uvmap is given
    std::string uvmap;
    Wrap2D wrap; // outside the texture (the tool's default:
                 // periodic for scenes, black for quads)
    RenderOptions render;
    std::string sat_file;
    std::string reference; // filter name; "" = none
    std::string compare_file;
    Progress progress; // the whole run: reading, rendering, writing
};
struct TexFilterReport {
    RenderStats result, reference;
    bool have_reference = false;
    Difference diff;
    int width = 0, height = 0;
};
// A texture file's level 0 and, when one of `filters` samples a pyramid
// and the file is a MIP-mapped EXR (mkmip's output), its lower levels, in
// one open (stdin too).
std::vector<Image> read_texture_levels(const std::string& path, const ReadOptions& read,
                                       const std::vector<FilterKind>& filters);

// The texture of `levels` (read_texture_levels) made ready for each of
// `filters`: the file's MIP levels when they are a whole chain of texkit's
// sizes read with no conversion, else a pyramid built with a box filter;
// the tables the summed filters need (refused over read.limits' memory
// budget), `sat` (mksat's table) in place of a built one.
Texture make_texture(const std::string& path, std::vector<Image> levels,
                     const ReadOptions& read, Wrap2D wrap,
                     const std::vector<FilterKind>& filters, const AreaTable* sat = nullptr);

TexFilterReport texfilter(const std::string& texture, const std::string& output,
                          const TexFilterJob& job);

} // namespace texkit::tf
