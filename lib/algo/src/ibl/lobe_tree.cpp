// The GGX tree of texels (LobeTree): its build and its search; see
// texkit/algo/ibl/irradiance.h.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <functional>
#include <limits>
#include <memory>

#include "texkit/algo/ibl/irradiance.h"
#include "texkit/core/error.h"
#include "texkit/core/limits.h"
#include "texkit/core/math.h"
#include "texkit/core/parallel.h"
#include "texkit/core/simd.h"

namespace texkit::env {

// ---- The tree of texels ------------------------------------------------------

namespace {

thread_local std::size_t lobe_visits = 0;
thread_local std::size_t lobe_texels = 0; // of them texels

// The second, third and fourth moments' components: xx xy xz yy yz zz,
// xxx xxy xxz xyy xyz xzz yyy yyz yzz zzz, and xxxx xxxy ... zzzz.
constexpr int pairs[6][2]    = { { 0, 0 }, { 0, 1 }, { 0, 2 }, { 1, 1 }, { 1, 2 }, { 2, 2 } };
constexpr int triples[10][3] = { { 0, 0, 0 }, { 0, 0, 1 }, { 0, 0, 2 }, { 0, 1, 1 },
                                 { 0, 1, 2 }, { 0, 2, 2 }, { 1, 1, 1 }, { 1, 1, 2 },
                                 { 1, 2, 2 }, { 2, 2, 2 } };
constexpr int quads[15][4]   = { { 0, 0, 0, 0 }, { 0, 0, 0, 1 }, { 0, 0, 0, 2 }, { 0, 0, 1, 1 },
                                 { 0, 0, 1, 2 }, { 0, 0, 2, 2 }, { 0, 1, 1, 1 }, { 0, 1, 1, 2 },
                                 { 0, 1, 2, 2 }, { 0, 2, 2, 2 }, { 1, 1, 1, 1 }, { 1, 1, 1, 2 },
                                 { 1, 1, 2, 2 }, { 1, 2, 2, 2 }, { 2, 2, 2, 2 } };
// Where each pair (i, j) sits among the second moments.
constexpr int pair_at[3][3] = { { 0, 1, 2 }, { 1, 3, 4 }, { 2, 4, 5 } };

// Where the moment of the (ascending) indices idx[0..n) sits in a
// Sums' m: 0, 1 + i, 4 + pair, 10 + triple, 20 + quad.
int moment_at(const int* idx, int n)
{
    switch (n) {
    case 0: return 0;
    case 1: return 1 + idx[0];
    case 2: return 4 + pair_at[idx[0]][idx[1]];
    case 3:
        for (int t = 0; t < 10; ++t)
            if (std::equal(idx, idx + 3, triples[t]))
                return 10 + t;
        break;
    case 4:
        for (int q = 0; q < 15; ++q)
            if (std::equal(idx, idx + 4, quads[q]))
                return 20 + q;
        break;
    }
    return -1;
}

// The parallel-axis rule for a fourth moment: the product of (e_t + d_t)
// over its four indices, expanded over the 16 subsets of them that take e:
// per term the moment of that subset and the indices that take d. Made
// once (the tree's build runs it for every child of every node).
struct ShiftTerm {
    int at;   // in a Sums' m
    int n_d;  // how many of d's components multiply it
    int d[4]; // which
};
using ShiftTable = std::array<std::array<ShiftTerm, 16>, 15>;
const ShiftTable& fourth_shift_terms()
{
    static const ShiftTable table = [] {
        ShiftTable t {};
        for (int q = 0; q < 15; ++q)
            for (int mask = 0; mask < 16; ++mask) {
                int idx[4], k = 0;
                ShiftTerm& term = t[std::size_t(q)][std::size_t(mask)];
                for (int b = 0; b < 4; ++b) {
                    if (mask & (1 << b))
                        idx[k++] = quads[q][b];
                    else
                        term.d[term.n_d++] = quads[q][b];
                }
                term.at = moment_at(idx, k);
            }
        return t;
    }();
    return table;
}

// The 35 monomials of d = (dx, dy, dz) up to the fourth degree, in Sums'
// order (1, d, the pairs, the triples, the quads): made once per texel for
// all of its sums.
void monomials(double dx, double dy, double dz, double (&mono)[35])
{
    const double d[3] = { dx, dy, dz };
    mono[0]           = 1;
    for (int i = 0; i < 3; ++i)
        mono[1 + i] = d[i];
    for (int p = 0; p < 6; ++p)
        mono[4 + p] = d[pairs[p][0]] * d[pairs[p][1]];
    for (int t = 0; t < 10; ++t)
        mono[10 + t] = d[triples[t][0]] * d[triples[t][1]] * d[triples[t][2]];
    for (int q = 0; q < 15; ++q)
        mono[20 + q] = d[quads[q][0]] * d[quads[q][1]] * d[quads[q][2]] * d[quads[q][3]];
}

// Moments being summed, in double: m, m (d - c), m (d - c)(d - c)^T, the
// third and (for the bounds of omega and mass) the fourth, in that order;
// `n` (10, 20 or 35) says up to which.
struct Sums {
    double m[35] = {};
    // w times a texel's monomials (as monomials() gives them), up to n.
    void add(double w, const double (&mono)[35], int n)
    {
        for (int i = 0; i < n; ++i)
            m[i] += w * mono[i];
    }
    // Moments about another centre (d: that centre less this one), by the
    // parallel-axis rule: with e = x - that centre, x - this = e + d.
    // `from` as m, up to n.
    void add_shifted(const float* from, double dx, double dy, double dz, int n = 20)
    {
        const double d[3] = { dx, dy, dz };
        const double m0   = from[0];
        const double l[3] = { from[1], from[2], from[3] };
        auto S            = [&](int i, int j) { return double(from[4 + pair_at[i][j]]); };
        m[0] += m0;
        for (int i = 0; i < 3; ++i)
            m[1 + i] += l[i] + m0 * d[i];
        for (int p = 0; p < 6; ++p) {
            const int i = pairs[p][0], j = pairs[p][1];
            m[4 + p] += S(i, j) + l[i] * d[j] + d[i] * l[j] + m0 * d[i] * d[j];
        }
        for (int t = 0; t < 10 && n > 10; ++t) {
            const int i = triples[t][0], j = triples[t][1], k = triples[t][2];
            m[10 + t] += from[10 + t] + d[i] * S(j, k) + d[j] * S(i, k) + d[k] * S(i, j)
                         + d[i] * d[j] * l[k] + d[i] * d[k] * l[j] + d[j] * d[k] * l[i]
                         + m0 * d[i] * d[j] * d[k];
        }
        if (n <= 20)
            return;
        const ShiftTable& terms = fourth_shift_terms();
        for (int q = 0; q < 15; ++q) {
            double s = 0;
            for (const ShiftTerm& t : terms[std::size_t(q)]) {
                double dd = 1;
                for (int b = 0; b < t.n_d; ++b)
                    dd *= d[t.d[b]];
                s += dd * from[t.at];
            }
            m[20 + q] += s;
        }
    }
    void store(float* to, int n = 20) const
    {
        for (int i = 0; i < n; ++i)
            to[i] = float(m[i]);
    }
};

} // namespace

std::size_t LobeTree::last_visits()
{
    return lobe_visits;
}

std::size_t LobeTree::last_texels()
{
    return lobe_texels;
}

namespace {

// A leaf's largest side. 8x8 rather than 4x4: a quarter of the nodes (a
// 4096x2048 input's tree 0.5 GB -> 0.25 GB, built faster), for about the
// same search (a leaf is split texel by texel only near a narrow lobe's
// peak); 16x16 doubled the search on a 1024x512 input.
constexpr int leaf_side = 8;

// The quadtree's split of [x0, x1) x [y0, y1): the halves of each side
// longer than leaf_side (a leaf when neither is); returns how many
// rectangles.
int split_rect(int x0, int y0, int x1, int y1, int (&rects)[4][4])
{
    const int xm = x1 - x0 > leaf_side ? (x0 + x1 + 1) / 2 : x1;
    const int ym = y1 - y0 > leaf_side ? (y0 + y1 + 1) / 2 : y1;
    int n        = 0;
    for (const auto& q : { std::array { x0, y0, xm, ym }, std::array { xm, y0, x1, ym },
                           std::array { x0, ym, xm, y1 }, std::array { xm, ym, x1, y1 } })
        if (q[2] > q[0] && q[3] > q[1])
            std::copy(q.begin(), q.end(), rects[n++]);
    return n;
}

bool is_leaf(int x0, int y0, int x1, int y1)
{
    return x1 - x0 <= leaf_side && y1 - y0 <= leaf_side;
}

// The nodes of the quadtree over a rectangle.
std::size_t count_nodes(int x0, int y0, int x1, int y1)
{
    if (is_leaf(x0, y0, x1, y1))
        return 1;
    int rects[4][4];
    const int n       = split_rect(x0, y0, x1, y1, rects);
    std::size_t total = 1;
    for (int k = 0; k < n; ++k)
        total += count_nodes(rects[k][0], rects[k][1], rects[k][2], rects[k][3]);
    return total;
}

} // namespace

LobeTree::LobeTree(const Environment& env) : env_(&env), channels_(env.channels())
{
    // The moments are floats, and the search multiplies them by the
    // weight's Taylor coefficients: radiance near float's range (3.4e38)
    // would overflow them (a constant 3e38 map gave 0 everywhere).
    constexpr float max_radiance = 1e30f;
    for (int i = 0; i < env.images(); ++i)
        for (int y = 0; y < env.image_height(i); ++y)
            for (int x = 0; x < env.image_width(i); ++x) {
                const float* v = env.value(i, x, y);
                for (int c = 0; c < channels_; ++c)
                    if (!(std::fabs(v[c]) <= max_radiance)) {
                        char value[32];
                        std::snprintf(value, sizeof value, "%g", double(v[c]));
                        throw Error(
                            env.file(),
                            "holds a value of " + std::string(value)
                                + ", beyond the 1e30 the GGX tree's float moments hold "
                                  "(the tree serves --mips, --method tree, --bundle and "
                                  "texrender --roughness); scale it down with "
                                + option("exposure") + " or use " + option("method")
                                + " exact");
                    }
            }
    // Each image's quadtree. The nodes above subtrees of at most 2^16
    // texels come first (children side by side, as everywhere); then each
    // subtree's nodes but its root, in a stretch of their own, built in
    // parallel; then the nodes above, children before parents. Where each
    // node goes depends on the images' sizes only: the same tree for any
    // thread count.
    struct Task {
        int image, root, x0, y0, x1, y1;
        std::size_t first;       // where its nodes below the root go
        std::size_t texel_first; // and its texels' directions
    };
    std::vector<Task> tasks;
    std::vector<Node> top;
    Node blank {};
    blank.first = -1; // (a subtree's root until plan splits it)
    std::function<void(int, int, int, int, int, int)> plan = [&](int i, int id, int x0, int y0,
                                                                 int x1, int y1) {
        if (int64_t(x1 - x0) * (y1 - y0) <= 65536 || is_leaf(x0, y0, x1, y1)) {
            tasks.push_back({ i, id, x0, y0, x1, y1, count_nodes(x0, y0, x1, y1) - 1, 0 });
            return;
        }
        int rects[4][4];
        const int n                   = split_rect(x0, y0, x1, y1, rects);
        const int first               = int(top.size());
        top[std::size_t(id)].first    = first;
        top[std::size_t(id)].children = n;
        top.resize(top.size() + std::size_t(n), blank);
        for (int k = 0; k < n; ++k)
            plan(i, first + k, rects[k][0], rects[k][1], rects[k][2], rects[k][3]);
    };
    std::vector<int> roots;
    for (int i = 0; i < env.images(); ++i) {
        roots.push_back(int(top.size()));
        top.push_back(blank);
        plan(i, roots.back(), 0, 0, env.image_width(i), env.image_height(i));
    }
    std::size_t total = top.size(), texels = 0;
    for (Task& t : tasks) {
        const std::size_t below = t.first;
        t.first                 = total;
        total += below;
        t.texel_first = texels;
        texels += std::size_t(t.x1 - t.x0) * std::size_t(t.y1 - t.y0);
    }
    geometry_.reset(new float[4 * texels]);
    // Not zeroed here: every node is written by its task or below (the
    // pages are first touched by the threads that fill them).
    nodes_.reset(new Node[total]);
    radiance_.reset(new Moments[total * std::size_t(channels_)]);
    std::unique_ptr<Scratch[]> scratch(new Scratch[total]);
    std::copy(top.begin(), top.end(), nodes_.get());
    parallel_for(0, int64_t(tasks.size()), [&](int64_t b, int64_t e) {
        for (int64_t k = b; k < e; ++k) {
            const Task& t    = tasks[std::size_t(k)];
            std::size_t next = t.first, texel = t.texel_first;
            build(t.image, t.root, t.x0, t.y0, t.x1, t.y1, next, texel, scratch.get());
        }
    });
    for (std::size_t id = top.size(); id-- > 0;)
        if (top[id].first >= 0) // above the subtrees (the rest are their roots)
            finish(int(id), nullptr, 0, scratch.get());
    for (int root : roots) {
        const Node& nd = nodes_[std::size_t(root)];
        if (nd.count > 0) {
            roots_.push_back(root);
            omega_total_ += nd.omega.m[0];
            mass_total_ += nd.mass[0];
        }
    }
}

namespace {

// A texel's L omega per channel (into lw) and its mass, omega sum |L|, in
// float as the tree keeps them.
float texel_terms(float omega, const float* v, int nc, float* lw)
{
    double mass = 0;
    for (int c = 0; c < nc; ++c) {
        const double x = double(omega) * v[c];
        lw[c]          = float(x);
        mass += std::abs(x);
    }
    return float(mass);
}

} // namespace

int LobeTree::leaf_texels(const Node& nd, float* out) const
{
    const int nc = channels_;
    int n        = 0;
    for (int k = 0; k < nd.w * nd.h; ++k) {
        const float* g = &geometry_[4 * (std::size_t(nd.texel_at) + std::size_t(k))];
        if (g[3] == 0)
            continue;
        const float* v = env_->value(nd.image, nd.x0 + k % nd.w, nd.y0 + k / nd.w);
        float* o       = out + std::size_t(n++) * std::size_t(5 + nc);
        o[0] = g[0], o[1] = g[1], o[2] = g[2], o[3] = g[3];
        o[4] = texel_terms(g[3], v, nc, o + 5);
    }
    return n;
}

// Node `id` (allocated): texels [x0, x1) x [y0, y1) of the image, a leaf
// when at most leaf_side square, else split_rect's parts, allocated side
// by side from `next` on.
void LobeTree::build(int image, int id, int x0, int y0, int x1, int y1, std::size_t& next,
                     std::size_t& texel, Scratch* scratch)
{
    Node& nd = nodes_[std::size_t(id)];
    if (is_leaf(x0, y0, x1, y1)) {
        nd.first = -1, nd.children = 0;
        nd.x0 = x0, nd.y0 = y0, nd.w = uint8_t(x1 - x0), nd.h = uint8_t(y1 - y0);
        nd.image    = uint8_t(image);
        nd.texel_at = texel;
        for (int y = y0; y < y1; ++y) // (trigonometry: once, not per split)
            for (int x = x0; x < x1; ++x, ++texel) {
                const Environment::Texel t = env_->texel(image, x, y);
                float* g                   = &geometry_[4 * texel];
                g[0] = t.dir.x, g[1] = t.dir.y, g[2] = t.dir.z, g[3] = float(t.omega);
            }
        thread_local std::vector<float> texels;
        texels.resize(leaf_side * leaf_side * std::size_t(5 + channels_));
        finish(id, texels.data(), leaf_texels(nd, texels.data()), scratch);
        return;
    }
    int rects[4][4];
    const int n     = split_rect(x0, y0, x1, y1, rects);
    const int first = int(next);
    next += std::size_t(n);
    nd.first = first, nd.children = n;
    nd.x0 = nd.y0 = 0, nd.w = nd.h = nd.image = 0;
    for (int k = 0; k < n; ++k)
        build(image, first + k, rects[k][0], rects[k][1], rects[k][2], rects[k][3], next, texel,
              scratch);
    finish(id, nullptr, 0, scratch);
}

// Node id's centre, cone and moments: of a leaf from its texels (n of them,
// as leaf_texels writes them), else from its children's.
void LobeTree::finish(int id, const float* texels, int n, Scratch* scratch)
{
    const int nc         = channels_;
    const std::size_t ts = 5 + std::size_t(nc);
    Node nd              = nodes_[std::size_t(id)];
    const int first = nd.first, children = nd.children;
    double cx = 0, cy = 0, cz = 0, rad = 0;
    Vec3 fallback {};
    if (first < 0) {
        for (int k = 0; k < n; ++k) {
            const float* t = texels + std::size_t(k) * ts;
            cx += double(t[3]) * t[0], cy += double(t[3]) * t[1], cz += double(t[3]) * t[2];
        }
        nd.count = uint32_t(n);
        if (n > 0)
            fallback = { texels[0], texels[1], texels[2] };
    } else {
        nd.count = 0;
        for (int k = children - 1; k >= 0; --k) { // the children's sums of omega d
            const Node& c = nodes_[std::size_t(first + k)];
            if (c.count == 0)
                continue;
            cx += double(c.omega.m[1]) + double(c.omega.m[0]) * c.centre.x;
            cy += double(c.omega.m[2]) + double(c.omega.m[0]) * c.centre.y;
            cz += double(c.omega.m[3]) + double(c.omega.m[0]) * c.centre.z;
            nd.count += c.count;
            fallback = c.centre;
        }
    }
    if (nd.count == 0) {
        nodes_[std::size_t(id)] = nd;
        return;
    }
    const double len = std::sqrt(cx * cx + cy * cy + cz * cz);
    nd.centre = len > 0 ? Vec3 { float(cx / len), float(cy / len), float(cz / len) } : fallback;
    const Vec3 o = nd.centre;
    // One scratch for every node (a node's sums are made after its
    // children's): no allocation per node.
    thread_local std::vector<Sums> sums;
    sums.assign(std::size_t(nc), Sums {});
    Sums om, ms;
    if (first < 0) {
        double min_cos = 1;
        for (int k = 0; k < n; ++k) {
            const float* t  = texels + std::size_t(k) * ts;
            const double dx = double(t[0]) - o.x, dy = double(t[1]) - o.y,
                         dz = double(t[2]) - o.z;
            double mono[35]; // the texel's monomials of d - centre, once for every sum
            monomials(dx, dy, dz, mono);
            for (int c = 0; c < nc; ++c)
                sums[std::size_t(c)].add(t[5 + c], mono, 20);
            om.add(t[3], mono, 35);
            ms.add(t[4], mono, 35);
            min_cos = std::min(min_cos, double(dot(o, { t[0], t[1], t[2] })));
        }
        rad = std::acos(std::clamp(min_cos, -1.0, 1.0));
    } else {
        for (int k = 0; k < children; ++k) {
            const int child = first + k;
            const Node& c   = nodes_[std::size_t(child)];
            if (c.count == 0)
                continue;
            const double dx = double(c.centre.x) - o.x, dy = double(c.centre.y) - o.y,
                         dz = double(c.centre.z) - o.z;
            for (int ch = 0; ch < nc; ++ch)
                sums[std::size_t(ch)].add_shifted(
                    radiance_[std::size_t(child) * std::size_t(nc) + std::size_t(ch)].m, dx, dy,
                    dz);
            float om4[35], ms4[35]; // the child's, up to the fourth
            std::copy_n(c.omega.m, 20, om4), std::copy_n(c.omega4, 15, om4 + 20);
            std::copy_n(c.mass, 10, ms4),
                std::copy_n(scratch[std::size_t(child)].mass3, 10, ms4 + 10);
            std::copy_n(c.mass4, 15, ms4 + 20);
            om.add_shifted(om4, dx, dy, dz, 35);
            ms.add_shifted(ms4, dx, dy, dz, 35);
            rad = std::max(rad, std::acos(std::clamp(double(dot(o, c.centre)), -1.0, 1.0))
                                    + scratch[std::size_t(child)].radius);
        }
    }
    for (int c = 0; c < nc; ++c)
        sums[std::size_t(c)].store(
            radiance_[std::size_t(id) * std::size_t(nc) + std::size_t(c)].m);
    om.store(nd.omega.m);
    ms.store(nd.mass, 10);
    for (int i = 0; i < 15; ++i)
        nd.omega4[i] = float(om.m[20 + i]), nd.mass4[i] = float(ms.m[20 + i]);
    nd.omega4[15] = nd.mass4[15] = 0;
    for (int i = 0; i < 10; ++i)
        scratch[std::size_t(id)].mass3[i] = float(ms.m[10 + i]);
    rad = std::min(pi, rad + 1e-5); // a margin for the float directions
    scratch[std::size_t(id)].radius = float(rad);
    nd.cos_r                        = float(std::cos(rad));
    nd.sin_r                        = float(std::sin(rad));
    nodes_[std::size_t(id)]         = nd;
}

// ---- The search for one lobe -------------------------------------------------

namespace {

using simd::d2;
using simd::f4;
using simd::load4;
using simd::total;

// The monomials of a lobe's axis r that turn a node's moments into sums:
// `first` the sums of m (c - c0)^p, p <= 3, c - c0 = r . (d - centre), in
// Moments' order; `fourth` the sum of m (c - c0)^4 from the fourth
// moments (the multinomial coefficients times r's monomials). In floats,
// four at a time, as the moments are.
struct AxisMonomials {
    f4 first[5];
    f4 fourth[4];
};

AxisMonomials axis_monomials(double rx, double ry, double rz)
{
    const double xx = rx * rx, yy = ry * ry, zz = rz * rz;
    const double mono[20] = {
        1,           rx,          ry,          rz,          xx,
        2 * rx * ry, 2 * rx * rz, yy,          2 * ry * rz, zz,
        xx * rx,     3 * xx * ry, 3 * xx * rz, 3 * rx * yy, 6 * rx * ry * rz,
        3 * rx * zz, yy * ry,     3 * yy * rz, 3 * ry * zz, zz * rz
    };
    double mono4[15];
    for (int q = 0; q < 15; ++q) {
        int count[3] = {};
        double p     = 1;
        for (int b = 0; b < 4; ++b)
            ++count[quads[q][b]], p *= (quads[q][b] == 0 ? rx : quads[q][b] == 1 ? ry : rz);
        static constexpr double factorial[5] = { 1, 1, 2, 6, 24 };
        mono4[q] = 24 / (factorial[count[0]] * factorial[count[1]] * factorial[count[2]]) * p;
    }
    AxisMonomials a;
    for (int i = 0; i < 20; ++i)
        a.first[i / 4][i % 4] = float(mono[i]);
    for (int q = 0; q < 16; ++q)
        a.fourth[q / 4][q % 4] = q < 15 ? float(mono4[q]) : 0.0f;
    return a;
}

// The cubic Taylor polynomial T of the weight about a node's centre
// integrated over the node is the sum of mom[i] * q[i], q[i] the monomial
// times T's coefficient of its degree (k: w's derivatives over the
// factorials); in floats (each product's rounding, 6e-8 of it, is far
// below the bounds).
struct TaylorWeights {
    f4 q[5];
};

TaylorWeights taylor_weights(const double (&k)[4], const AxisMonomials& a)
{
    const float k0 = float(k[0]), k1 = float(k[1]), k2 = float(k[2]), k3 = float(k[3]);
    TaylorWeights w;
    w.q[0] = f4 { k0, k1, k1, k1 } * a.first[0];
    w.q[1] = k2 * a.first[1];
    w.q[2] = f4 { k2, k2, k3, k3 } * a.first[2];
    w.q[3] = k3 * a.first[3];
    w.q[4] = k3 * a.first[4];
    return w;
}

double integrate(const float* mom, const TaylorWeights& w)
{
    const f4 s = (load4(mom) * w.q[0] + load4(mom + 4) * w.q[1])
                 + (load4(mom + 8) * w.q[2] + load4(mom + 12) * w.q[3])
                 + load4(mom + 16) * w.q[4];
    return total(s);
}

// A node's sum of m (c - c0)^4 from its fourth moments m4.
double fourth_power_sum(const float* m4, const AxisMonomials& a)
{
    const f4 s = (load4(m4) * a.fourth[0] + load4(m4 + 4) * a.fourth[1])
                 + (load4(m4 + 8) * a.fourth[2] + load4(m4 + 12) * a.fourth[3]);
    return std::max(0.0, total(s));
}

// A node under consideration: its approximations of the weight and mass
// sums and the bounds of their errors, and T's coefficients (the radiance
// is summed only over the nodes kept, at the end).
struct OpenNode {
    int node;
    float den, mass, e_den, e_sum;
    double k[4];
};

// The nodes that may be split, by the binary exponent of their bounds'
// share of the sphere's totals, each bucket a stack: the next split is
// within a factor of two of the largest bound (a heap's exact order cost
// more than the splits it saved).
constexpr int n_buckets = 128;

int share_bucket(float share)
{
    uint32_t bits; // share >= 0: its binary exponent, as frexp's, from its bits
    std::memcpy(&bits, &share, 4);
    return std::clamp(int(bits >> 23) - 126 + 120, 0, n_buckets - 1);
}

// A search's lists, kept per thread so that their memory is reused.
struct SearchLists {
    std::vector<int> open[n_buckets];
    std::vector<OpenNode> records; // every node looked at
    std::vector<int> kept;         // those kept whole, and at the end all
};

SearchLists& search_lists()
{
    thread_local SearchLists lists;
    return lists;
}

} // namespace

// Why the search's sums are within its bound. The tree of the input's
// texels (each image's quadtree, down to blocks of at most 8x8) holds per
// node its moments about its centre up to the third, of L omega per
// channel and of omega (each node is the input's own area average at that
// scale, with its exact solid angle and spread), its mass (omega * sum
// |L|), the fourth moments of omega and of the mass, and a cone bounding
// its texels' directions. Over a node wholly above the horizon GGX's
// weight w(c), c = r.l, is replaced by its cubic Taylor polynomial about
// the node's centre c0, which those moments integrate exactly. Every
// derivative of w is positive, so the remainder is >= 0, grows away from
// c0, and is at most K (c - c0)^4 with K = w(c0) / 24 + (w(cmax) -
// w(c0)) / 120 (w convex: under its chord above c0;
// GgxWeight::remainder_factor); over the node at most the smaller of its
// value at the cone's extreme cosines times the node's sum of m, and K
// times the node's sum of m (c - c0)^4, from its fourth moments (of omega,
// and of the mass for the radiance). A node whose cubic, integrated in
// floats, falls outside [w(cmin), w(cmax)] times its solid angle (a lobe
// far narrower than the node) is treated as one the horizon crosses: left
// out, at most w(its largest cosine) times its mass.
//
// One lobe's sum over the tree: the roots evaluated, then the node with
// the largest bound split until the bounds are within the tolerance.
template <class Weight> class LobeTree::Search {
public:
    Search(const LobeTree& tree, Vec3 r, const Weight& w)
        : t_(tree), w_(w), rx_(r.x), ry_(r.y), rz_(r.z), axis_(axis_monomials(rx_, ry_, rz_)),
          half_a2_((w.A + w.B) / 2), inv_mass_(tree.mass_total_ > 0 ? 1 / tree.mass_total_ : 0),
          inv_omega_(tree.omega_total_ > 0 ? 1 / tree.omega_total_ : 0), lists_(search_lists())
    {}
    [[gnu::always_inline]] void run(double tolerance, double* sum, double* wsum);

private:
    // All inlined into lobe(), the object a local there: its sums then stay
    // in registers (2-4% of a GGX map's time when they did not).
    [[gnu::always_inline]] void evaluate(const int* ids, int n, OpenNode* o, bool* ok) const;
    [[gnu::always_inline]] void consider(const int* ids, int n);
    [[gnu::always_inline]] void add_leaf(const Node& nd, double* sum);

    const LobeTree& t_;
    const Weight& w_;
    const double rx_, ry_, rz_;
    const AxisMonomials axis_;
    const double half_a2_, inv_mass_, inv_omega_;
    SearchLists& lists_;
    int top_    = -1; // no bucket above this is occupied
    double den_ = 0, mass_ = 0, err_sum_ = 0, err_den_ = 0;
};

// The remainder w - T is >= 0, grows away from c0, and is at most
// K (c - c0)^4 (GgxWeight::remainder_factor): over the node, at most the
// smaller of its value at the extreme cosines times the node's sum of m
// and K times its sum of m (c - c0)^4 (by its fourth moments). Up to four
// nodes at once (a split's children): one node's bounds are a chain of
// dependent roots and divisions, and four of them side by side in loops of
// fixed length run in parallel. ok[l] false: an empty node, or one wholly
// below the horizon.
template <class Weight>
inline void LobeTree::Search<Weight>::evaluate(const int* ids, int n, OpenNode* o,
                                               bool* ok) const
{
    const Node* nd[4];
    double ca[4], cmax[4], cmin[4], wd[4][4], gap[4], K[4], top[4], bottom[4];
    for (int l = 0; l < 4; ++l) {
        nd[l] = &t_.nodes_[std::size_t(ids[std::min(l, n - 1)])];
        ca[l] =
            std::clamp(rx_ * nd[l]->centre.x + ry_ * nd[l]->centre.y + rz_ * nd[l]->centre.z,
                       -1.0, 1.0);
    }
    for (int l = 0; l < 4; ++l) {
        const double cr = nd[l]->cos_r, sr = nd[l]->sin_r;
        const double sa = std::sqrt(1 - ca[l] * ca[l]);
        cmax[l]         = ca[l] >= cr ? 1.0 : ca[l] * cr + sa * sr;
        cmin[l]         = ca[l] <= -cr ? -1.0 : ca[l] * cr - sa * sr;
    }
    // (For every lane, used or not: the weight is finite on [-1, 1].)
    for (int l = 0; l < 4; ++l)
        w_.taylor_and_remainder(ca[l], cmin[l], cmax[l], wd[l], &gap[l], &K[l], &top[l],
                                &bottom[l]);
    for (int l = 0; l < n; ++l) {
        ok[l] = nd[l]->count > 0 && cmax[l] > 0;
        if (!ok[l])
            continue;
        OpenNode& x = o[l];
        x.node      = ids[l];
        if (cmin[l] <= 0) { // the horizon crosses it: left out, at most this much
            x.den = x.mass = 0;
            x.e_sum        = float(top[l] * nd[l]->mass[0]);
            x.e_den        = float(top[l] * nd[l]->omega.m[0]);
            continue;
        }
        x.k[0] = wd[l][0], x.k[1] = wd[l][1], x.k[2] = wd[l][2] / 2, x.k[3] = wd[l][3] / 6;
        const TaylorWeights q = taylor_weights(x.k, axis_);
        const float* m        = nd[l]->omega.m;
        const double den      = integrate(m, q);
        const float* ms       = nd[l]->mass;
        // T's integral in floats near a lobe far narrower than the node
        // (huge coefficients, moments about the centre in floats) can fall
        // outside what any integral of w can be, [w(cmin), w(cmax)] times
        // the node's omega, with bounds that round to 0: such a node is left
        // out and split as one the horizon crosses.
        if (!(den >= bottom[l] * m[0] * (1 - 1e-3) && den <= top[l] * m[0] * (1 + 1e-3))) {
            x.den = x.mass = 0;
            x.e_sum        = float(top[l] * nd[l]->mass[0]);
            x.e_den        = float(top[l] * m[0]);
            continue;
        }
        x.den   = float(den);
        x.e_den = float(std::min(gap[l] * m[0], K[l] * fourth_power_sum(nd[l]->omega4, axis_)));
        x.mass  = float(den * ms[0] / m[0]); // at the node's mean radiance
        x.e_sum = float(std::min(gap[l] * ms[0], K[l] * fourth_power_sum(nd[l]->mass4, axis_)));
    }
    lobe_visits += std::size_t(n);
}

// Up to four nodes (the roots, or a split's children) evaluated and filed.
template <class Weight> inline void LobeTree::Search<Weight>::consider(const int* ids, int n)
{
    OpenNode o[4];
    bool ok[4];
    evaluate(ids, n, o, ok);
    for (int l = 0; l < n; ++l) {
        if (!ok[l])
            continue;
        den_ += o[l].den, mass_ += o[l].mass, err_sum_ += o[l].e_sum, err_den_ += o[l].e_den;
        const float share = float(o[l].e_sum * inv_mass_ + o[l].e_den * inv_omega_);
        lists_.records.push_back(o[l]);
        if (share > 0) {
            const Node& nd = t_.nodes_[std::size_t(o[l].node)];
            if (nd.first >= 0) // likely to be split: its children's memory
                __builtin_prefetch(&t_.nodes_[std::size_t(nd.first)]);
            const int b = share_bucket(share);
            lists_.open[b].push_back(int(lists_.records.size()) - 1);
            top_ = std::max(top_, b);
        } else {
            lists_.kept.push_back(int(lists_.records.size()) - 1); // exact as it is
        }
    }
}

// A leaf split: its texels one by one, four side by side: c and w in double
// pairs (near a narrow lobe's peak 1 - c sets w's scale, and
// q = ((1 - c) + alpha^2 (1 + c)) / 2 does not cancel where A + B c would),
// the products and sums in floats.
template <class Weight>
inline void LobeTree::Search<Weight>::add_leaf(const Node& nd, double* sum)
{
    const int nc                           = t_.channels_;
    const float* g                         = &t_.geometry_[4 * nd.texel_at];
    const int n                            = nd.w * nd.h;
    static const float zeros[max_channels] = {};
    f4 acc[max_channels + 2]               = {}; // per channel, then the weight and the mass
    for (int k0 = 0; k0 < n; k0 += 4) {
        f4 cx, cy, cz, om;
        const float* v[4];
        for (int j = 0; j < 4; ++j) {
            const int k   = k0 + j;
            const bool in = k < n && g[4 * k + 3] != 0;
            lobe_visits += in, lobe_texels += in;
            const float* t = in ? g + 4 * k : zeros;
            cx[j] = t[0], cy[j] = t[1], cz[j] = t[2], om[j] = t[3];
            v[j] = in ? t_.env_->value(nd.image, nd.x0 + k % nd.w, nd.y0 + k / nd.w) : zeros;
        }
        f4 wo;
        for (int p = 0; p < 4; p += 2) { // c in double: 1 - c is w's scale near the peak
            const d2 x = { cx[p], cx[p + 1] }, y = { cy[p], cy[p + 1] },
                     z = { cz[p], cz[p + 1] };
            const d2 c = rx_ * x + ry_ * y + rz_ * z;
            const d2 q = 0.5 * (1.0 - c) + half_a2_ * (1.0 + c);
            const d2 u = c > 0.0 ? w_.k * c / (q * q) : 0.0 * c;
            wo[p] = float(u[0]), wo[p + 1] = float(u[1]);
        }
        wo *= om;
        f4 absum = {};
        for (int ch = 0; ch < nc; ++ch) {
            f4 x;
            for (int j = 0; j < 4; ++j)
                x[j] = v[j][ch];
            acc[ch] += wo * x;
            absum += x < 0.0f ? -x : x;
        }
        acc[nc] += wo, acc[nc + 1] += wo * absum;
    }
    for (int ch = 0; ch < nc; ++ch)
        sum[ch] += total(acc[ch]);
    den_ += total(acc[nc]), mass_ += total(acc[nc + 1]);
}

template <class Weight>
inline void LobeTree::Search<Weight>::run(double tolerance, double* sum, double* wsum)
{
    const int nc = t_.channels_;
    lobe_visits = lobe_texels = 0;
    lists_.records.clear(), lists_.kept.clear();
    std::fill_n(sum, nc, 0.0);
    const std::vector<int>& roots = t_.roots_;
    for (std::size_t i = 0; i < roots.size(); i += 4)
        consider(&roots[i], int(std::min<std::size_t>(4, roots.size() - i)));
    const double mean = t_.omega_total_ > 0 ? t_.mass_total_ / t_.omega_total_ : 0;
    auto& open        = lists_.open;
    for (;;) {
        while (top_ >= 0 && open[top_].empty())
            --top_;
        if (top_ < 0
            || (err_sum_ <= tolerance * std::max(mass_, 1e-3 * mean * den_)
                && err_den_ <= tolerance * den_))
            break;
        const OpenNode o = lists_.records[std::size_t(open[top_].back())];
        open[top_].pop_back();
        den_ -= o.den, mass_ -= o.mass, err_sum_ -= o.e_sum, err_den_ -= o.e_den;
        const Node& nd = t_.nodes_[std::size_t(o.node)];
        if (nd.first >= 0) {
            const int ids[4] = { nd.first, nd.first + 1, nd.first + 2, nd.first + 3 };
            consider(ids, nd.children);
        } else {
            add_leaf(nd, sum);
        }
    }
    // The radiance over the nodes kept (those the horizon crosses add 0).
    for (int b = 0; b <= top_; ++b) {
        lists_.kept.insert(lists_.kept.end(), open[b].begin(), open[b].end());
        open[b].clear();
    }
    for (int at : lists_.kept) {
        const OpenNode& o = lists_.records[std::size_t(at)];
        if (o.den == 0)
            continue;
        const TaylorWeights q = taylor_weights(o.k, axis_);
        const Moments* rm     = &t_.radiance_[std::size_t(o.node) * std::size_t(nc)];
        for (int c = 0; c < nc; ++c)
            sum[c] += integrate(rm[c].m, q);
    }
    *wsum = den_;
}

template <class Weight>
void LobeTree::lobe(Vec3 r, const Weight& w, double tolerance, double* sum, double* wsum) const
{
    Search<Weight>(*this, r, w).run(tolerance, sum, wsum);
}

void LobeTree::ggx(Vec3 r, double alpha, double tolerance, double* out) const
{
    double wsum;
    lobe(r, GgxWeight(alpha), tolerance, out, &wsum);
    for (int c = 0; c < channels_; ++c)
        out[c] = wsum > 0 ? out[c] / wsum : 0;
}

void LobeTree::irradiance(Vec3 n, double tolerance, double* out) const
{
    double wsum;
    lobe(n, GgxWeight(1.0), tolerance, out, &wsum); // sum of L omega max(0, c) / pi
    for (int c = 0; c < channels_; ++c)
        out[c] *= pi;
}

} // namespace texkit::env
