// Environment maps: direction <-> (face, s, t) for cube maps in every
// layout, direction <-> (u, v) for latitude-longitude maps, probes, and the
// area-filtered resampling between them (cube2latlong, latlong2cube,
// diffuse-convolve).
//
// texkit's world frame is OpenEXR's (ImfEnvmap.h): +Y up; a lat-long map
// has +Z at its centre, longitude +pi (-Z) at its left edge and decreasing
// to the right, so +X is at u = 0.25 and -X at u = 0.75; its top row is +Y.
// OpenEXR's cube faces are the six squares of its 1x6 strip in the order
// +X -X +Y -Y +Z -Z, each oriented as OpenEXR's CubeMap functions say.
// Unit tests check every mapping here against OpenEXR's own functions.
//
// Texel placement follows the convention too. OpenEXR puts pixel centres
// on the edges of the parameterisation: lat-long column 0 is longitude +pi
// and the last column -pi (the same meridian), row 0 is the north pole; a
// face's first and last texel centres lie on the cube's edges, shared with
// the neighbouring face. So a bilinear lookup never needs a neighbour, and
// texkit reads OpenEXR's maps (and exrenvmap's) exactly as OpenEXR does.
// The gl convention (OpenGL cube maps, OIIO, RenderMan, cmft) treats a
// texel as the area it covers: texel i of n spans [i/n, (i+1)/n], centre
// (i + 0.5)/n, and the texels tile the sphere; lookups then blend across
// face edges and the wrap column through a border copied from neighbours.
//
// Face coordinates: s runs left to right, t top to bottom, both in [0, 1].
// Lat-long coordinates: u left to right, v top to bottom, in [0, 1].
#pragma once

#include <cmath>
#include <string>
#include <type_traits>
#include <vector>

#include "texkit/core/image.h"
#include "texkit/core/math.h"
#include "texkit/core/names.h"
#include "texkit/core/parallel.h"
#include "texkit/core/progress.h"

