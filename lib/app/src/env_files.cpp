#include "texkit/app/env_files.h"

#include <algorithm>
#include <memory>

#include <unistd.h>

#include "texkit/core/error.h"
#include "texkit/io/gpu.h"

namespace texkit::env {

namespace {

bool has_face_pattern(const std::string& name)
{
    return name != "-" && name.find('%') != std::string::npos;
}

bool exists(const std::string& path)
{
    return access(path.c_str(), F_OK) == 0;
}

} // namespace

std::string face_file(const std::string& pattern, int f, FaceNames names)
{
    static const char* const others[3][6] = {
        { "px", "nx", "py", "ny", "pz", "nz" },
        { "posx", "negx", "posy", "negy", "posz", "negz" },
        { "right", "left", "top", "bottom", "front", "back" },
    };
    const char* name = names == FaceNames::short_axes  ? others[0][f]
                       : names == FaceNames::long_axes ? others[1][f]
                       : names == FaceNames::sides     ? others[2][f]
                                                       : face_names[f]; // +X -X ...
    std::string s    = pattern;
    return s.replace(s.find('%'), 1, name);
}

Environment read_environment(const std::string& input, Layout forced, Convention& conv,
                             Projection proj, const ReadOptions& read, Layout* detected,
                             bool conv_from_file, FaceNames names,
                             const std::string& layout_option)
{
    std::vector<Image> images;
    Layout layout;
    if (has_face_pattern(input)) {
        if (forced != Layout::automatic && forced != Layout::faces)
            throw usage_error("'" + input + "' names six face files ('%'), but "
                              + option(layout_option) + " is " + name_of(layout_names, forced));
        if (names == FaceNames::automatic) { // the first naming whose six files exist
            names = FaceNames::signed_axes;
            for (FaceNames n : { FaceNames::signed_axes, FaceNames::short_axes,
                                 FaceNames::long_axes, FaceNames::sides }) {
                bool all = true;
                for (int f = 0; f < 6 && all; ++f)
                    all = exists(face_file(input, f, n));
                if (all) {
                    names = n;
                    break;
                }
            }
        }
        for (int f = 0; f < 6; ++f) {
            std::string name = face_file(input, f, names);
            images.push_back(read_image(name, read));
            const Image& a = images.back();
            std::string p  = layout_size_problem(Layout::faces, a.width, a.height);
            if (!p.empty())
                throw Error(name, "image is " + std::to_string(a.width) + "x"
                                      + std::to_string(a.height) + ", but " + p);
            if (f > 0 && (a.width != images[0].width || a.channels != images[0].channels))
                throw Error(name, "face is " + std::to_string(a.width) + "x"
                                      + std::to_string(a.height) + " with "
                                      + std::to_string(a.channels) + " channels, but "
                                      + face_file(input, 0, names) + " is "
                                      + std::to_string(images[0].width) + "x"
                                      + std::to_string(images[0].height) + " with "
                                      + std::to_string(images[0].channels));
        }
        layout = Layout::faces;
    } else {
        if (forced == Layout::faces)
            throw usage_error(option(layout_option)
                              + " faces needs a name with '%' for +X, -X, ... ");
        images.push_back(read_image(input, read));
        layout = detect_layout(images[0], forced, input, layout_option);
    }
    if (detected)
        *detected = layout;
    const auto& attrs = images[0].source_attributes;
    auto recorded     = attrs.find("texkit:convention");
    if (conv_from_file && is_cube(layout) && recorded != attrs.end()) {
        try {
            conv = parse_named(convention_names, recorded->second, "convention");
        } catch (const Error&) {
            throw Error(input, "its texkit:convention '" + printable(recorded->second)
                                   + "' is not openexr, gl or threejs; give --convention");
        }
        // texkit wrote gl faces x-mirrored before it said which frame
        // (texkit:frame): those are what threejs names now.
        if (conv == Convention::gl && !attrs.count("texkit:frame"))
            conv = Convention::threejs;
    }
    return Environment(std::move(images), layout, conv, proj, input);
}

static int envmap_tag(Layout layout, Convention conv, Projection proj)
{
    if (layout == Layout::latlong && proj == Projection::equirect)
        return 0; // Imf::ENVMAP_LATLONG
    if (layout == Layout::vstrip && conv == Convention::openexr)
        return 1; // Imf::ENVMAP_CUBE
    return -1;
}

void tag_envmap(Image& img, Layout layout, Convention conv, Projection proj,
                const std::string& format)
{
    img.metadata.ints.erase("envmap");
    img.metadata.strings.erase("texkit:convention");
    img.metadata.strings.erase("texkit:frame");
    if (is_cube(layout)) {
        img.metadata.strings["texkit:convention"] = name_of(convention_names, conv);
        img.metadata.strings["texkit:frame"]      = frame_statement(conv);
    }
    int tag = envmap_tag(layout, conv, proj);
    if (format == "openexr" && tag >= 0)
        img.metadata.ints["envmap"] = tag;
}

Convention output_convention(const std::string& output, Layout layout,
                             const WriteOptions& write, Convention conv)
{
    // A GPU cube map's faces are in the GPU's table: gl (sampled with world
    // directions), or three.js's mirror of it when asked.
    if (layout != Layout::latlong && layout != Layout::faces
        && is_gpu_container(output, write.format))
        return conv == Convention::threejs ? conv : Convention::gl;
    return conv;
}

void write_environment(const std::string& output, std::vector<Image> images, Layout layout,
                       Convention conv, Projection proj, const WriteOptions& write,
                       FaceNames names)
{
    const std::string format = output_format_name(output, write.format);
    if (is_cube(layout) && layout != Layout::faces && is_gpu_container(output, write.format)) {
        if (conv == Convention::openexr || images.size() != 6)
            throw Error(output, "internal: a GPU cube map needs six faces in the GPU's table");
        tag_envmap(images[0], layout, conv, proj, format); // its KTX2 keys
        write_gpu_texture(output, { std::move(images) }, write);
        return;
    }
    if (layout == Layout::faces) {
        if (!has_face_pattern(output))
            throw usage_error("--layout faces needs an output name with '%' for +X, -X, ...");
        // The six faces appear together or not at all.
        OutputGroup faces;
        for (int f = 0; f < 6; ++f) {
            Image& face = images[std::size_t(f)];
            tag_envmap(face, layout, conv, proj, format);
            write_image(face_file(output, f, names), face, write);
        }
        faces.publish();
        return;
    }
    Image out = layout == Layout::latlong || is_probe(layout)
                    ? std::move(images.at(0))
                    : cube_image(images, layout, conv);
    tag_envmap(out, layout, conv, proj, format);
    write_image(output, out, write);
}

void check_output_budget(uint64_t texels, int channels, const Limits& limits)
{
    // The rendered images, plus a copy for the layout or the encoding.
    uint64_t bytes = 2 * texels * uint64_t(std::max(1, channels)) * 4;
    // A usage error (exit 2): the fix is a smaller size or a larger budget.
    if (bytes > limits.max_memory)
        throw usage_error("the output (" + std::to_string(texels) + " texels of "
                          + std::to_string(channels) + " channels) needs "
                          + byte_size_text(bytes) + ", over the memory budget of "
                          + byte_size_text(limits.max_memory)
                          + "; choose a smaller size or raise --max-memory");
}

Layout output_layout(const std::string& output, Layout requested)
{
    Layout l = requested;
    if (has_face_pattern(output)) {
        if (l != Layout::faces && l != Layout::vstrip)
            throw usage_error("'" + output
                              + "' names six face files ('%'), but the output "
                                "layout is "
                              + name_of(layout_names, l));
        l = Layout::faces; // vstrip is only the default
    }
    if (l == Layout::faces && !has_face_pattern(output))
        throw usage_error("--layout faces needs an output name with '%' for +X, -X, ...");
    if (l == Layout::automatic)
        throw usage_error(std::string("cannot write the layout ") + name_of(layout_names, l));
    return l;
}

namespace {

// "input layout vstrip, 1024x512 output, 2x2 samples per texel"
std::string describe(const EnvReport& r)
{
    return std::string("input layout ") + name_of(layout_names, r.input_layout) + ", "
           + std::to_string(r.out_width) + "x" + std::to_string(r.out_height) + " output, "
           + std::to_string(r.samples) + "x" + std::to_string(r.samples) + " samples per texel";
}

} // namespace

EnvReport convert_environment(const std::string& input, const std::string& output,
                              const EnvJob& asked, const Environment* shared)
{
    EnvReport rep;
    Layout out_layout  = output_layout(output, asked.out_layout);
    EnvJob job         = asked; // the convention may come from the input
    job.read.progress  = part(job.progress, 0, 0.15);
    job.write.progress = part(job.progress, 0.85, 1);
    std::unique_ptr<Environment> env_read;
    if (!shared) {
        env_read = std::make_unique<Environment>(
            read_environment(input, job.in_layout, job.convention, job.in_projection, job.read,
                             &rep.input_layout, !job.convention_given, job.in_face_names));
        env_read->rotate_about_up(job.rotate);
        env_read->expose(job.exposure);
    } else {
        rep.input_layout = shared->layout();
    }
    const Environment& env = shared ? *shared : *env_read;
    // Default sizes keep the texel density: a lat-long 4 faces wide.
    int face = 0;
    if (is_cube(rep.input_layout))
        face = env.face_size();
    else
        face = std::max(1, env.width() / 4);
    std::vector<Image> images;
    Convention out_conv = job.convention;
    if (out_layout == Layout::latlong) {
        int w = job.width > 0 ? job.width : 4 * face;
        if (w < 2)
            throw usage_error("--width must be at least 2");
        int h = w / 2;
        check_output_budget(uint64_t(w) * h, env.channels(), job.read.limits);
        rep.samples = job.samples > 0 ? job.samples : latlong_samples(env, job.convention, w);
        images.push_back(render_latlong(env, job.convention, job.out_projection, w, h,
                                        rep.samples, part(job.progress, 0.15, 0.85),
                                        job.filter));
        rep.out_width  = w;
        rep.out_height = h;
    } else if (is_probe(out_layout)) {
        // A probe of the input's density: twice a face across by default.
        int n = job.face_size > 0 ? job.face_size : 2 * face;
        check_output_budget(uint64_t(n) * n, env.channels(), job.read.limits);
        rep.samples = job.samples > 0 ? job.samples : probe_samples(env, out_layout, n);
        images.push_back(render_probe(env, job.convention, out_layout, n, rep.samples,
                                      part(job.progress, 0.15, 0.85), job.filter));
        rep.out_width = rep.out_height = n;
    } else {
        int n = job.face_size > 0 ? job.face_size : face;
        check_output_budget(6 * uint64_t(n) * n, env.channels(), job.read.limits);
        out_conv    = output_convention(output, out_layout, job.write, job.convention);
        rep.samples = job.samples > 0 ? job.samples : cube_samples(env, out_conv, n);
        images      = render_cube(env, out_conv, n, rep.samples, part(job.progress, 0.15, 0.85),
                                  job.filter);
        CubeLayout cl  = cube_layout(out_layout, job.convention);
        rep.out_width  = n * (out_layout == Layout::faces ? 1 : cl.cols);
        rep.out_height = n * (out_layout == Layout::faces ? 1 : cl.rows);
    }
    note(job.write.notes, describe(rep)); // before the "wrote" lines
    write_environment(output, std::move(images), out_layout, out_conv, job.out_projection,
                      job.write, job.out_face_names);
    return rep;
}

} // namespace texkit::env
