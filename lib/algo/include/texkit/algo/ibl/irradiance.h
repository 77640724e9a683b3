// Diffuse (irradiance) environment maps: Miller & Hoffman (1984), exactly
// and by spherical harmonics (Ramamoorthi & Hanrahan 2001).
//
// E(n) = integral of L(w) max(0, n.w) dw over the sphere; texkit's maps
// hold E(n)/pi by default (what a white Lambertian surface with normal n
// reflects: a constant environment L gives L back) or E(n) itself.
//
// Spherical harmonics: the real basis and normalisation of Ramamoorthi &
// Hanrahan, Y00 = 0.282095, Y1-1 = 0.488603 y, Y10 = 0.488603 z,
// Y11 = 0.488603 x, Y2-2 = 1.092548 xy, ..., evaluated on texkit's (x, y, z)
// as they are (+Y up, +Z the centre of a lat-long map): the polar axis of
// the basis is texkit's z. Index of (l, m): l*(l+1) + m.
#pragma once

#include <algorithm>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "texkit/algo/env/envmap.h"
#include "texkit/core/math.h"

namespace texkit::env {

inline int sh_count(int order)
{
    return (order + 1) * (order + 1);
}

// Y_lm(d) for l = 0..order into out[sh_count(order)]; d a unit vector.
void sh_basis(int order, Vec3 d, double* out);

// The clamped-cosine kernel's SH coefficients A_l (R&H eq. 8-9): pi,
// 2pi/3, pi/4, 0, -pi/24, ...; E_lm = A_l L_lm.
double sh_lambert(int l);

// The normalised Phong lobe (e+1)/(2 pi) max(0, r.w)^e: its coefficients
// (e+1) * integral over [0, 1] of P_l(t) t^e dt, by Gauss-Legendre
// quadrature. sh_phong(l, 1) = sh_lambert(l) / pi.
double sh_phong(int l, double exponent);

// (Gauss-Legendre quadrature, gauss_legendre: texkit/core/math.h.)
// The Legendre polynomial P_l(t), by the three-term recurrence.
double legendre(int l, double t);

// Radiance coefficients L_lm per channel: c[index * channels + channel].
struct ShCoefficients {
    int order    = 2;
    int channels = 3;
    std::vector<double> c;
};

// L_lm = sum over the input texels of L Y_lm(dir) omega (one pass; the
// same result for any thread count).
ShCoefficients project_sh(const Environment& env, int order);

// cmgen's ringing window (Filament's tools/cmgen, sincWindow, after
// Sloan's "Deringing Spherical Harmonics"): band l times
// (sin(pi l / w) / (pi l / w))^4, 0 from band w on; w in bands.
void window_sh(ShCoefficients& sh, double cutoff);
double sh_window_factor(int l, double cutoff); // that factor for band l
// cmgen's automatic cutoff (its default, --sh-window auto): the widest
// window, from 3 to 13 bands, under which the irradiance of each colour
// channel is nowhere negative (the narrowest over R, G, B), as cmgen's
// bisection finds it. Order 2 only (throws Error otherwise).
double auto_sh_window(const ShCoefficients& sh);

// "l m c0 c1 ..." lines, l = 0..order, m = -l..l; and back (throws Error).
std::string format_sh(const ShCoefficients& sh);

// The nine coefficients (order 2; R, G, B: the first three channels) as a
// consumer loads them:
//   filament  what cmgen --sh-shader prints, "( r, g, b); // L00,
//             irradiance, pre-scaled base" lines: c = (A_l / pi) K_lm L_lm,
//             so that E(n)/pi = c0 + c1 y + c2 z + c3 x + c4 yx + c5 yz +
//             c6 (3z^2 - 1) + c7 zx + c8 (x^2 - y^2) (Filament's shader,
//             libs/ibl/src/CubemapSH.cpp), on texkit's axes (cmgen's frame
//             for the same lat-long, measured).
//   threejs   a LightProbe's JSON, {"type": "LightProbe", "intensity": 1,
//             "sh": [27 numbers]}: SphericalHarmonics3's coefficients, the
//             radiance L_lm in the same real basis, on three.js's world
//             axes for an equirectangular HDRI (equirectUv: the image's
//             centre is +X there): (x, y, z)_three = (z, y, -x)_texkit.
//   gltf      glTF EXT_lights_image_based's irradianceCoefficients, a JSON
//             9 x 3 array as Babylon.js loads it (its glTF loader and
//             Maths/sphericalPolynomial): the irradiance E_lm = A_l L_lm
//             (A_l = pi, 2 pi / 3, pi / 4) in Babylon's basis (the
//             Condon-Shortley phase: minus signs on m = -1 and 1 of band 1,
//             and m = -1 and 1 of band 2), on the axes of the OpenGL cube
//             map the extension's images are (the gl convention):
//             (x, y, z)_gl = (-x, y, z)_texkit.
enum class ShForm { texkit, filament, threejs, gltf };
inline constexpr Named<ShForm> sh_form_names[] = {
    { "texkit", ShForm::texkit },
    { "filament", ShForm::filament },
    { "threejs", ShForm::threejs },
    { "gltf", ShForm::gltf },
};
std::string format_sh(const ShCoefficients& sh, ShForm form);
// The filament form's numbers as the "sh" key/value of cmgen's KTX files
// (KtxBundle::getSphericalHarmonics): nine "r g b" lines.
std::string filament_sh_key(const ShCoefficients& sh);
ShCoefficients parse_sh(const std::string& text, const std::string& file);

// The exact convolution: E(n) = sum over the input texels of
// L omega max(0, n.w), w the texel's centre and omega its solid angle.
// Texels are grouped in blocks with a bounding cone: a block entirely above
// the horizon of n contributes n . (sum of L omega w), which is the same sum
// (the cosine is linear there), one entirely below nothing, and only blocks
// the horizon crosses are summed texel by texel. No approximation, no
// sampling noise; the cost is about N/b^2 + sqrt(N) b per output texel.
class ExactIrradiance {
public:
    explicit ExactIrradiance(const Environment& env);
    int channels() const { return channels_; }
    // E(n) (not divided by pi) into out[channels()], n a unit vector.
    void irradiance(Vec3 n, double* out) const;
    // The sum of L omega max(0, r.w)^e (not normalised) into out; blocks
    // whose whole cone gives less than 1e-12 of the lobe's peak are
    // skipped (a relative change below 1e-12 per texel).
    void phong(Vec3 r, double exponent, double* out) const;
    // Karis's split-sum prefilter with n = v = r: the average of L over
    // directions l weighted by D_ggx(h) max(0, r.l) omega, h halfway
    // between r and l, alpha = roughness^2 (normalised by the same sum, so
    // a constant stays constant). Blocks below 1e-12 of the peak weight are
    // skipped.
    void ggx(Vec3 r, double alpha, double* out) const;

private:
    // A quadtree over each image's texels: a node is a rectangle of them
    // (its four quarters its children, down to leaves of at most
    // leaf x leaf), with the cone of their directions and the sums of
    // L omega w. A node wholly above the horizon adds its sums (the cosine
    // is linear there), one wholly below nothing, and only the leaves the
    // horizon crosses are summed texel by texel: per output direction
    // about (the horizon's length in texels) x leaf texels and a few times
    // as many nodes, not N.
    static constexpr int leaf = 8;
    struct Block {
        Vec3 centre;
        float sin_radius;       // sin of the cone's half angle (+ margin); 2: wider than
                                // a hemisphere
        float radius;           // the half angle
        std::size_t begin, end; // its texels
        int first    = -1;      // its children, [first, first + children); -1: a leaf
        int children = 0;
        bool empty   = true; // no texel with a solid angle
    };
    int channels_ = 0;
    std::vector<Block> blocks_; // the nodes; children after their parent
    std::vector<int> roots_;    // one per image
    template <class Weight> void lobe_sum(Vec3 r, Weight w, double* sum, double* wsum) const;
    // irradiance with the channel count fixed (NC > 0) or not (0).
    template <int NC> void irradiance_fixed(Vec3 n, double* out) const;
    Vec3 direction(std::size_t k) const
    {
        return { dirs_[3 * k], dirs_[3 * k + 1], dirs_[3 * k + 2] };
    }
    std::unique_ptr<float[]> dirs_;     // xyz per texel
    std::unique_ptr<double[]> weights_; // L omega per texel and channel
    std::unique_ptr<double[]> omegas_;  // omega per texel
    std::vector<double> moments_;       // L omega w: 3 per node and channel
};

// GGX's weight c D(h) with n = v = r, as ExactIrradiance::ggx: D = a2 /
// (pi q^2), q = (n.h)^2 (a2 - 1) + 1 and (n.h)^2 = (1 + c) / 2, so
// q = A + B c with B <= 0; w = k c / q^2. Its derivatives in c:
// w' = k (A - B c) / q^3, w'' = -k B (4A - 2B c) / q^4,
// w''' = 2 k B^2 (9A - 3B c) / q^5 and w'''' = -2 k B^3 (48A - 12B c) / q^6,
// which is >= 0 and grows on [0, 1].
struct GgxWeight { // (public for its tests)
    double k, A, B;
    explicit GgxWeight(double alpha)
        : k(alpha * alpha / pi), A((alpha * alpha + 1) / 2), B((alpha * alpha - 1) / 2)
    {}
    double operator()(double c) const
    {
        if (c <= 0)
            return 0;
        const double q = A + B * c;
        return k * c / (q * q);
    }
    // w and its first three derivatives at c in (0, 1].
    void derivatives(double c, double (&d)[4]) const { derivatives(c, 1 / (A + B * c), d); }
    // w'''' at c in (0, 1].
    double fourth(double c) const { return fourth(c, 1 / (A + B * c)); }
    // A bound on the cubic Taylor remainder about c0, over x = c - c0 <= cmax - c0:
    // R(x) <= K x^4 with K from here. Every derivative of w is > 0 on (0, 1]
    // (w^(n) = k (-B)^(n-1) n! ((n+1)A - q) / q^(n+2)), so w'''' grows and is
    // convex: in R(x) = x^4 int_0^1 w''''(c0 + t x) (1-t)^3 / 6 dt it is at most
    // w''''(c0) below c0 and under its chord above, whose t-term integrates to
    // 1/120: K = w''''(c0) / 24 + (w''''(cmax) - w''''(c0)) / 120, up to five
    // times less than max w'''' / 24.
    double remainder_factor(double c0, double cmax) const
    {
        return chord_factor(fourth(c0), fourth(cmax));
    }
    // What the tree needs at a node, with three divisions: the derivatives
    // at c0 (as derivatives()), the larger remainder at cmin and cmax (0 <
    // cmin <= c0 <= cmax), remainder_factor(c0, cmax) and the polynomial
    // k c / q^2 at cmax (w(cmax) for cmax > 0) and at cmin. Without branches, and
    // finite for any c0, cmin, cmax in [-1, 1] (q >= alpha^2 there).
    void taylor_and_remainder(double c0, double cmin, double cmax, double (&d)[4], double* gap,
                              double* K, double* at_max, double* at_min = nullptr) const
    {
        const double i0 = 1 / (A + B * c0), i1 = 1 / (A + B * cmin), i2 = 1 / (A + B * cmax);
        derivatives(c0, i0, d);
        auto rest = [&](double c, double iq) {
            const double x = c - c0;
            return k * c * iq * iq - (d[0] + x * (d[1] + x * (d[2] / 2 + x * d[3] / 6)));
        };
        *gap    = std::max(0.0, std::max(rest(cmin, i1), rest(cmax, i2)));
        *K      = chord_factor(fourth(c0, i0), fourth(cmax, i2));
        *at_max = k * cmax * i2 * i2;
        if (at_min)
            *at_min = k * cmin * i1 * i1;
    }

private:
    // The same with iq = 1 / q(c) given (one division shared).
    void derivatives(double c, double iq, double (&d)[4]) const
    {
        const double iq2 = iq * iq;
        d[0]             = k * c * iq2;
        d[1]             = k * (A - B * c) * iq2 * iq;
        d[2]             = -k * B * (4 * A - 2 * B * c) * iq2 * iq2;
        d[3]             = 2 * k * B * B * (9 * A - 3 * B * c) * iq2 * iq2 * iq;
    }
    double fourth(double c, double iq) const
    {
        const double iq3 = iq * iq * iq;
        return -2 * k * B * B * B * (48 * A - 12 * B * c) * iq3 * iq3;
    }
    static double chord_factor(double f0, double fmax) { return f0 / 24 + (fmax - f0) / 120; }
};

// ExactIrradiance::ggx within a stated bound, at a cost set by the lobe
// rather than by the input's size: a tree of the input's texels whose
// nodes hold their moments up to the fourth, over which GGX's weight is
// integrated as its cubic Taylor polynomial, with a proven bound on the
// remainder (the derivation: lobe_tree.cpp, beside LobeTree::Search).
// Nodes are split, largest bound first, until the bounds are within
// `tolerance` of the weight sum and of the radiance sum (or of 1e-3 of
// the environment's mean radiance if that is larger): the result is within
// about 2 * tolerance (relative) of the texel-by-texel sum; 0 gives that
// sum itself.
class LobeTree {
public:
    // `env` must outlive the tree (a leaf's texels are read from it when
    // the leaf is split). Built in parallel, the same for any thread count.
    explicit LobeTree(const Environment& env);
    int channels() const { return channels_; }
    // ExactIrradiance::ggx within `tolerance`, as above.
    void ggx(Vec3 r, double alpha, double tolerance, double* out) const;
    // ExactIrradiance::irradiance within `tolerance` (the cosine is GGX at
    // alpha 1 over pi: every node wholly above the horizon is exact, and
    // only the nodes the horizon crosses are bounded and split).
    void irradiance(Vec3 n, double tolerance, double* out) const;
    // Nodes and texels the last call on this thread looked at (for the
    // cost figures in the documentation).
    static std::size_t last_visits();
    static std::size_t last_texels(); // of those, texels

private:
    // Sums over a node's texels about its centre c: of m, of m (d - c), of
    // m (d - c)(d - c)^T (xx xy xz yy yz zz) and of the third powers (xxx
    // xxy xxz xyy xyz xzz yyy yyz yzz zzz), d a texel's direction.
    struct Moments {
        float m[20];
    };
    // What the search reads, children next to each other so that a
    // node's split reads one stretch of memory (the search's cost is in
    // memory reads once the tree outgrows the caches).
    struct Node {
        Vec3 centre;          // its texels' mean direction, by solid angle
        float cos_r, sin_r;   // the cone of its texels' directions
        int first, children;  // its children; first -1: a leaf
        uint32_t count;       // its texels with a solid angle (0: an empty node)
        int x0, y0;           // a leaf's texels: [x0, x0 + w) x [y0, y0 + h) of image,
        uint8_t w, h, image;  // their directions and solid angles from
        std::size_t texel_at; // geometry_[4 * texel_at] on, row by row
        Moments omega;        // of omega
        float mass[10];       // of omega * sum |L|, up to the second moments
        float omega4[16];     // the fourth moments of omega and of the mass (xxxx
        float mass4[16];      // xxxy ... zzzz; the 16th 0: four loads of four), for the bounds
    };
    // What building a node needs of its children besides the nodes.
    struct Scratch {
        float radius;    // the cone's half angle
        float mass3[10]; // the mass's third moments
    };
    template <class Weight> class Search; // one lobe's sum (lobe_tree.cpp)
    template <class Weight>
    void lobe(Vec3 r, const Weight& w, double tolerance, double* sum, double* wsum) const;
    void build(int image, int id, int x0, int y0, int x1, int y1, std::size_t& next,
               std::size_t& texel, Scratch* scratch);
    void finish(int id, const float* texels, int n, Scratch* scratch);
    // A leaf's texels with a solid angle, each direction (3), omega, mass and
    // L omega per channel; returns how many.
    int leaf_texels(const Node& nd, float* out) const;
    const Environment* env_;
    int channels_ = 0;
    std::unique_ptr<Node[]> nodes_;
    std::unique_ptr<Moments[]> radiance_; // of L omega, per node and channel
    std::unique_ptr<float[]> geometry_;   // per texel, by leaves: direction, omega
    std::vector<int> roots_;
    double mass_total_ = 0, omega_total_ = 0;
};

// sum over l, m of kernel_l L_lm Y_lm(n), per channel: a lobe's convolution
// of the environment evaluated from its SH (kernel_l: the lobe's zonal
// coefficients, e.g. sh_lambert).
class ShMap {
public:
    ShMap(const ShCoefficients& sh, const std::vector<double>& kernel);
    void operator()(Vec3 n, double* out) const;

private:
    int order_, nc_;
    std::vector<double> e_lm_;
};

// A unit sphere seen orthographically along -z: per pixel its normal, or
// zero outside the disc (size x size, 3 channels).
Image sphere_normals(int size);

} // namespace texkit::env