namespace texkit::env {

using Vec3 = Vec3f; // directions and radiance samples

// Which frame and face orientation a cube map (and a probe) is in. Lat-long
// maps are the same image in every one: centre forward, +Y up.
//   openexr: OpenEXR's (right-handed, the faces of ImfEnvmap.h; crosses are
//            centred on -Z with +X to its right, like Debevec's probes).
//   gl:      the OpenGL/Vulkan/Direct3D cube-map face table (major axis,
//            sc, tc) applied to texkit's own directions: texture(cube, d)
//            returns the radiance arriving from d of texkit's frame
//            (right-handed, +Y up, as OpenEXR and glTF), what an
//            application sampling with world-space directions expects, and
//            what Filament's cmgen writes by default (its --mirror). Each
//            face, seen from inside, is a mirror image (cube maps are
//            left-handed); crosses are the mirror image of the sky.
//   threejs: the same table in the frame x-mirrored: texture(cube, d)
//            returns the radiance from (-x, y, z), which is what three.js
//            looks up (its flipEnvMap multiplies the direction by
//            diag(-1, 1, 1) for every cube texture it loads), and cmgen
//            --no-mirror; each face seen from inside is the sky as it is.
//            texkit's gl before its frame was fixed.
enum class Convention { openexr, gl, threejs };
inline constexpr Named<Convention> convention_names[] = {
    { "openexr", Convention::openexr }, { "gl", Convention::gl },
    { "threejs", Convention::threejs }, { "exr", Convention::openexr },
    { "opengl", Convention::gl },       { "vulkan", Convention::gl },
    { "filament", Convention::gl },     { "three.js", Convention::threejs },
};
// What texture(cube, d) returns in a cube of `c` (the texkit:frame key).
const char* frame_statement(Convention c);

// How an environment is laid out in an image (or six images).
enum class Layout {
    automatic,  // detected from the envmap attribute and the aspect ratio
    latlong,    // latitude-longitude (see Projection), 2:1
    vstrip,     // 1x6 faces, +X -X +Y -Y +Z -Z top to bottom (OpenEXR's)
    hstrip,     // 6x1 faces in the same order, left to right
    grid3x2,    // 3x2: +X -X +Y over -Y +Z -Z
    hcross,     // 4x3 horizontal cross
    vcross,     // 3x4 vertical cross, back face rotated 180 degrees
    faces,      // six files, '%' in the name standing for +X -X +Y -Y +Z -Z
    angular,    // Debevec's angular map: radius linear in angle
    mirrorball, // a mirror sphere seen from far away
};
inline constexpr Named<Layout> layout_names[] = {
    { "auto", Layout::automatic },  { "latlong", Layout::latlong },
    { "vstrip", Layout::vstrip },   { "hstrip", Layout::hstrip },
    { "3x2", Layout::grid3x2 },     { "hcross", Layout::hcross },
    { "vcross", Layout::vcross },   { "faces", Layout::faces },
    { "angular", Layout::angular }, { "mirrorball", Layout::mirrorball },
};
bool is_cube(Layout l);
bool is_probe(Layout l);

// Lat-long projections: equirect has rows linear in latitude; cylindrical
// is the equal-area map of Watt (1989) with rows linear in sin(latitude).
enum class Projection { equirect, cylindrical };
inline constexpr Named<Projection> projection_names[] = {
    { "equirect", Projection::equirect },
    { "cylindrical", Projection::cylindrical },
    { "equirectangular", Projection::equirect },
};

// The six face names, in OpenEXR's order: "+X", "-X", "+Y", "-Y", "+Z", "-Z".
extern const char* const face_names[6];

// ---- Cube faces -----------------------------------------------------------

// One face: its centre direction C, and the directions of increasing s
// (right, R) and increasing t (down, D) across it, all in texkit's frame.
// A point (s, t) of the face is the direction C + (2s-1) R + (2t-1) D.
struct FaceFrame {
    Vec3 centre, right, down;
};

// The faces of a convention, indexed by that convention's face labels.
struct CubeFrame {
    FaceFrame face[6];
    int face_of_axis[6]; // texkit axis +X,-X,+Y,-Y,+Z,-Z -> face index
    // The view of the crosses and probes: front (centre of a cross), the
    // viewer's right and up.
    Vec3 front, right, up;
    // Texel centres on the edges (OpenEXR) or inside their areas (gl).
    bool centres_on_edges;
    // The faces are mirror images seen from inside (gl): a cross puts the
    // +X face right of +Z, where the probes' view has -X.
    bool mirrored = false;
};

// Where texel centres sit along an axis of n texels: texel i's centre is
// at the parameter (i + offset) / span; position px (texel i's centre at
// px = i) <-> parameter u.
struct TexelGrid {
    float offset, span;
    float param(float px) const { return (px + offset) / span; }
    float position(float u) const { return u * span - offset; }
};
inline TexelGrid texel_grid(bool centres_on_edges, int n)
{
    if (!centres_on_edges)
        return { 0.5f, float(n) };
    return n > 1 ? TexelGrid { 0.0f, float(n - 1) } : TexelGrid { 0.5f, 1.0f };
}
const CubeFrame& cube_frame(Convention c);

inline Vec3 face_direction(const CubeFrame& cf, int face, float s, float t)
{
    const FaceFrame& f = cf.face[face];
    return f.centre + (2 * s - 1) * f.right + (2 * t - 1) * f.down;
}

// The face a direction hits and where (s, t in [0, 1]). d need not be unit;
// the zero vector gives face +X's centre.
// (Always inlined: it is the inner loop of every cube lookup.)
[[gnu::always_inline]] inline void direction_to_face(const CubeFrame& cf, Vec3 d, int& face,
                                                     float& s, float& t)
{
    float ax = std::fabs(d.x), ay = std::fabs(d.y), az = std::fabs(d.z);
    int axis;
    float m;
    if (ax >= ay && ax >= az) {
        axis = d.x >= 0 ? 0 : 1;
        m    = ax;
    } else if (ay >= az) {
        axis = d.y >= 0 ? 2 : 3;
        m    = ay;
    } else {
        axis = d.z >= 0 ? 4 : 5;
        m    = az;
    }
    face = cf.face_of_axis[axis];
    if (m == 0) {
        s = t = 0.5f;
        return;
    }
    const FaceFrame& f = cf.face[face];
    float inv          = 0.5f / m;
    s                  = dot(d, f.right) * inv + 0.5f;
    t                  = dot(d, f.down) * inv + 0.5f;
}

// Solid angle of the part of a face between face-plane coordinates
// a = 2s-1 in [a0, a1] and b = 2t-1 in [b0, b1] (exact).
double face_solid_angle(double a0, double b0, double a1, double b1);

// ---- Lat-long maps --------------------------------------------------------

// A lat-long row's sine and cosine of latitude (v), and a column's of
// longitude (u): latlong_direction's factors, for tables of them.
inline void latlong_row(Projection p, float v, float& sl, float& cl)
{
    if (p == Projection::equirect) {
        float lat = float(pi) * (0.5f - v);
        sl        = std::sin(lat);
        cl        = std::cos(lat);
    } else {
        sl = 1 - 2 * v;
        cl = std::sqrt(std::max(0.0f, 1 - sl * sl));
    }
}
inline void latlong_column(float u, float& s, float& c)
{
    float lon = float(pi) * (1 - 2 * u);
    s         = std::sin(lon);
    c         = std::cos(lon);
}
inline Vec3 latlong_direction(Projection p, float u, float v)
{
    float sl, cl, s, c;
    latlong_row(p, v, sl, cl);
    latlong_column(u, s, c);
    return { s * cl, sl, c * cl };
}

inline void direction_to_latlong(Projection p, Vec3 d, float& u, float& v)
{
    float lon = (d.x == 0 && d.z == 0) ? 0.0f : std::atan2(d.x, d.z);
    u         = 0.5f - lon * float(0.5 / pi);
    float h   = std::sqrt(d.x * d.x + d.z * d.z);
    if (p == Projection::equirect)
        v = 0.5f - std::atan2(d.y, h) * float(1 / pi);
    else
        v = 0.5f - 0.5f * (d.y / std::sqrt(h * h + d.y * d.y + 1e-30f));
}

// Solid angle of a texel of lat-long row y (h rows, w columns), its
// footprint the texel's extent on the grid (clipped at the poles).
double latlong_texel_solid_angle(Projection p, const TexelGrid& gu, const TexelGrid& gv, int y);

// ---- Probes ---------------------------------------------------------------

// Both probe layouts map the image's disc (a to the right, b up, a^2+b^2<=1,
// image corners outside) onto the sphere with the disc's centre looking
// back at the viewer (-front) and the viewer's right and up as they are.
// angular: the angle from the centre direction is pi * radius (Debevec).
// mirrorball: the reflection of the view direction in a mirror sphere.
Vec3 probe_direction(const CubeFrame& cf, Layout probe, float a, float b);
void direction_to_probe(const CubeFrame& cf, Layout probe, Vec3 d, float& a, float& b);

// ---- Layouts of cube maps in one image ------------------------------------

// Where each face sits in a layout: cell (col, row) of a cols x rows grid
// of face-sized squares, and whether it is rotated 180 degrees.
struct CubeLayout {
    int cols = 1, rows = 6;
    int col[6], row[6];
    bool rot180[6];
};
CubeLayout cube_layout(Layout l, Convention c);

// ---- Environments: read, detect, sample, render ----------------------------

// How a conversion resamples (cube2latlong, latlong2cube --filter).
//   area:     each output texel the solid-angle average of the input over
//             its footprint (bilinear lookups, `samples` x `samples` of them).
//   bilinear, bicubic (Catmull-Rom), lanczos3: a reconstruction kernel.
//             Where the output is at least as dense as the input (one
//             sample per texel) the kernel interpolates the input's texels
//             at the texel centre; where it is coarser, the kernel is
//             stretched over the output's texels (`samples` bilinear
//             lookups per output texel along each axis of its support).
//             Either way the result is clamped to the range of the values
//             at the texel's centre (the four input texels around it, or
//             its own footprint's samples), so a sun rings nowhere.
enum class Resampling { area, bilinear, bicubic, lanczos3 };
inline constexpr Named<Resampling> resampling_names[] = {
    { "area", Resampling::area },           { "bilinear", Resampling::bilinear },
    { "bicubic", Resampling::bicubic },     { "lanczos3", Resampling::lanczos3 },
    { "catmull-rom", Resampling::bicubic },
};
// The kernel's radius in texels (area: 0) and its value at x.
int kernel_radius(Resampling r);
float kernel_weight(Resampling r, float x);

// An environment ready to be sampled in any direction: faces padded with a
// border from their neighbours, or a lat-long padded across the poles and
// the wrap column, so bilinear lookups are seamless everywhere.
class Environment {
public:
    // `images`: one image (or six for Layout::faces), already in linear
    // light. `layout` must not be automatic.
    Environment(std::vector<Image> images, Layout layout, Convention conv, Projection proj,
                const std::string& file);

