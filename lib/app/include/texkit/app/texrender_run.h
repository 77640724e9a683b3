// texrender's run: the textures and the environment read, the object
// rendered (and again with a reference filter), the result written.
#pragma once

#include <string>

#include "texkit/algo/render/texrender.h"
#include "texkit/io/io.h"

namespace texkit::scene {

struct TexRenderJob {
    ReadOptions read;
    WriteOptions write;
    int width = 512, height = 512;
    ObjectKind object = ObjectKind::sphere;
    bool camera_given = false; // else the object's default view
    CameraSpec camera;
    Wrap2D wrap { Wrap::periodic, Wrap::periodic };
    tf::RenderOptions render; // filter, LOD convention, anisotropy
    int samples       = 1;
    double uv_scale_s = 1, uv_scale_t = 1;
    std::string bump;
    double bump_scale = 0.05; // --bump's and --displace's height of 1
    std::string normal_map;
    std::string opacity;
    std::string displace; // Cook's displacement: a height map
    SolidKind solid    = SolidKind::none;
    double solid_scale = 4;
    bool solid_aliased = false; // no band-limiting
    double kd = 1, ks = 0, exponent = 40;
    std::string env; // "" = none
    env::Layout env_layout     = env::Layout::automatic;
    env::Convention convention = env::Convention::openexr;
    double rotate = 0, exposure = 0;
    std::string diffuse_map, specular_map;
    double roughness = 0; // > 0: S from a GGX map of this roughness, made here
    bool light       = false;
    V3 light_dir;
    std::string reference; // filter name; "" = none
    std::string compare_file;
    Progress progress;
};

struct TexRenderReport {
    tf::RenderStats result, reference;
    bool have_reference = false;
    tf::Difference diff;
    int width = 0, height = 0;
};

// The camera texrender uses for an object when none is given: the plane
// as texfilter's --scene plane sees it (0.1 up, 20 degrees down, 60 degrees
// wide), the others from in front and a little above, filling the frame.
CameraSpec default_camera(ObjectKind object, bool orthographic);

// Every refusal the job alone can cause (options that cannot work
// together, a camera that sees the plane edge-on, a render over the
// limits): a usage Error, before any file is read or any map made.
void check(const TexRenderJob& job);

// `albedo` "" renders without a colour texture (white, or --solid). The
// job is checked first; then each file is read, the maps made, the object
// rendered (and again with the reference filter), and the outputs written.
TexRenderReport texrender(const std::string& albedo, const std::string& output,
                          const TexRenderJob& job);

} // namespace texkit::scene
