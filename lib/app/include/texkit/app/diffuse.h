// diffuse-convolve's run: an environment file (or SH coefficients) in; an
// irradiance or prefiltered specular map, a MIP chain, or a shaded image out.
#pragma once

#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "texkit/algo/ibl/dfg.h"
#include "texkit/algo/ibl/irradiance.h"
#include "texkit/algo/ibl/roughness.h"
#include "texkit/app/env_files.h"
#include "texkit/io/io.h"

namespace texkit::env {

enum class IrradianceMethod { sh, exact, tree };
inline constexpr Named<IrradianceMethod> irradiance_method_names[] = {
    { "sh", IrradianceMethod::sh },
    { "exact", IrradianceMethod::exact },
    { "tree", IrradianceMethod::tree },
};

// diffuse-convolve's job.
struct IrradianceJob {
    ReadOptions read;
    WriteOptions write;
    IrradianceMethod method = IrradianceMethod::sh;
    int order               = 2;
    bool irradiance         = false; // E rather than E/pi
    Layout in_layout        = Layout::automatic;
    Layout out_layout       = Layout::latlong;
    Convention convention   = Convention::openexr;
    bool convention_given   = true;       // false: a cube input's own texkit:convention wins
    int width               = 128;        // lat-long output
    int face_size           = 32;         // cube output
    std::string sh_out;                   // write the radiance coefficients here ("-": stdout)
    ShForm sh_form      = ShForm::texkit; // ... in this consumer's form
    double sh_window    = 0;              // > 0: cmgen's ringing window at this cutoff (bands)
    bool sh_window_auto = false;          // cmgen's own choice of the cutoff (auto_sh_window)
    std::string sh_in;                    // render from these coefficients instead of an input
    double phong = 0;                     // > 0: the normalised Phong lobe of this exponent
    double ggx   = -1;                    // >= 0: the GGX prefilter of this roughness
    bool mips    = false;                 // a MIP chain of GGX levels
    // --layout cubeuv: the chain as three.js's PMREM atlas, one 2D image
    // (texkit/algo/ibl/cube_uv.h), its top face face_size.
    bool cube_uv = false;
    int min_size = 1; // --mips: the smallest level (its shorter side)
    // --mips: which roughness each level holds (texkit/algo/ibl/roughness.h).
    RoughnessMapping roughness_mapping = RoughnessMapping::linear;
    // GGX (--ggx, --mips) unless method is exact, and irradiance with
    // method tree: within this relative bound of the texel-by-texel
    // integral (LobeTree).
    double tolerance = 1e-2;
    std::string shade;    // a normal image (or "sphere") to shade
    int shade_size = 256; // the sphere's size
    double kd = 1, ks = 1;
    double rotate            = 0;                    // the input turned about +Y, degrees
    double exposure          = 0;                    // and scaled by 2^exposure
    FaceNames in_face_names  = FaceNames::automatic; // six-file input and output names
    FaceNames out_face_names = FaceNames::signed_axes;
    Vec3 view { 0, 0, 1 };  // towards the viewer, for --shade
    std::string view_image; // or per pixel, from an image the normals' size
    Progress progress;      // the whole run: reading, convolving, writing
    // --mips to a GPU cube map: the SH (of sh_out's projection) also as
    // cmgen's "sh" key/value, as Filament's loader reads it.
    bool filament_sh_key = false;
};
struct IrradianceReport {
    Layout input_layout = Layout::automatic;
    int texels          = 0;
    double sh_window    = 0; // the cutoff --sh-window auto chose
    ShCoefficients sh;       // the coefficients projected (windowed), if any
};
// `shared`: an environment already read (and turned and exposed) instead
// of reading `input` (which then only names it).
IrradianceReport diffuse_convolve(const std::string& input, const std::string& output,
                                  const IrradianceJob& job,
                                  const Environment* shared = nullptr);

// Whose files --bundle writes: gltf, KTX2 cube maps in the GPU's frame and
// a glTF EXT_lights_image_based light (Vulkan, OpenGL, Babylon.js, glTF
// viewers); threejs, three.js's PMREM atlas and its LightProbe; filament,
// what cmgen --format=ktx --deploy writes.
enum class BundleFor { gltf, threejs, filament };
inline constexpr Named<BundleFor> bundle_for_names[] = {
    { "gltf", BundleFor::gltf },
    { "threejs", BundleFor::threejs },
    { "filament", BundleFor::filament },
};

// Which of --bundle's settings the user gave (bundle_defaults fills the
// others).
struct BundleGiven {
    bool size = false, min_size = false, roughness_mapping = false, sh_window = false;
};
// `job` with --bundle's defaults where `given` says the user gave none:
// cmgen --deploy's sizes (256^2 faces, levels down to 16^2) and, for
// Filament, its roughness levels and cmgen's own ringing window.
IrradianceJob bundle_defaults(IrradianceJob job, BundleFor consumer, const BundleGiven& given);

// --bundle: a real-time renderer's whole set from one environment, into
// the folder `dir` (made if missing): skybox.ktx2 (the environment as a
// cube, faces job.face_size), specular.ktx2 (the GGX chain, --mips with
// job's mapping, down to job.min_size), irradiance.ktx2 (E/pi, exact, 32^2
// faces; the chains and the irradiance are ibl's make_lighting_set, from
// one tree), dfg.ktx2 (the DFG table of `dfg`, 128^2), and the nine
// coefficients as sh.txt (texkit's), sh_filament.txt and sh_threejs.json;
// and ibl.gltf, a glTF EXT_lights_image_based light: the chain at the
// spec's even roughnesses (linear; made again if job's mapping is another)
// as RGBD PNGs specular_<level>_<face>.png, and the coefficients (unless
// !gltf). All of them or none. For BundleFor::threejs instead: pmrem.ktx2
// (--layout cubeuv, rgba16f, its top face job.face_size) and
// sh_threejs.json; for BundleFor::filament, cmgen --format=ktx --deploy's
// names for the folder's base name N: N_skybox.ktx and N_ibl.ktx (KTX 1,
// r11g11b10f unless --gpu-format, the chain with the SH in its "sh" key)
// and sh.txt (the filament form).
void write_bundle(const std::string& input, const std::string& dir, const IrradianceJob& job,
                  DfgModel dfg, bool gltf = true, BundleFor consumer = BundleFor::gltf);

// --dfg: the split-sum's DFG table (texkit/algo/ibl/dfg.h), size x size, to
// EXR (R, G; float unless --data-format), PNG (16-bit RGB, B = 0: PNG has
// no two-channel colour), KTX2/DDS (rg16f unless --gpu-format) or any
// other image file.
void write_dfg_table(const std::string& output, DfgModel model, int size, WriteOptions write,
                     const Limits& limits);

} // namespace texkit::env