    int channels() const { return channels_; }
    Layout layout() const { return layout_; }
    // Texels per radian near the densest part of the input (for choosing
    // supersampling rates).
    double texels_per_radian() const { return density_; }
    const Image& proto() const { return proto_; }     // names, colour space
    const std::string& file() const { return file_; } // the input, for messages
    int face_size() const { return size_; }           // cube inputs
    int width() const { return size_; }               // lat-long and probe inputs

    // Turns the environment about the up axis (+Y) by `degrees`,
    // counter-clockwise seen from above: what was in direction d is then in
    // R d (the lat-long's centre, +Z, moves to +X). Multiples of 90 are
    // exact. Applies to sample() and texel() alike.
    void rotate_about_up(double degrees);
    // Multiplies every texel by 2^ev (a power of two: exact in float).
    void expose(double ev);

    // Bilinear lookup in direction d (any length > 0); writes channels().
    void sample(Vec3 d, float* out) const;
    // The same with the channel count fixed at compile time (0: any), for
    // the inner loops.
    template <int NC> void sample_fixed(Vec3 d, float* out) const;
    // A lat-long not turned: where sample() looks for d then depends on
    // (d.x, d.z) alone for x and on d.y and |(d.x, d.z)| for y, which lets
    // render_cube keep those positions in tables by column and row.
    bool plain_latlong() const { return layout_ == Layout::latlong && !rotated_; }
    // Where a plain lat-long's sample() looks for d, on its texel grid.
    void latlong_position(Vec3 d, float& x, float& y) const;
    // sample_fixed at a position latlong_position gave: the same values.
    template <int NC> void sample_at(float x, float y, float* out) const;
    // The input's texels around direction d weighted by a kernel
    // (Resampling; area and bilinear: bilinear), clamped to the range of
    // the four texels around d.
    void interpolate(Resampling kernel, Vec3 d, float* out) const;

