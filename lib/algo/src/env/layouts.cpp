// Cube frames and their face tables, layouts and their detection
// (envmap.h).
#include <algorithm>
#include <cstdio>
#include <cstring>
#include <limits>
#include <type_traits>

#include "texkit/algo/env/envmap.h"
#include "texkit/core/error.h"
#include "texkit/core/finite.h"
#include "texkit/core/limits.h"
#include "texkit/core/math.h"
#include "texkit/core/parallel.h"

namespace texkit::env {

const char* const face_names[6] = { "+X", "-X", "+Y", "-Y", "+Z", "-Z" };

namespace {

constexpr Vec3 px { 1, 0, 0 }, nx { -1, 0, 0 }, py { 0, 1, 0 }, ny { 0, -1, 0 }, pz { 0, 0, 1 },
    nz { 0, 0, -1 };

int axis_index(Vec3 a)
{
    if (a.x != 0)
        return a.x > 0 ? 0 : 1;
    if (a.y != 0)
        return a.y > 0 ? 2 : 3;
    return a.z > 0 ? 4 : 5;
}

CubeFrame make_frame(const FaceFrame (&faces)[6], Vec3 front, Vec3 right, Vec3 up,
                     bool centres_on_edges)
{
    CubeFrame cf;
    for (int f = 0; f < 6; ++f) {
        cf.face[f]                                   = faces[f];
        cf.face_of_axis[axis_index(faces[f].centre)] = f;
    }
    cf.front            = front;
    cf.right            = right;
    cf.up               = up;
    cf.centres_on_edges = centres_on_edges;
    return cf;
}

// OpenEXR's faces (CubeMap::direction and pixelPosition of ImfEnvmap.cpp,
// read as centre, image-right, image-down); the unit tests compare them.
const FaceFrame openexr_faces[6] = {
    { px, pz, ny }, { nx, nz, ny }, { py, px, nz },
    { ny, px, pz }, { pz, nx, ny }, { nz, px, ny },
};
// The OpenGL cube-map table (major axis, sc, tc; the GL and Vulkan specs'
// "cube map face selection"): s grows along sc, t along tc.
const FaceFrame gl_faces[6] = {
    { px, nz, ny }, { nx, pz, ny }, { py, px, pz },
    { ny, px, nz }, { pz, px, ny }, { nz, nx, ny },
};
// The same with x = -texkit's x (three.js's flipEnvMap).
const FaceFrame threejs_faces[6] = {
    { nx, nz, ny }, { px, pz, ny }, { py, nx, pz },
    { ny, nx, nz }, { pz, nx, ny }, { nz, px, ny },
};

const CubeFrame openexr_frame = make_frame(openexr_faces, nz, px, py, true);
const CubeFrame threejs_frame = make_frame(threejs_faces, pz, nx, py, false);
CubeFrame mirrored(CubeFrame cf)
{
    cf.mirrored = true;
    return cf;
}
const CubeFrame gl_frame = mirrored(make_frame(gl_faces, pz, nx, py, false));

} // namespace

bool is_cube(Layout l)
{
    return l == Layout::vstrip || l == Layout::hstrip || l == Layout::grid3x2
           || l == Layout::hcross || l == Layout::vcross || l == Layout::faces;
}

bool is_probe(Layout l)
{
    return l == Layout::angular || l == Layout::mirrorball;
}

const CubeFrame& cube_frame(Convention c)
{
    return c == Convention::gl        ? gl_frame
           : c == Convention::threejs ? threejs_frame
                                      : openexr_frame;
}

const char* frame_statement(Convention c)
{
    switch (c) {
    case Convention::gl:
        return "texture(cube, d) is the radiance from d, right-handed +Y up (OpenEXR, glTF)";
    case Convention::threejs:
        return "texture(cube, d) is the radiance from (-x, y, z), right-handed +Y up: "
               "three.js's flipEnvMap lookup";
    default: return "OpenEXR's cube faces (ImfEnvmap.h)";
    }
}

double face_solid_angle(double a0, double b0, double a1, double b1)
{
    // The solid angle of [0,a] x [0,b] on the plane at distance 1 is
    // atan(ab / sqrt(a^2 + b^2 + 1)); rectangles by inclusion-exclusion.
    auto F = [](double a, double b) { return std::atan2(a * b, std::sqrt(a * a + b * b + 1)); };
    return F(a1, b1) - F(a0, b1) - F(a1, b0) + F(a0, b0);
}

double latlong_texel_solid_angle(Projection p, const TexelGrid& gu, const TexelGrid& gv, int y)
{
    double du = 1.0 / gu.span;
    double v0 = std::max(0.0, (y - 0.5 + gv.offset) / gv.span);
    double v1 = std::min(1.0, (y + 0.5 + gv.offset) / gv.span);
    if (p == Projection::cylindrical)
        return 2 * pi * du * 2 * (v1 - v0);
    return 2 * pi * du * (std::sin(pi * (0.5 - v0)) - std::sin(pi * (0.5 - v1)));
}

Vec3 probe_direction(const CubeFrame& cf, Layout probe, float a, float b)
{
    Vec3 back = -1.0f * cf.front;
    float r2  = a * a + b * b;
    if (probe == Layout::mirrorball) {
        // Normal n = a R + b U + c B; the view ray along `front` reflects
        // to front - 2 (front . n) n = front + 2 c n.
        float c = std::sqrt(std::max(0.0f, 1 - r2));
        Vec3 n  = a * cf.right + b * cf.up + c * back;
        return cf.front + (2 * c) * n;
    }
    float r = std::sqrt(r2);
    if (r == 0)
        return back;
    float theta = float(pi) * std::min(r, 1.0f);
    float k     = std::sin(theta) / r;
    return std::cos(theta) * back + (k * a) * cf.right + (k * b) * cf.up;
}

void direction_to_probe(const CubeFrame& cf, Layout probe, Vec3 d, float& a, float& b)
{
    d = normalize(d);
    if (probe == Layout::mirrorball) {
        // The normal halfway between the reversed view ray and d.
        Vec3 n = d - cf.front;
        if (dot(n, n) < 1e-12f) { // straight ahead: the rim, any point
            a = 1;
            b = 0;
            return;
        }
        n = normalize(n);
        a = dot(n, cf.right);
        b = dot(n, cf.up);
        return;
    }
    float cb    = std::max(-1.0f, std::min(1.0f, -dot(d, cf.front)));
    float theta = std::acos(cb);
    float x = dot(d, cf.right), y = dot(d, cf.up);
    float l = std::sqrt(x * x + y * y);
    if (l < 1e-12f) {
        a = theta > 1.5f ? 1.0f : 0.0f;
        b = 0;
        return;
    }
    float r = theta / float(pi);
    a       = r * x / l;
    b       = r * y / l;
}

CubeLayout cube_layout(Layout l, Convention c)
{
    CubeLayout cl;
    for (int f = 0; f < 6; ++f) {
        cl.col[f]    = 0;
        cl.row[f]    = f;
        cl.rot180[f] = false;
    }
    auto place = [&](int f, int col, int row, bool rot = false) {
        cl.col[f]    = col;
        cl.row[f]    = row;
        cl.rot180[f] = rot;
    };
    const CubeFrame& cf = cube_frame(c);
    auto role           = [&](Vec3 v) { return cf.face_of_axis[axis_index(v)]; };
    int front = role(cf.front), back = role(-1.0f * cf.front);
    const Vec3 cross_right = cf.mirrored ? -1.0f * cf.right : cf.right;
    int right = role(cross_right), left = role(-1.0f * cross_right);
    int up = role(cf.up), down = role(-1.0f * cf.up);
    switch (l) {
    case Layout::hstrip:
        cl.cols = 6;
        cl.rows = 1;
        for (int f = 0; f < 6; ++f)
            place(f, f, 0);
        break;
    case Layout::grid3x2:
        cl.cols = 3;
        cl.rows = 2;
        for (int f = 0; f < 6; ++f)
            place(f, f % 3, f / 3);
        break;
    case Layout::hcross:
    case Layout::vcross:
        // The front and its four neighbours; the back continues the row
        // (hcross) or hangs below the down face, upside down (vcross).
        cl.cols = l == Layout::hcross ? 4 : 3;
        cl.rows = l == Layout::hcross ? 3 : 4;
        place(up, 1, 0);
        place(left, 0, 1);
        place(front, 1, 1);
        place(right, 2, 1);
        place(down, 1, 2);
        if (l == Layout::hcross)
            place(back, 3, 1);
        else
            place(back, 1, 3, true);
        break;
    default: // vstrip, faces
        cl.cols = 1;
        cl.rows = 6;
        break;
    }
    return cl;
}

// ---- Detection ---------------------------------------------------------------

std::string layout_size_problem(Layout l, int w, int h)
{
    auto sz = [](long a, long b) { return std::to_string(a) + "x" + std::to_string(b); };
    if (l == Layout::latlong) {
        if (w == 2 * h)
            return "";
        return "a lat-long map is twice as wide as high (" + sz(2L * h, h) + " or "
               + sz(w, w / 2) + ")";
    }
    if (is_probe(l)) {
        if (w == h)
            return "";
        return "a probe image is square (" + sz(h, h) + ")";
    }
    if (l == Layout::faces) {
        if (w == h)
            return "";
        return "each face is square (" + sz(h, h) + ")";
    }
    CubeLayout cl = cube_layout(l, Convention::openexr);
    if (w % cl.cols == 0 && long(w / cl.cols) * cl.rows == h)
        return "";
    long n = std::max(1, h / cl.rows);
    return std::string("a ") + name_of(layout_names, l) + " cube map is "
           + std::to_string(cl.cols) + "x" + std::to_string(cl.rows) + " square faces ("
           + sz(n * cl.cols, n * cl.rows) + ")";
}

Layout detect_layout(const Image& header, Layout forced, const std::string& file,
                     const std::string& layout_option)
{
    const int w = header.width, h = header.height;
    if (forced != Layout::automatic) {
        std::string p = layout_size_problem(forced, w, h);
        if (!p.empty())
            throw Error(file, "image is " + std::to_string(w) + "x" + std::to_string(h)
                                  + ", but " + p);
        return forced;
    }
    // three.js's atlas (diffuse-convolve --layout cubeuv) is 3:4 like a
    // vertical cross, but holds a roughness chain in three.js's layout.
    auto frame = header.source_attributes.find("texkit:frame");
    if (frame != header.source_attributes.end()
        && frame->second.rfind("three.js cubeUV", 0) == 0)
        throw Error(file, "is three.js's prefiltered atlas (diffuse-convolve --layout cubeuv), "
                          "not an environment map; give the environment it was made from");
    auto env = header.metadata.ints.find("envmap");
    if (env != header.metadata.ints.end()) {
        Layout l      = env->second == 0 ? Layout::latlong : Layout::vstrip;
        std::string p = layout_size_problem(l, w, h);
        if (!p.empty())
            throw Error(file, "the envmap attribute says "
                                  + std::string(name_of(layout_names, l)) + " but the image is "
                                  + std::to_string(w) + "x" + std::to_string(h) + ": " + p
                                  + "; use " + option(layout_option) + " to say what it is");
        return l;
    }
    for (Layout l : { Layout::latlong, Layout::vstrip, Layout::hstrip, Layout::grid3x2,
                      Layout::hcross, Layout::vcross })
        if (layout_size_problem(l, w, h).empty())
            return l;
    if (w == h)
        throw Error(file, "a square image could be an angular map or a mirror ball; "
                          "say which with "
                              + option(layout_option) + " angular or " + option(layout_option)
                              + " mirrorball");
    std::string sizes;
    for (Layout l : { Layout::latlong, Layout::vstrip, Layout::hstrip, Layout::grid3x2,
                      Layout::hcross, Layout::vcross })
        sizes += "; " + layout_size_problem(l, w, h);
    throw Error(file, "image is " + std::to_string(w) + "x" + std::to_string(h)
                          + ", which fits no environment layout" + sizes);
}

} // namespace texkit::env
