// texrender's whole run: read the textures and the environment, render,
// compare, write.
#include <algorithm>
#include <cmath>
#include <memory>

#include "texkit/algo/ibl/lighting.h"
#include "texkit/app/env_files.h"
#include "texkit/app/texfilter_run.h"
#include "texkit/app/texrender_run.h"
#include "texkit/core/error.h"
#include "texkit/core/limits.h"
#include "texkit/core/math.h"

namespace texkit::scene {

CameraSpec default_camera(ObjectKind object, bool orthographic)
{
    CameraSpec c;
    Object obj(object);
    if (orthographic) {
        c.orthographic = true;
        c.half_size    = object == ObjectKind::plane ? 1 : obj.bounding_radius();
        return c;
    }
    if (object == ObjectKind::plane) {
        // texfilter's --scene plane default: height 0.1, tilt 20, fov 60.
        double tilt = 20 * pi / 180;
        c.eye       = { 0, 0.1, 0 };
        c.target    = { 0, 0.1 - std::sin(tilt), -std::cos(tilt) };
        c.fov       = 60;
        return c;
    }
    c.fov       = 35;
    double dist = 1.1 * obj.bounding_radius() / std::sin(c.fov * pi / 360);
    c.eye       = dist * normalize(V3 { 0, 0.35, 1 });
    c.target    = { 0, 0, 0 };
    return c;
}

namespace {

tf::Texture read_texture(const std::string& path, const ReadOptions& opts, bool data,
                         Wrap2D wrap, const std::vector<tf::FilterKind>& filters)
{
    ReadOptions r = opts;
    r.data        = data;
    return tf::make_texture(path, tf::read_texture_levels(path, r, filters), r, wrap, filters);
}

std::unique_ptr<env::Environment> read_env(const std::string& path, const TexRenderJob& job,
                                           const ReadOptions& ro)
{
    env::Convention conv = job.convention;
    auto e               = std::make_unique<env::Environment>(
        env::read_environment(path, job.env_layout, conv, env::Projection::equirect, ro,
                                            nullptr, true, env::FaceNames::automatic, "env-layout"));
    e->rotate_about_up(job.rotate);
    e->expose(job.exposure);
    return e;
}

} // namespace

void check(const TexRenderJob& job)
{
    if (!job.bump.empty() && !job.normal_map.empty())
        throw usage_error("give --bump or --normal-map, not both");
    if (!job.displace.empty() && job.object == ObjectKind::plane)
        throw usage_error("--displace needs a closed object: the plane is infinite (use --bump "
                          "on it)");
    if ((!job.diffuse_map.empty() || !job.specular_map.empty()) && job.env.empty())
        throw usage_error("--diffuse-map and --specular-map light with --env's environment; "
                          "give --env too");
    if (job.roughness > 0 && !job.specular_map.empty())
        throw usage_error("--roughness makes the specular map; give it or --specular-map, not "
                          "both");
    if ((job.rotate != 0 || job.exposure != 0 || job.roughness > 0) && job.env.empty())
        throw usage_error("--rotate, --exposure and --roughness act on --env's environment");
    if (!job.reference.empty())
        parse_named(tf::filter_kind_names, job.reference, "--reference");
    if (job.object == ObjectKind::plane && job.camera_given && !job.camera.orthographic
        && !(std::fabs(job.camera.eye.y) > 1e-9))
        throw usage_error("--camera: the eye is in the plane (y = 0) and sees it edge-on; "
                          "raise it");
    if (job.object == ObjectKind::plane && job.camera.orthographic)
        throw usage_error("--camera orthographic looks along -Z, edge-on to the plane; give "
                          "the plane a perspective camera");
    // The result and the reference, RGBA floats; the comparison sheet three
    // times as wide.
    const Limits& lim          = job.read.limits;
    const uint64_t image_bytes = uint64_t(job.width) * uint64_t(job.height) * 4 * sizeof(float);
    const uint64_t budget =
        image_bytes * (job.reference.empty() ? 1 : (job.compare_file.empty() ? 2 : 5));
    if (job.width > lim.max_dimension || job.height > lim.max_dimension
        || budget > lim.max_memory)
        throw usage_error("a " + std::to_string(job.width) + "x" + std::to_string(job.height)
                          + " render is over the limits (--max-memory, 65536 per axis); "
                            "choose a smaller --size or raise --max-memory");
}

TexRenderReport texrender(const std::string& albedo, const std::string& output,
                          const TexRenderJob& job)
{
    check(job);
    const bool have_reference = !job.reference.empty();
    const tf::FilterKind ref_filter =
        have_reference ? parse_named(tf::filter_kind_names, job.reference, "--reference")
                       : tf::FilterKind::exact;

    std::vector<tf::FilterKind> filters { job.render.filter };
    if (have_reference)
        filters.push_back(ref_filter);
    ReadOptions read = job.read;
    read.progress    = part(job.progress, 0, 0.05);
    std::unique_ptr<tf::Texture> colour, bump, normals, opacity, displace;
    if (!albedo.empty())
        colour =
            std::make_unique<tf::Texture>(read_texture(albedo, read, false, job.wrap, filters));
    if (!job.bump.empty())
        bump = std::make_unique<tf::Texture>(
            read_texture(job.bump, read, true, job.wrap, filters));
    if (!job.normal_map.empty())
        normals = std::make_unique<tf::Texture>(
            read_texture(job.normal_map, read, true, job.wrap, filters));
    if (!job.opacity.empty())
        opacity = std::make_unique<tf::Texture>(
            read_texture(job.opacity, read, true, job.wrap, filters));
    if (!job.displace.empty())
        displace = std::make_unique<tf::Texture>(
            read_texture(job.displace, read, true, job.wrap, { tf::FilterKind::bilinear }));
    std::unique_ptr<env::Environment> env, diffuse_map, specular_map;
    if (!job.env.empty()) {
        env = read_env(job.env, job, read);
        if (!job.diffuse_map.empty())
            diffuse_map = read_env(job.diffuse_map, job, read);
        else if (job.kd != 0)
            diffuse_map = std::make_unique<env::Environment>(env::irradiance_latlong(*env));
        if (!job.specular_map.empty())
            specular_map = read_env(job.specular_map, job, read);
        else if (job.roughness > 0 && job.ks != 0)
            specular_map =
                std::make_unique<env::Environment>(env::ggx_latlong(*env, job.roughness));
    }

    Material m;
    m.albedo     = colour.get();
    m.uv_scale_s = job.uv_scale_s;
    m.uv_scale_t = job.uv_scale_t;
    m.bump       = bump.get();
    m.bump_scale = job.bump_scale;
    m.normal_map = normals.get();
    m.opacity    = opacity.get();
    // bump2normal's encodings: 8- and 16-bit unorm maps hold n/2 + 1/2;
    // float and snorm ones n itself.
    const DataFormat nf = normals ? normals->base().source_format : DataFormat::unknown;
    m.normals_signed    = normals && nf != DataFormat::uint8 && nf != DataFormat::uint16;
    m.solid             = job.solid;
    m.solid_scale       = job.solid_scale;
    m.solid_antialias   = !job.solid_aliased;
    m.kd                = job.kd;
    m.ks                = job.ks;
    m.exponent          = job.exponent;
    Lighting l;
    l.env          = env.get();
    l.diffuse_map  = diffuse_map.get();
    l.specular_map = specular_map.get();
    l.light        = job.light;
    l.light_dir    = job.light_dir;

    const double aspect = colour ? double(colour->base().height) / colour->base().width : 1;
    Displacement disp;
    if (displace) {
        // Heights bilinear in the map, on the colour texture's (s, t) grid;
        // the tessellation as fine as the map (at most 512 cells across a
        // face, fewer a face on the cube and the teapot's 32 patches).
        const tf::Texture* h = displace.get();
        const Image& hb      = h->base();
        const double su = job.uv_scale_s, st = job.uv_scale_t;
        disp.height = [h, su, st](int, double s, double t) {
            tf::Footprint f;
            f.centre = { s * su * h->base().width, (1 - t * st) * h->base().height };
            float v[max_channels];
            h->bilinear(f, v);
            return double(v[0]);
        };
        disp.scale      = job.bump_scale;
        const int cap   = job.object == ObjectKind::cube     ? 256
                          : job.object == ObjectKind::teapot ? 128
                                                             : 512;
        disp.resolution = std::clamp(std::max(hb.width, hb.height), 64, cap);
    }
    Object object(job.object, aspect, disp);
    CameraSpec cam = job.camera_given ? job.camera : default_camera(job.object, false);
    View view(cam, job.width, job.height);

    TexRenderReport report;
    report.width  = job.width;
    report.height = job.height;
    SceneOptions so;
    so.filter               = job.render;
    so.samples              = job.samples;
    const double result_end = have_reference ? 0.3 : 0.95;
    so.progress             = part(job.progress, 0.05, result_end);
    Image result = render_scene(object, view, m, l, job.width, job.height, so, &report.result);
    OutputGroup outputs; // --compare and -o: both or neither
    if (have_reference) {
        so.filter.filter = ref_filter;
        so.progress      = part(job.progress, result_end, 0.95);
        Image ref =
            render_scene(object, view, m, l, job.width, job.height, so, &report.reference);
        report.have_reference = true;
        report.diff           = tf::difference(result, ref);
        if (!job.compare_file.empty())
            write_image(job.compare_file, tf::comparison_sheet(result, ref), job.write);
    }
    WriteOptions wo = job.write;
    wo.progress     = part(job.progress, 0.95, 1);
    write_image(output, result, wo);
    outputs.publish();
    return report;
}

} // namespace texkit::scene