    // The input's texels, for integrals over the sphere: image i (of
    // images(), six faces or one map) is w x h; texel (x, y) has a unit
    // centre direction, a value, and the solid angle of its footprint
    // clipped to its face or map, so that every direction is counted once
    // and the solid angles sum to 4 pi (probes: rescaled to 4 pi; texels
    // outside the disc have 0).
    struct Texel {
        Vec3 dir;
        double omega;
        const float* value;
    };
    int images() const { return int(padded_.size()); }
    // The texels of all its images.
    int64_t texels() const
    {
        int64_t n = 0;
        for (int i = 0; i < images(); ++i)
            n += int64_t(image_width(i)) * image_height(i);
        return n;
    }
    int image_width(int i) const { return padded_[std::size_t(i)].width - 2 * border; }
    int image_height(int i) const { return padded_[std::size_t(i)].height - 2 * border; }
    Texel texel(int i, int x, int y) const;
    // Its value alone (no direction or solid angle worked out).
    const float* value(int i, int x, int y) const
    {
        return padded_[std::size_t(i)].at(x + border, y + border);
    }

    // Texels of padding on each side of every image: lanczos3's reach.
    static constexpr int border = 3;

private:
    // Where direction d (unrotated already) falls: the image and the
    // position on its texel grid (texel (x, y)'s centre at x, y).
    void locate(Vec3 d, int& image, float& x, float& y) const;
    // Where d was before rotate_about_up's turn: R^-1 d.
    Vec3 unrotated(Vec3 d) const
    {
        if (!rotated_)
            return d;
        return { rot_cos_ * d.x - rot_sin_ * d.z, d.y, rot_sin_ * d.x + rot_cos_ * d.z };
    }
    Texel texel_unrotated(int i, int x, int y, double u0, double u1, double v0, double v1,
                          Texel t) const;
    Layout layout_;
    Projection proj_;
    const CubeFrame* frame_;
    int channels_ = 0, size_ = 0; // size_: face size, or lat-long/probe width
    int height_ = 0;
    TexelGrid gu_ { 0.5f, 1 }, gv_ { 0.5f, 1 };
    double density_ = 1;
    std::string file_;       // for messages
    double probe_scale_ = 1; // probes: 4 pi / the sum of the disc's solid angles
    bool rotated_       = false;
    float rot_cos_ = 1, rot_sin_ = 0; // rotate_about_up
    Image proto_;
    std::vector<Image> padded_; // six faces, or one lat-long/probe image
    // A lat-long's texel geometry by row and by column (texel(): a texel's
    // direction and solid angle without trigonometry; the same values).
    struct LatlongRow {
        float sl, cl;
        double band; // the row's share of the sphere's height, as texel() weighs it
    };
    struct LatlongColumn {
        float s, c;
        double du; // the column's share of the turn
    };
    std::vector<LatlongRow> rows_;
    std::vector<LatlongColumn> columns_;
};

// Calls body(std::integral_constant<int, NC>()) with NC the channel count
// when it is 1, 3 or 4 (the common cases, unrolled in the inner loops),
// else 0 (any count, read at run time).
template <class Body> void with_channels(int nc, Body&& body)
{
    switch (nc) {
    case 1: body(std::integral_constant<int, 1>()); break;
    case 3: body(std::integral_constant<int, 3>()); break;
    case 4: body(std::integral_constant<int, 4>()); break;
    default: body(std::integral_constant<int, 0>()); break;
    }
}

// Picks the layout of an input: the forced one, else the EXR envmap
// attribute, else the aspect ratio. Throws an Error naming the sizes that
// would work when the image fits no layout.
// `layout_option` is the option the messages tell the user to give (the
// tools' --input-layout; texrender's --env-layout).
Layout detect_layout(const Image& header, Layout forced, const std::string& file,
                     const std::string& layout_option = "input-layout");

// What a layout needs the image size to be; "" when w x h fits.
std::string layout_size_problem(Layout l, int w, int h);

// Renders the environment into a lat-long map w x h by averaging
// `samples` x `samples` stratified directions per texel, each weighted by
// its solid angle (0 = choose from the size ratio).
// `filter` other than area: that kernel instead (see Resampling).
Image render_latlong(const Environment& env, Convention conv, Projection proj, int w, int h,
                     int samples, const Progress& progress = {},
                     Resampling filter = Resampling::area);
// The same into the six faces (size n) of a convention's cube.
std::vector<Image> render_cube(const Environment& env, Convention conv, int n, int samples,
                               const Progress& progress = {},
                               Resampling filter        = Resampling::area);

// The same into a size x size light probe (Layout::mirrorball or angular,
// facing the convention's front), each texel the solid-angle average over
// its part of the disc: sub-samples weighted by the probe's own dw/dA
// (4 for a mirror ball, which is equal-area; pi sin(pi r)/r for an angular
// map). A texel wholly outside the disc holds the value of the rim point
// nearest it, so that bilinear lookups at the rim (where the mirror ball
// squeezes everything behind it) stay the disc's own.
Image render_probe(const Environment& env, Convention conv, Layout probe, int size, int samples,
                   const Progress& progress = {}, Resampling filter = Resampling::area);
// Its automatic rate (the probe's density: a mirror ball's size/4, an
// angular map's size/(2 pi) texels per radian, at its centre).
int probe_samples(const Environment& env, Layout probe, int size);

// The supersampling rate render_* picks: enough samples per output texel
// that every input texel under it is sampled (at least 1, at most 16).
int auto_samples(const Environment& env, double out_texels_per_radian);
// The same for a w-wide lat-long and for n x n faces of a convention.
int latlong_samples(const Environment& env, Convention conv, int w);
int cube_samples(const Environment& env, Convention conv, int n);

// The six faces arranged in a one-image cube layout (zeros off the faces).
Image cube_image(const std::vector<Image>& faces, Layout layout, Convention conv);

// Images of `layout` (latlong, else the six w x w faces) whose texels hold
// f(unit direction of the texel centre, texel).
template <class F>
std::vector<Image> evaluate_map(const Image& proto, Layout layout, Convention conv, int w,
                                int h, const Progress& progress, F f)
{
    const CubeFrame& cf = cube_frame(conv);
    std::vector<Image> out;
    if (layout == Layout::latlong) {
        out.push_back(like_for_writing(proto, w, h));
        TexelGrid gu = texel_grid(cf.centres_on_edges, w),
                  gv = texel_grid(cf.centres_on_edges, h);
        Image& img   = out[0];
        parallel_for(
            0, h,
            [&](int64_t y0, int64_t y1) {
                for (int64_t y = y0; y < y1; ++y)
                    for (int x = 0; x < w; ++x)
                        f(normalize(latlong_direction(Projection::equirect, gu.param(x),
                                                      gv.param(float(y)))),
                          img.at(x, int(y)));
            },
            1, progress);
        return out;
    }
    TexelGrid g = texel_grid(cf.centres_on_edges, w);
    for (int face = 0; face < 6; ++face)
        out.push_back(like_for_writing(proto, w, w));
    parallel_for(
        0, int64_t(6) * w,
        [&](int64_t r0, int64_t r1) {
            for (int64_t r = r0; r < r1; ++r) {
                int face = int(r / w), y = int(r % w);
                for (int x = 0; x < w; ++x)
                    f(normalize(face_direction(cf, face, g.param(x), g.param(y))),
                      out[std::size_t(face)].at(x, y));
            }
        },
        1, progress);
    return out;
}

} // namespace texkit::env
