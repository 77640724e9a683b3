// Environment maps as files: reading one in any layout (or six face
// files), writing one, and cube2latlong's and latlong2cube's run.
#pragma once

#include <string>
#include <vector>

#include "texkit/algo/env/envmap.h"
#include "texkit/io/io.h"

namespace texkit::env {

// What '%' stands for in six-face file names, +X -X +Y -Y +Z -Z in order.
enum class FaceNames { automatic, signed_axes, short_axes, long_axes, sides };
inline constexpr Named<FaceNames> face_names_names[] = {
    { "auto", FaceNames::automatic }, // input: the first set whose files exist
    { "+X", FaceNames::signed_axes }, // +X -X +Y -Y +Z -Z (OpenEXR's, texkit's)
    { "px", FaceNames::short_axes },  // px nx py ny pz nz (three.js, cmgen)
    { "posx", FaceNames::long_axes }, // posx negx posy negy posz negz
    { "right", FaceNames::sides },    // right left top bottom front back
};
// Face f's file: the pattern with its '%' replaced by that name.
std::string face_file(const std::string& pattern, int f, FaceNames names);

// Reads INPUT (a name with '%' for six face files) as an environment:
// layout forced or detected (reported in *detected). With
// `conv_from_file`, a cube file's texkit:convention attribute (texkit writes
// it) replaces `conv`, and the caller's frame becomes the file's.
// Six face files are named by `names` (automatic: the first naming whose
// six files all exist). `layout_option` is the option the messages name
// (texrender's is --env-layout).
Environment read_environment(const std::string& input, Layout forced, Convention& conv,
                             Projection proj, const ReadOptions& read,
                             Layout* detected = nullptr, bool conv_from_file = false,
                             FaceNames names                  = FaceNames::automatic,
                             const std::string& layout_option = "input-layout");

// Sets img's EXR envmap attribute for a `format` file of this layout: 0 for
// an equirect lat-long, 1 for OpenEXR's own vstrip, else none; and, for a
// cube, texkit:convention (openexr or gl), so a reader knows the frame.
void tag_envmap(Image& img, Layout layout, Convention conv, Projection proj,
                const std::string& format);

// The frame an output's cube faces are rendered in: gl for a KTX2 or DDS
// cube map (the GPU's own), else `conv`.
Convention output_convention(const std::string& output, Layout layout,
                             const WriteOptions& write, Convention conv);

// Writes rendered faces (or one lat-long) to OUTPUT: one image in the
// layout, or six files when the name has '%'. Sets the EXR envmap
// attribute for OpenEXR's own layouts (lat-long equirect, vstrip). A KTX2
// or DDS output of a cube layout is a cube map: six faces, which must be
// in the gl frame (output_convention).
void write_environment(const std::string& output, std::vector<Image> images, Layout layout,
                       Convention conv, Projection proj, const WriteOptions& write,
                       FaceNames names = FaceNames::signed_axes);

// Refuses (usage Error) an output of this many texels that would not fit
// the memory budget, before anything is allocated for it.
void check_output_budget(uint64_t texels, int channels, const Limits& limits);

// The layout an output is written in: `requested`, or faces when the name
// has '%' (vstrip being only the default); throws a usage Error for a
// combination that cannot work.
Layout output_layout(const std::string& output, Layout requested);

// cube2latlong's and latlong2cube's job.
struct EnvJob {
    ReadOptions read;
    WriteOptions write;
    Layout in_layout          = Layout::automatic;
    Layout out_layout         = Layout::latlong;
    Convention convention     = Convention::openexr;
    bool convention_given     = true; // false: a cube input's own texkit:convention wins
    Projection in_projection  = Projection::equirect;
    Projection out_projection = Projection::equirect;
    int width                 = 0; // lat-long output width (0: four times the face size)
    int face_size             = 0; // cube output face size (0: input width / 4)
    int samples               = 0; // 0: auto_samples
    Resampling filter         = Resampling::area;
    double rotate             = 0; // degrees about +Y (Environment::rotate_about_up)
    double exposure           = 0; // EV: every texel times 2^exposure
    FaceNames in_face_names   = FaceNames::automatic;   // six input files
    FaceNames out_face_names  = FaceNames::signed_axes; // six output files
    Progress progress; // the whole run: reading, rendering, writing
};
struct EnvReport {
    Layout input_layout;
    int samples   = 0;
    int out_width = 0, out_height = 0;
};
// `shared`: an environment already read (and turned and exposed) instead
// of reading `input`.
EnvReport convert_environment(const std::string& input, const std::string& output,
                              const EnvJob& job, const Environment* shared = nullptr);

} // namespace texkit::env
