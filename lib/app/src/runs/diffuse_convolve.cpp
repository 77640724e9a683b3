#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <functional>
#include <memory>

#include <sys/stat.h>
#include <unistd.h>

#include "texkit/algo/ibl/cube_uv.h"
#include "texkit/algo/ibl/lighting.h"
#include "texkit/algo/ibl/rgbd.h"
#include "texkit/algo/mip/pyramid.h"
#include "texkit/app/diffuse.h"
#include "texkit/app/env_files.h"
#include "texkit/core/error.h"
#include "texkit/core/limits.h"
#include "texkit/core/math.h"
#include "texkit/core/parallel.h"
#include "texkit/io/gpu.h"
#include "texkit/io/outputs.h"
#include "texkit/texkit.h"

namespace texkit::env {

namespace {

// The whole file, refused past 16 MiB (read no further than that).
std::string read_text_file(const std::string& path)
{
    const std::size_t cap = 16u << 20;
    note_input_file(path);
    std::ifstream in(path == "-" ? "/dev/stdin" : path, std::ios::binary);
    if (!in)
        throw Error(path, "cannot read: " + std::string(std::strerror(errno)));
    std::string text(cap + 1, '\0');
    in.read(&text[0], std::streamsize(text.size()));
    text.resize(std::size_t(in.gcount()));
    if (text.size() > cap)
        throw Error(path, "is larger than 16 MiB; not an SH coefficient file");
    return text;
}

using Lobe = std::function<void(Vec3, double*)>;

// --mips into EXR or TIFF: the lat-long or vstrip levels, each level's
// roughness recorded, the chain completed below the last roughness level
// (--min-size, and a vstrip's 1x3 and 1x1 below 1x6): not prefiltered
// levels, the area average of the level above, so the file is complete.
void write_roughness_chain(const std::string& output, std::vector<Image> levels,
                           Layout out_layout, std::vector<float> roughness,
                           const IrradianceJob& job)
{
    const int w = levels[0].width;
    const std::vector<std::pair<int, int>> all =
        mip_sizes(w, out_layout == Layout::vstrip ? 6 * w : levels[0].height);
    for (std::size_t k = levels.size(); k < all.size(); ++k)
        levels.push_back(resample(levels.back(), all[k].first, all[k].second, Filter::box,
                                  { Wrap::clamp, Wrap::clamp }));
    // Every level's roughness (the vstrip's tail below 1x6 keeps the
    // last cube level's): in EXR, whose MIP levels share one header, as
    // one list on it; in TIFF, each level's own in its description.
    while (roughness.size() < levels.size())
        roughness.push_back(roughness.back());
    const std::string format = output_format_name(output, job.write.format);
    for (std::size_t k = 0; k < levels.size(); ++k) {
        Metadata& md = levels[k].metadata;
        md.strings.erase("texkit:roughness");
        md.strings["textureformat"] =
            out_layout == Layout::latlong ? "LatLong Environment" : "Plain Texture";
        md.strings["wrapmodes"] =
            out_layout == Layout::latlong ? "periodic,clamp" : "clamp,clamp";
        if (format == "tiff") {
            char text[48];
            std::snprintf(text, sizeof text, "texkit:roughness=%g", double(roughness[k]));
            md.strings["ImageDescription"] = text;
        }
    }
    if (format == "openexr")
        levels[0].metadata.floats["texkit:roughness"] = roughness;
    tag_envmap(levels[0], out_layout, job.convention, Projection::equirect, format);
    WriteOptions wo = job.write;
    wo.progress     = part(job.progress, 0.9, 1);
    if (wo.tile_width <= 0)
        wo.tile_width = wo.tile_height = 64;
    write_mipmap(output, levels, wo);
}

} // namespace

IrradianceReport diffuse_convolve(const std::string& input, const std::string& output,
                                  const IrradianceJob& asked, const Environment* shared)
{
    IrradianceJob job = asked; // the convention may come from the input
    IrradianceReport rep;
    OutputGroup outputs;
    Layout out_layout = output_layout(output, job.out_layout);
    if (job.sh_out == "-" && output == "-")
        throw usage_error("--sh-out - and -o - cannot both be standard output");
    if (job.order < 0 || job.order > 16)
        throw usage_error("--order must be 0 to 16");
    if (job.sh_window_auto && job.order != 2)
        throw usage_error("--sh-window auto needs --order 2 (cmgen's search is for three "
                          "bands); give a cutoff (--sh-window N) for order "
                          + std::to_string(job.order));
    if (job.sh_form != ShForm::texkit && (job.sh_out.empty() || job.order != 2))
        throw usage_error("--sh-format " + std::string(name_of(sh_form_names, job.sh_form))
                          + " is a form of --sh-out's nine coefficients (--order 2)");
    const bool phong = job.phong > 0, ggx = job.ggx >= 0;
    if (job.phong < 0 || job.phong > 1e6)
        throw usage_error("--phong takes an exponent from 0 to 1e6");
    if (ggx && (job.ggx > 1 || job.ggx < 0.03))
        throw usage_error("--ggx takes a roughness from 0.03 to 1");
    if (phong && ggx)
        throw usage_error("--phong and --ggx are two specular lobes; choose one");
    if (phong && job.method == IrradianceMethod::tree)
        throw usage_error("--method tree is for irradiance and GGX; --phong takes --method sh "
                          "or exact");
    if ((phong || ggx) && job.irradiance && job.shade.empty())
        throw usage_error("--irradiance is for the diffuse map; the specular lobes are "
                          "normalised radiance");
    if (job.mips && (phong || ggx || !job.shade.empty()))
        throw usage_error("--mips makes its own GGX roughnesses; it takes no --phong, "
                          "--ggx or --shade");
    if (!job.mips && job.min_size != 1)
        throw usage_error("--min-size is the smallest level of --mips");
    if (!job.mips && job.roughness_mapping != RoughnessMapping::linear)
        throw usage_error("--roughness-mapping sets the levels of --mips");
    if (out_layout == Layout::latlong
        && (job.roughness_mapping == RoughnessMapping::threejs
            || job.roughness_mapping == RoughnessMapping::unreal))
        throw usage_error(std::string("--roughness-mapping ")
                          + name_of(roughness_mapping_names, job.roughness_mapping)
                          + " is set by cube face sizes: use --layout vstrip (a cube map "
                            "in .ktx2/.dds)");
    if (job.cube_uv
        && (job.face_size < 16 || job.face_size > 8192
            || (job.face_size & (job.face_size - 1)) != 0))
        throw usage_error("--layout cubeuv takes a top face of a power of two from 16 to 8192: "
                          "--size 256 (three.js's PMREM of a 1024x512 lat-long), 512 ...");
    const int lod_max = job.cube_uv ? int(std::log2(job.face_size)) : 0; // its top level
    if (job.mips && out_layout != Layout::latlong && out_layout != Layout::vstrip)
        throw usage_error("--mips writes a lat-long or a vstrip MIP chain");
    const bool gpu = is_gpu_container(output, job.write.format);
    if (job.mips) {
        std::string fmt = output_format_name(output, job.write.format);
        if (job.cube_uv && fmt != "openexr" && fmt != "tiff" && fmt != "hdr" && !gpu)
            throw usage_error("--layout cubeuv writes one float image: .ktx2 (rgba16f, what "
                              "three.js's KTX2Loader reads), .exr, .hdr or .tif; '"
                              + output + "' is " + fmt);
        if (!job.cube_uv && fmt != "openexr" && fmt != "tiff" && !gpu)
            throw usage_error("--mips writes a MIP-mapped texture: .exr, .tx, .tif, .ktx2 or "
                              ".dds (or --format exr|tif|ktx2|dds); '"
                              + output + "' is " + fmt);
    }
    if (!job.sh_in.empty() && (ggx || job.mips))
        throw usage_error("--ggx and --mips need an environment image, not --sh-in");
    const int w = out_layout == Layout::latlong ? job.width : job.face_size;
    const int h = out_layout == Layout::latlong ? job.width / 2 : job.face_size;
    if (w < 1 || h < 1)
        throw usage_error("the output size must be at least 2x1 (lat-long) or 1 (faces)");

    ShCoefficients sh;
    Image proto;
    std::unique_ptr<Environment> env_read;
    const Environment* env = shared; // --bundle reads the input once
    // GGX (--ggx, --mips) from the tree of texels within job.tolerance, or
    // texel by texel with --method exact; exact irradiance and Phong texel
    // by texel (by blocks where the cosine is linear).
    const bool ggx_brute = job.method == IrradianceMethod::exact && (ggx || job.mips);
    const bool need_exact =
        ggx_brute
        || (job.method == IrradianceMethod::exact && !job.mips && (!ggx || !job.shade.empty()));
    std::unique_ptr<ExactIrradiance> exact;
    std::unique_ptr<const LobeTree> tree;
    if (!job.sh_in.empty()) {
        sh    = parse_sh(read_text_file(job.sh_in), job.sh_in);
        proto = Image(0, 0, sh.channels);
    } else {
        if (!env) {
            ReadOptions ro = job.read;
            ro.progress    = part(job.progress, 0, 0.1);
            env_read       = std::make_unique<Environment>(
                read_environment(input, job.in_layout, job.convention, Projection::equirect, ro,
                                       &rep.input_layout, !job.convention_given, job.in_face_names));
            env_read->rotate_about_up(job.rotate);
            env_read->expose(job.exposure);
            env = env_read.get();
        } else {
            rep.input_layout = env->layout();
        }
        proto      = env->proto();
        rep.texels = int(env->texels());
        note(job.read.notes, std::string("input layout ")
                                 + name_of(layout_names, rep.input_layout) + ", "
                                 + std::to_string(rep.texels) + " texels");
        if (need_exact)
            exact = std::make_unique<ExactIrradiance>(*env);
        const bool tree_irradiance =
            job.method == IrradianceMethod::tree && !job.mips && (!ggx || !job.shade.empty());
        if (((ggx || job.mips) && !ggx_brute) || tree_irradiance)
            tree = std::make_unique<const LobeTree>(*env);
        // SH for --sh-out, and for the diffuse or Phong map of --method sh
        // (not for a GGX map or chain alone).
        if (!job.sh_out.empty()
            || (job.method == IrradianceMethod::sh && !job.mips
                && (!ggx || !job.shade.empty())))
            sh = project_sh(*env, job.order);
        if (job.sh_window_auto && !sh.c.empty()) {
            rep.sh_window = auto_sh_window(sh);
            window_sh(sh, rep.sh_window);
        } else if (job.sh_window > 0 && !sh.c.empty()) {
            window_sh(sh, job.sh_window);
        }
    }
    // A KTX2/DDS cube map's faces are in the GPU's frame.
    const Convention out_conv =
        output_convention(output, out_layout, job.write, job.convention);
    const int nc = proto.channels;
    if (nc < 1 || nc > max_channels)
        throw Error(job.sh_in.empty() ? input : job.sh_in,
                    "needs 1 to " + std::to_string(max_channels) + " channels");
    if (!job.shade.empty() && job.shade == "sphere")
        check_output_budget(uint64_t(job.shade_size) * job.shade_size, nc, job.read.limits);
    else if (job.cube_uv)
        check_output_budget(uint64_t(cube_uv_width(lod_max)) * cube_uv_height(lod_max), nc,
                            job.read.limits);
    else if (job.shade.empty())
        check_output_budget(out_layout == Layout::latlong ? uint64_t(w) * h
                                                          : 6 * uint64_t(w) * w,
                            nc, job.read.limits);
    proto = lighting_proto(std::move(proto));

    // The lobes, each a function of a unit direction.
    // SH for the sh method (and --sh-in); GGX is always exact.
    const bool use_sh = job.method == IrradianceMethod::sh || !job.sh_in.empty();
    std::unique_ptr<ShMap> sh_diffuse, sh_phong_map;
    const double diffuse_scale = job.irradiance ? 1.0 : 1 / pi;
    if (use_sh && !sh.c.empty()) { // (a GGX map or chain alone has none)
        std::vector<double> kd(std::size_t(sh.order) + 1), kp(kd.size());
        for (int l = 0; l <= sh.order; ++l) {
            kd[std::size_t(l)] = sh_lambert(l) * diffuse_scale;
            kp[std::size_t(l)] = phong ? sh_phong(l, job.phong) : 0; // normalised
        }
        sh_diffuse   = std::make_unique<ShMap>(sh, kd);
        sh_phong_map = std::make_unique<ShMap>(sh, kp);
    }
    Lobe diffuse = [&](Vec3 n, double* out) {
        if (use_sh) {
            (*sh_diffuse)(n, out);
            return;
        }
        if (job.method == IrradianceMethod::tree)
            tree->irradiance(n, job.tolerance, out);
        else
            exact->irradiance(n, out);
        for (int c = 0; c < nc; ++c)
            out[c] *= diffuse_scale;
    };
    Lobe specular;
    if (phong)
        specular = [&](Vec3 r, double* out) {
            if (use_sh) {
                (*sh_phong_map)(r, out);
                return;
            }
            exact->phong(r, job.phong, out);
            for (int c = 0; c < nc; ++c)
                out[c] *= (job.phong + 1) / (2 * pi);
        };
    // GGX at a roughness, alpha = roughness^2: texel by texel or from the
    // tree.
    const GgxAt ggx_at = [&](Vec3 r, double roughness, double* out) {
        if (ggx_brute)
            exact->ggx(r, roughness * roughness, out);
        else
            tree->ggx(r, roughness * roughness, job.tolerance, out);
    };
    auto ggx_lobe = [&](double roughness) -> Lobe {
        return [&, roughness](Vec3 r, double* out) { ggx_at(r, roughness, out); };
    };
    if (ggx && !phong)
        specular = ggx_lobe(job.ggx);
    auto to_floats = [&](const Lobe& lobe) {
        return [&, lobe](Vec3 n, float* px) {
            double v[max_channels];
            lobe(n, v);
            for (int c = 0; c < nc; ++c)
                px[c] = float(v[c]);
        };
    };

    if (job.cube_uv) {
        // three.js's atlas: every tile at its own roughness, GGX as the
        // chains' levels.
        Image atlas     = render_cube_uv(*env, lod_max, ggx_at, part(job.progress, 0.1, 0.9));
        WriteOptions wo = job.write;
        if (gpu && wo.gpu_format.empty())
            wo.gpu_format = "rgba16f"; // what KTX2Loader and three.js's filtering take
        wo.progress = part(job.progress, 0.9, 1);
        write_image(output, atlas, wo);
    } else if (job.mips) {
        // Level 0 the environment itself (area-filtered), level k its GGX
        // prefilter at the roughness the consumer's mapping gives it.
        std::vector<Image> levels;
        std::vector<std::vector<Image>> gpu_levels; // [level][face]
        // Down to --min-size on the shorter side (a lat-long's height, a
        // cube's face).
        std::vector<std::pair<int, int>> sizes = mip_sizes(w, h);
        while (sizes.size() > 1
               && std::min(sizes.back().first, sizes.back().second) < job.min_size)
            sizes.pop_back();
        const int n_levels = int(sizes.size());
        GgxChainSpec chain;
        chain.layout            = out_layout;
        chain.convention        = out_conv;
        chain.level0_convention = job.convention;
        chain.sizes             = sizes;
        chain.ggx_texel_cost    = ggx_brute ? rep.texels / 2.0 : 1000;
        for (int k = 0; k < n_levels; ++k)
            chain.roughness.push_back(float(level_roughness(job.roughness_mapping, k, n_levels,
                                                            sizes[std::size_t(k)].first)));
        const std::vector<float>& roughness = chain.roughness;
        for (auto& faces :
             ggx_chain(*env, proto, chain, ggx_at, part(job.progress, 0.1, 0.9))) {
            if (gpu && out_layout != Layout::latlong) {
                gpu_levels.push_back(std::move(faces));
                continue;
            }
            levels.push_back(out_layout == Layout::latlong
                                 ? std::move(faces[0])
                                 : cube_image(faces, Layout::vstrip, job.convention));
        }
        WriteOptions wo = job.write;
        wo.progress     = part(job.progress, 0.9, 1);
        if (!gpu_levels.empty()) { // a cube map, the roughness chain as its MIP levels
            // KTX2 keeps it as a key ("0 0.293 1")
            gpu_levels[0][0].metadata.strings["texkit:roughness"] =
                roughness_text(std::vector<double>(roughness.begin(), roughness.end()));
            if (job.filament_sh_key && !sh.c.empty())
                gpu_levels[0][0].metadata.strings["ktx:sh"] = filament_sh_key(sh);
            tag_envmap(gpu_levels[0][0], Layout::vstrip, out_conv, Projection::equirect,
                       "ktx2"); // texkit:convention and texkit:frame
            write_gpu_texture(output, gpu_levels, wo);
        } else {
            write_roughness_chain(output, std::move(levels), out_layout, roughness, job);
        }
    } else if (!job.shade.empty()) {
        // I = kd D(N) + ks S(R), R the view vector reflected about N.
        Image normals =
            job.shade == "sphere" ? sphere_normals(job.shade_size) : read_image(job.shade, [&] {
                ReadOptions r = job.read;
                r.data        = true;
                r.progress    = part(job.progress, 0.1, 0.15);
                return r;
            }());
        if (normals.channels < 3)
            throw Error(job.shade, "a normal image needs 3 channels (x, y, z)");
        const bool unorm = is_integer(normals.source_format); // n * 0.5 + 0.5
        Image views;
        if (!job.view_image.empty()) {
            ReadOptions r = job.read;
            r.data        = true;
            views         = read_image(job.view_image, r);
            if (views.width != normals.width || views.height != normals.height
                || views.channels < 3)
                throw Error(job.view_image, "a view image must be "
                                                + std::to_string(normals.width) + "x"
                                                + std::to_string(normals.height)
                                                + " with 3 channels, like the normals");
        }
        const bool views_unorm = !views.empty() && is_integer(views.source_format);
        Image out              = like_for_writing(proto, normals.width, normals.height);
        parallel_for(
            0, normals.height,
            [&](int64_t y0, int64_t y1) {
                double d[max_channels], s[max_channels];
                Vec3 v = normalize(job.view);
                for (int64_t y = y0; y < y1; ++y)
                    for (int x = 0; x < normals.width; ++x) {
                        const float* p = normals.at(x, int(y));
                        Vec3 n { p[0], p[1], p[2] };
                        if (unorm)
                            n = { 2 * p[0] - 1, 2 * p[1] - 1, 2 * p[2] - 1 };
                        float* o = out.at(x, int(y));
                        if (length(n) < 0.5f) { // background
                            std::fill_n(o, nc, 0.0f);
                            continue;
                        }
                        n = normalize(n);
                        diffuse(n, d);
                        if (!views.empty()) {
                            const float* q = views.at(x, int(y));
                            Vec3 vv { q[0], q[1], q[2] };
                            if (views_unorm)
                                vv = { 2 * q[0] - 1, 2 * q[1] - 1, 2 * q[2] - 1 };
                            v = normalize(vv);
                        }
                        if (specular) {
                            Vec3 r = normalize(2 * dot(n, v) * n - v);
                            specular(r, s);
                        }
                        for (int c = 0; c < nc; ++c)
                            o[c] = float(job.kd * d[c] + (specular ? job.ks * s[c] : 0));
                    }
            },
            1, part(job.progress, 0.15, 0.9));
        WriteOptions wo = job.write;
        wo.progress     = part(job.progress, 0.9, 1);
        write_image(output, out, wo);
    } else {
        std::vector<Image> images =
            evaluate_map(proto, out_layout, out_conv, w, h, part(job.progress, 0.1, 0.9),
                         to_floats(specular ? specular : diffuse));
        WriteOptions wo = job.write;
        wo.progress     = part(job.progress, 0.9, 1);
        write_environment(output, std::move(images), out_layout, out_conv, Projection::equirect,
                          wo, job.out_face_names);
    }
    report(job.progress, 1.0);
    rep.sh = sh;
    if (!job.sh_out.empty())
        write_text(job.sh_out, format_sh(sh, job.sh_form), job.write.notes);
    outputs.publish(); // both outputs or neither
    return rep;
}

namespace {

// A glTF EXT_lights_image_based light in `at`: `chain` ([level][face],
// roughness level / (levels - 1)) as RGBD PNGs, and ibl.gltf naming them
// with the coefficients. The light's cube is the one Babylon.js samples
// (its glTF loader turns the scene left-handed, x mirrored, and looks the
// cube up with those world directions; Rhodonite looks up (-x, y, z)):
// texture(cube, (-x, y, z)) = L(x, y, z), three.js's mirror of the gl
// cube, the axes the coefficients are on. From a gl chain that is +X and
// -X swapped and every face mirrored left to right; each face is also
// flipped top to bottom (the spec's turn to glTF's texture space;
// Babylon.js uploads them with invertY): a gl face turned half round.
void write_gltf_light(const std::string& at, const std::vector<std::vector<Image>>& chain,
                      Convention chain_conv, const ShCoefficients& sh, const std::string& name,
                      const WriteOptions& write)
{
    WriteOptions wo = write;
    wo.format.clear();
    wo.compression.clear();
    wo.colorspace.clear();
    wo.gpu_format.clear();
    wo.data_format    = DataFormat::uint8;
    wo.progress       = {};
    const bool mirror = chain_conv != Convention::threejs;
    std::string images, levels;
    int index = 0;
    for (std::size_t k = 0; k < chain.size(); ++k) {
        levels += std::string(k ? ", " : "") + "[";
        for (int f = 0; f < 6; ++f) {
            const int from       = mirror && f < 2 ? 1 - f : f;
            const Image& face    = chain[k][std::size_t(from)];
            const std::size_t nc = std::size_t(face.channels);
            Image turned         = like(face, face.width, face.height);
            for (int y = 0; y < face.height; ++y) {
                const float* src = face.row(face.height - 1 - y);
                float* dst       = turned.row(y);
                for (int x = 0; x < face.width; ++x)
                    std::copy_n(src + std::size_t(mirror ? face.width - 1 - x : x) * nc, nc,
                                dst + std::size_t(x) * nc);
            }
            const std::string file = // specular_0_px.png ... (three.js's face names)
                face_file("specular_" + std::to_string(k) + "_%.png", f, FaceNames::short_axes);
            write_image(at + file, rgbd_encode(turned), wo);
            images += std::string(index ? ",\n    " : "") + "{\"uri\": \"" + file
                      + "\", \"mimeType\": \"image/png\"}";
            levels += std::string(f ? ", " : "") + std::to_string(index++);
        }
        levels += "]";
    }
    std::string coefficients = format_sh(sh, ShForm::gltf);
    coefficients.pop_back();       // its newline
    std::string quoted;            // the input's name as a JSON string
    for (char c : printable(name)) // glTF is UTF-8: bytes that are not become \xNN
        if (c == '"' || c == '\\')
            quoted += std::string("\\") + c;
        else if (static_cast<unsigned char>(c) >= 0x20)
            quoted += c;
    write_text(at + "ibl.gltf",
               std::string("{\n  \"asset\": {\"version\": \"2.0\", \"generator\": \"texkit ")
                   + version() + "\"},\n"
                   + "  \"extensionsUsed\": [\"EXT_lights_image_based\"],\n"
                   + "  \"extensions\": {\"EXT_lights_image_based\": {\"lights\": [{\n"
                   + "    \"name\": \"" + quoted + "\",\n"
                   + "    \"intensity\": 1,\n    \"rotation\": [0, 0, 0, 1],\n"
                   + "    \"irradianceCoefficients\": " + coefficients + ",\n"
                   + "    \"specularImageSize\": " + std::to_string(chain.at(0).at(0).width)
                   + ",\n    \"specularImages\": [" + levels + "]\n  }]}},\n"
                   + "  \"images\": [\n    " + images + "\n  ],\n" + "  \"scene\": 0,\n"
                   + "  \"scenes\": [{\"extensions\": {\"EXT_lights_image_based\": "
                     "{\"light\": 0}}}]\n}\n",
               write.notes);
}

} // namespace

namespace {

// The names a bundle writes: an earlier bundle's folder holds these only.
bool bundle_file(const std::string& n)
{
    static const char* fixed[] = { "skybox.ktx2",     "specular.ktx2", "irradiance.ktx2",
                                   "dfg.ktx2",        "sh.txt",        "sh_filament.txt",
                                   "sh_threejs.json", "ibl.gltf",      "pmrem.ktx2" };
    for (const char* f : fixed)
        if (n == f)
            return true;
    // cmgen's names, after the folder's: N_skybox.ktx, N_ibl.ktx.
    auto ends = [&](const std::string& tail) {
        return n.size() > tail.size()
               && n.compare(n.size() - tail.size(), tail.size(), tail) == 0;
    };
    if (ends("_skybox.ktx") || ends("_ibl.ktx"))
        return true;
    // specular_K_px.png ... (the glTF light's faces)
    std::size_t k = 9;
    if (n.rfind("specular_", 0) != 0 || n.size() < 17)
        return false;
    while (k < n.size() && std::isdigit(static_cast<unsigned char>(n[k])))
        ++k;
    const std::string rest = n.substr(k);
    return k > 9
           && (rest == "_px.png" || rest == "_nx.png" || rest == "_py.png" || rest == "_ny.png"
               || rest == "_pz.png" || rest == "_nz.png");
}

} // namespace

IrradianceJob bundle_defaults(IrradianceJob job, BundleFor consumer, const BundleGiven& given)
{
    if (!given.size)
        job.face_size = 256;
    if (!given.min_size)
        job.min_size = 16;
    if (consumer == BundleFor::filament) {
        if (!given.roughness_mapping)
            job.roughness_mapping = RoughnessMapping::filament;
        if (!given.sh_window)
            job.sh_window_auto = true;
    }
    return job;
}

void write_bundle(const std::string& input, const std::string& dir, const IrradianceJob& job,
                  DfgModel dfg, bool gltf, BundleFor consumer)
{
    const bool threejs = consumer == BundleFor::threejs;
    if (threejs && !job.write.gpu_format.empty() && job.write.gpu_format != "rgba16f"
        && job.write.gpu_format != "rgba32f")
        throw usage_error("--bundle-for threejs writes the atlas KTX2Loader reads: "
                          "--gpu-format rgba16f (default) or rgba32f, not "
                          + job.write.gpu_format);
    gltf = gltf && consumer == BundleFor::gltf;
    if (dir.empty() || dir == "-")
        throw usage_error("--bundle takes a folder");
    if (job.order != 2)
        throw usage_error("--bundle writes the nine coefficients of --order 2");
    if (gltf && (job.face_size < 1 || (job.face_size & (job.face_size - 1)) != 0))
        throw usage_error("--bundle's glTF light (EXT_lights_image_based) takes faces of a "
                          "power of two: --size 128, 256, 512 ... (or --no-gltf)");
    if (!job.write.format.empty() && job.write.format != "ktx2"
        && consumer != BundleFor::filament)
        throw usage_error("--bundle writes KTX2 cube maps and tables (skybox.ktx2 ...); "
                          "--format "
                          + job.write.format + " is not what it writes");
    // The folder is made whole under a hidden name and moved into place at
    // the end; a folder of an earlier bundle is replaced, any other refused
    // now, before any work.
    FolderOutput folder(dir, bundle_file);
    const std::string at = folder.path();
    OutputGroup outputs; // every file or none
    const auto step = [&](double a, double b) { return part(job.progress, a, b); };
    // The input, read once for the three maps (turned and exposed once).
    Convention conv = job.convention;
    ReadOptions ro  = job.read;
    ro.progress     = step(0, 0.05);
    Environment env = read_environment(input, job.in_layout, conv, Projection::equirect, ro,
                                       nullptr, !job.convention_given, job.in_face_names);
    env.rotate_about_up(job.rotate);
    env.expose(job.exposure);
    // The skybox: the environment as a cube map.
    auto skybox = [&](const std::string& path, const WriteOptions& write) {
        EnvJob sky;
        sky.read       = job.read;
        sky.write      = write;
        sky.out_layout = Layout::vstrip;
        sky.convention = conv;
        sky.face_size  = job.face_size;
        sky.progress   = step(0.05, 0.1);
        convert_environment(input, path, sky, &env);
    };
    if (consumer == BundleFor::filament) {
        // cmgen --format=ktx --deploy=DIR: DIR's base name, its files.
        std::string name = dir;
        while (name.size() > 1 && name.back() == '/')
            name.pop_back();
        name            = base_name(name);
        WriteOptions wo = job.write;
        if (wo.gpu_format.empty())
            wo.gpu_format = "r11g11b10f"; // cmgen's only KTX format
        skybox(at + name + "_skybox.ktx", wo);
        IrradianceJob spec   = job;
        spec.write           = wo;
        spec.convention      = conv;
        spec.mips            = true;
        spec.out_layout      = Layout::vstrip;
        spec.sh_out          = at + "sh.txt";
        spec.sh_form         = ShForm::filament;
        spec.filament_sh_key = true;
        spec.progress        = step(0.1, 1);
        diffuse_convolve(input, at + name + "_ibl.ktx", spec, &env);
        outputs.publish();
        folder.commit();
        return;
    }
    if (threejs) { // one atlas for envMap and background, and the LightProbe
        IrradianceJob atlas     = job;
        atlas.cube_uv           = true;
        atlas.mips              = true;
        atlas.roughness_mapping = RoughnessMapping::threejs;
        atlas.out_layout        = Layout::vstrip;
        atlas.convention        = conv;
        atlas.min_size          = 1;
        atlas.sh_out            = at + "sh_threejs.json";
        atlas.sh_form           = ShForm::threejs;
        atlas.progress          = step(0.05, 1);
        diffuse_convolve(input, at + "pmrem.ktx2", atlas, &env);
        outputs.publish();
        folder.commit();
        return;
    }
    // The set, made once from one tree, then one writer a product.
    const Convention out_conv =
        output_convention(at + "specular.ktx2", Layout::vstrip, job.write, conv);
    check_output_budget(6 * uint64_t(job.face_size) * job.face_size, env.channels(),
                        job.read.limits);
    skybox(at + "skybox.ktx2", job.write);
    LightingSpec ls;
    ls.convention = out_conv;
    ls.sizes      = mip_sizes(job.face_size, job.face_size);
    while (ls.sizes.size() > 1 && ls.sizes.back().first < job.min_size)
        ls.sizes.pop_back();
    ls.mapping        = job.roughness_mapping;
    ls.tolerance      = job.tolerance;
    ls.linear_chain   = gltf;
    ls.sh_order       = job.order;
    ls.sh_window      = job.sh_window;
    ls.sh_window_auto = job.sh_window_auto;
    LightingSet set   = make_lighting_set(env, ls, step(0.1, 0.95));
    // The chains' first face says what they are: the roughness of each
    // level (KTX2 keeps it as a key, "0 0.293 1"), the frame.
    auto tagged = [&](std::vector<std::vector<Image>> chain, const std::vector<float>& r) {
        chain[0][0].metadata.strings["texkit:roughness"] =
            roughness_text(std::vector<double>(r.begin(), r.end()));
        tag_envmap(chain[0][0], Layout::vstrip, out_conv, Projection::equirect, "ktx2");
        return chain;
    };
    WriteOptions maps = job.write;
    maps.progress     = step(0.95, 0.97);
    write_gpu_texture(at + "specular.ktx2", tagged(std::move(set.specular), set.roughness),
                      maps);
    write_environment(at + "irradiance.ktx2", std::move(set.irradiance), Layout::vstrip,
                      out_conv, Projection::equirect, maps, job.out_face_names);
    for (const auto& [name, form] : { std::pair { "sh.txt", ShForm::texkit },
                                      std::pair { "sh_filament.txt", ShForm::filament },
                                      std::pair { "sh_threejs.json", ShForm::threejs } })
        write_text(at + name, format_sh(set.sh, form), job.write.notes);
    if (gltf)
        write_gltf_light(at, set.specular_linear, out_conv, set.sh, base_name(input),
                         job.write);
    WriteOptions wo = job.write;
    wo.gpu_format.clear(); // rg16f, whatever the maps' format
    wo.progress = step(0.95, 1);
    write_dfg_table(at + "dfg.ktx2", dfg, 128, wo, job.read.limits);
    outputs.publish();
    folder.commit();
}

void write_dfg_table(const std::string& output, DfgModel model, int size, WriteOptions write,
                     const Limits& limits)
{
    if (size < 1 || size > 4096)
        throw usage_error("--dfg takes a --size from 1 to 4096");
    // The table (three float channels), checked before it is computed.
    const uint64_t bytes = uint64_t(size) * uint64_t(size) * 3 * sizeof(float);
    if (bytes > limits.max_memory)
        throw usage_error("--dfg --size " + std::to_string(size) + " needs "
                          + byte_size_text(bytes) + " for its table, over the memory budget of "
                          + byte_size_text(limits.max_memory)
                          + "; choose a smaller --size or raise --max-memory");
    const std::string format = output_format_name(output, write.format);
    const bool gpu           = is_gpu_container(output, write.format);
    if (gpu && write.gpu_format.empty())
        write.gpu_format = "rg16f";
    if (format == "png" && write.data_format == DataFormat::unknown)
        write.data_format = DataFormat::uint16;
    report(write.progress, 0.0);
    Image table = dfg_table(model, size);
    if (format == "png" || format == "jpeg" || format == "bmp" || format == "targa") {
        Image rgb(size, size, 3);
        rgb.colorspace = "data";
        for (int y = 0; y < size; ++y)
            for (int x = 0; x < size; ++x) {
                rgb.at(x, y)[0] = table.at(x, y)[0];
                rgb.at(x, y)[1] = table.at(x, y)[1];
            }
        table = std::move(rgb);
    }
    table.metadata.strings["texkit:dfg"] = name_of(dfg_model_names, model);
    write_image(output, table, write);
}

} // namespace texkit::env
