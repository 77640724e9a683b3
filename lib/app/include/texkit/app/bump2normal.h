// bump2normal's run: a height map file in, a normal map (or bump-slopes
// image) file out; and the check of a normal map file.
#pragma once

#include <string>

#include "texkit/algo/bump/normalmap.h"
#include "texkit/io/io.h"

namespace texkit {

// bump2normal's library entry point: a height map file in, a normal map
// (or bump-slopes image) file out.
struct NormalMapJob {
    ReadOptions read; // read.data is forced: heights are plain values
    WriteOptions write;
    HeightToNormal normal;
    // "unorm" (n*0.5+0.5), "snorm" (n, signed int8/int16 TIFF or float),
    // "float" (n); "" = unorm for integer outputs, float otherwise.
    std::string encoding;
    bool two_channel = false; // x, y only; the reader rebuilds z
    bool slopes      = false; // write bump_slopes() instead
    Progress progress;        // the whole run: reading, differencing, writing
    Notes notes;              // the encoding chosen
};
void make_normal_map(const std::string& input, const std::string& output,
                     const NormalMapJob& job);

// Reads a normal map file and checks it (encoding as NormalMapJob's; ""
// = unorm for integer files, snorm for float).
IntegrabilityReport check_normal_map_file(const std::string& input, const ReadOptions& read,
                                          const std::string& encoding, Wrap2D wrap);

} // namespace texkit
