// The exact convolution, texel by texel: see texkit/algo/ibl/irradiance.h.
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

namespace texkit::env {

// ---- Exact convolution -------------------------------------------------------

ExactIrradiance::ExactIrradiance(const Environment& env) : channels_(env.channels())
{
    const int nc = channels_;
    // The nodes, each image's quadtree split depth first: a node's texels
    // are one stretch of the slots, placed by the images' sizes alone (so
    // the leaves fill in parallel, the same for any thread count).
    struct Rect {
        int image, x0, y0, x1, y1;
    };
    std::vector<Rect> rects;
    std::vector<int> leaves;
    std::size_t at = 0;
    auto split     = [&](auto&& self, int id) -> void {
        const Rect r = rects[std::size_t(id)];
        const int w = r.x1 - r.x0, h = r.y1 - r.y0;
        blocks_[std::size_t(id)].begin = at;
        if (w <= leaf && h <= leaf) {
            at += std::size_t(w) * std::size_t(h);
            blocks_[std::size_t(id)].end = at;
            leaves.push_back(id);
            return;
        }
        const int xs[3] = { r.x0, w > leaf ? r.x0 + w / 2 : r.x1, r.x1 };
        const int ys[3] = { r.y0, h > leaf ? r.y0 + h / 2 : r.y1, r.y1 };
        const int first = int(blocks_.size());
        for (int j = 0; j < 2; ++j)
            for (int i = 0; i < 2; ++i)
                if (xs[i] < xs[i + 1] && ys[j] < ys[j + 1]) {
                    rects.push_back({ r.image, xs[i], ys[j], xs[i + 1], ys[j + 1] });
                    blocks_.emplace_back();
                }
        const int children                = int(blocks_.size()) - first;
        blocks_[std::size_t(id)].first    = first;
        blocks_[std::size_t(id)].children = children;
        for (int k = first; k < first + children; ++k) // (blocks_ grows meanwhile)
            self(self, k);
        blocks_[std::size_t(id)].end = at;
    };
    for (int i = 0; i < env.images(); ++i) {
        roots_.push_back(int(blocks_.size()));
        rects.push_back({ i, 0, 0, env.image_width(i), env.image_height(i) });
        blocks_.emplace_back();
        split(split, roots_.back());
    }
    const std::size_t total = at, nodes = blocks_.size();
    // (Not zeroed here: each slot is written by its leaf's task.)
    dirs_.reset(new float[3 * total]);
    omegas_.reset(new double[total]);
    weights_.reset(new double[total * std::size_t(nc)]);
    moments_.assign(nodes * 3 * std::size_t(nc), 0.0);
    std::vector<double> csum(nodes * 3, 0.0); // omega w, for the centres
    // The leaves, their texels and sums; a leaf's cone from its texels.
    parallel_for(0, int64_t(leaves.size()), [&](int64_t k0, int64_t k1) {
        for (int64_t k = k0; k < k1; ++k) {
            const int id  = leaves[std::size_t(k)];
            const Rect& p = rects[std::size_t(id)];
            Block& blk    = blocks_[std::size_t(id)];
            double* m     = &moments_[std::size_t(id) * 3 * std::size_t(nc)];
            double* cs    = &csum[std::size_t(id) * 3];
            std::size_t j = blk.begin;
            for (int y = p.y0; y < p.y1; ++y)
                for (int x = p.x0; x < p.x1; ++x, ++j) {
                    Environment::Texel t = env.texel(p.image, x, y);
                    if (t.omega == 0) { // (outside a probe's disc: adds nothing)
                        std::fill_n(&dirs_[3 * j], 3, 0.0f);
                        omegas_[j] = 0;
                        std::fill_n(&weights_[j * std::size_t(nc)], nc, 0.0);
                        continue;
                    }
                    blk.empty    = false;
                    dirs_[3 * j] = t.dir.x, dirs_[3 * j + 1] = t.dir.y,
                              dirs_[3 * j + 2] = t.dir.z;
                    omegas_[j]                 = t.omega;
                    for (int c = 0; c < nc; ++c) {
                        double wt                                      = t.omega * t.value[c];
                        weights_[j * std::size_t(nc) + std::size_t(c)] = wt;
                        m[3 * c] += wt * t.dir.x;
                        m[3 * c + 1] += wt * t.dir.y;
                        m[3 * c + 2] += wt * t.dir.z;
                    }
                    cs[0] += t.omega * t.dir.x;
                    cs[1] += t.omega * t.dir.y;
                    cs[2] += t.omega * t.dir.z;
                }
            if (blk.empty)
                continue;
            blk.centre    = normalize(Vec3 { float(cs[0]), float(cs[1]), float(cs[2]) });
            float min_cos = 1;
            for (std::size_t i = blk.begin; i < blk.end; ++i)
                if (omegas_[i] != 0)
                    min_cos = std::min(min_cos, dot(direction(i), blk.centre));
            min_cos        = std::max(-1.0f, std::min(1.0f, min_cos));
            blk.sin_radius = std::sqrt(1 - min_cos * min_cos) + 1e-5f;
            blk.radius     = std::asin(std::min(1.0f, blk.sin_radius));
            if (min_cos < 0) // wider than a hemisphere: never wholly above or below
                blk.sin_radius = 2;
        }
    });
    // The other nodes from their children (which come after them): the
    // sums added up, the cone around the children's cones.
    for (std::size_t id = nodes; id-- > 0;) {
        Block& blk = blocks_[id];
        if (blk.first < 0)
            continue;
        double* m  = &moments_[id * 3 * std::size_t(nc)];
        double* cs = &csum[id * 3];
        for (int k = blk.first; k < blk.first + blk.children; ++k) {
            if (blocks_[std::size_t(k)].empty)
                continue;
            blk.empty = false;
            for (int i = 0; i < 3 * nc; ++i)
                m[i] += moments_[std::size_t(k) * 3 * std::size_t(nc) + std::size_t(i)];
            for (int i = 0; i < 3; ++i)
                cs[i] += csum[std::size_t(k) * 3 + std::size_t(i)];
        }
        if (blk.empty)
            continue;
        blk.centre = normalize(Vec3 { float(cs[0]), float(cs[1]), float(cs[2]) });
        double rad = 0;
        for (int k = blk.first; k < blk.first + blk.children; ++k) {
            const Block& child = blocks_[std::size_t(k)];
            if (!child.empty)
                rad = std::max(rad, std::acos(std::clamp(double(dot(blk.centre, child.centre)),
                                                         -1.0, 1.0))
                                        + child.radius + 1e-6);
        }
        blk.radius     = float(std::min(pi, rad));
        blk.sin_radius = rad >= pi / 2 ? 2.0f : float(std::sin(rad)) + 1e-5f;
    }
}

// The sums are kept in locals: out may alias nothing, but the compiler
// cannot know.
template <int NC> void ExactIrradiance::irradiance_fixed(Vec3 n, double* out) const
{
    const int nc             = NC > 0 ? NC : channels_;
    double acc[max_channels] = {};
    const double nx = n.x, ny = n.y, nz = n.z;
    int stack[256], sp = 0; // (depth <= 32 levels, at most 4 children each)
    for (int root : roots_)
        stack[sp++] = root;
    while (sp > 0) {
        const int id     = stack[--sp];
        const Block& blk = blocks_[std::size_t(id)];
        if (blk.empty)
            continue;
        const float t = dot(n, blk.centre);
        if (t >= blk.sin_radius) { // all above the horizon: linear
            const double* m = &moments_[std::size_t(id) * 3 * std::size_t(nc)];
            for (int c = 0; c < nc; ++c)
                acc[c] += nx * m[3 * c] + ny * m[3 * c + 1] + nz * m[3 * c + 2];
        } else if (t > -blk.sin_radius) { // the horizon crosses it
            if (blk.first >= 0) {
                for (int k = blk.first; k < blk.first + blk.children; ++k)
                    stack[sp++] = k;
                continue;
            }
            for (std::size_t k = blk.begin; k < blk.end; ++k) {
                const Vec3 d        = direction(k);
                const double cosine = nx * d.x + ny * d.y + nz * d.z;
                if (cosine <= 0)
                    continue;
                const double* wt = &weights_[k * std::size_t(nc)];
                for (int c = 0; c < nc; ++c)
                    acc[c] += cosine * wt[c];
            }
        }
    }
    std::copy_n(acc, nc, out);
}

void ExactIrradiance::irradiance(Vec3 n, double* out) const
{
    with_channels(channels_,
                  [&](auto fixed) { irradiance_fixed<decltype(fixed)::value>(n, out); });
}

// Sums weight(r.w) L omega (into sum) and weight(r.w) omega (into *wsum)
// over the texels above the horizon of r, skipping nodes whose largest
// possible cosine gives less than 1e-12 of weight(1) (weight grows with the
// cosine).
template <class Weight>
void ExactIrradiance::lobe_sum(Vec3 r, Weight weight, double* sum, double* wsum) const
{
    const int nc = channels_;
    for (int c = 0; c < nc; ++c)
        sum[c] = 0;
    *wsum                   = 0;
    const double negligible = 1e-12 * weight(1.0);
    int stack[256], sp = 0;
    for (int root : roots_)
        stack[sp++] = root;
    while (sp > 0) {
        const Block& blk = blocks_[std::size_t(stack[--sp])];
        if (blk.empty)
            continue;
        if (blk.sin_radius < 1) {
            double a   = std::acos(std::max(-1.0f, std::min(1.0f, dot(r, blk.centre))));
            double rad = blk.radius;
            if (a - rad > pi / 2 || weight(std::cos(std::max(0.0, a - rad))) < negligible)
                continue;
        }
        if (blk.first >= 0) {
            for (int k = blk.first; k < blk.first + blk.children; ++k)
                stack[sp++] = k;
            continue;
        }
        for (std::size_t k = blk.begin; k < blk.end; ++k) {
            const Vec3 d  = direction(k);
            double cosine = double(r.x) * d.x + double(r.y) * d.y + double(r.z) * d.z;
            if (cosine <= 0)
                continue;
            double w         = weight(cosine);
            const double* wt = &weights_[k * nc];
            for (int c = 0; c < nc; ++c)
                sum[c] += w * wt[c];
            *wsum += w * omegas_[k];
        }
    }
}

void ExactIrradiance::phong(Vec3 r, double e, double* out) const
{
    double wsum;
    lobe_sum(
        r, [e](double c) { return std::pow(c, e); }, out, &wsum);
}

void ExactIrradiance::ggx(Vec3 r, double alpha, double* out) const
{
    // Weight of a direction at cosine c from r: c * D(h), (n.h)^2 = (1+c)/2.
    const double a2 = alpha * alpha;
    double wsum;
    lobe_sum(
        r,
        [a2](double c) {
            double nh2 = 0.5 * (1 + c), q = nh2 * (a2 - 1) + 1;
            return c * a2 / (pi * q * q);
        },
        out, &wsum);
    for (int c = 0; c < channels_; ++c)
        out[c] = wsum > 0 ? out[c] / wsum : 0;
}

} // namespace texkit::env
