// A GGX chain and a real-time renderer's lighting set; see
// texkit/algo/ibl/lighting.h.
#include "texkit/algo/ibl/lighting.h"

#include <algorithm>
#include <memory>

#include "texkit/core/limits.h"
#include "texkit/core/math.h"

namespace texkit::env {

std::vector<std::vector<Image>> ggx_chain(const Environment& env, const Image& proto,
                                          const GgxChainSpec& spec, const GgxAt& ggx,
                                          const Progress& progress)
{
    const int n  = int(spec.sizes.size());
    const int nc = proto.channels;
    // Each level's share of the bar: its texels times what each costs.
    std::vector<double> cost(std::size_t(n) + 1, 0);
    for (int k = 0; k < n; ++k) {
        const double t =
            double(spec.sizes[std::size_t(k)].first) * spec.sizes[std::size_t(k)].second;
        cost[std::size_t(k) + 1] =
            cost[std::size_t(k)] + t * (k == 0 ? 16 : spec.ggx_texel_cost);
    }
    std::vector<std::vector<Image>> levels;
    for (int k = 0; k < n; ++k) {
        const int w = spec.sizes[std::size_t(k)].first, h = spec.sizes[std::size_t(k)].second;
        const Progress level_progress = part(progress, cost[std::size_t(k)] / cost.back(),
                                             cost[std::size_t(k) + 1] / cost.back());
        if (k == 0) {
            if (spec.layout == Layout::latlong)
                levels.push_back(
                    { render_latlong(env, spec.level0_convention, Projection::equirect, w, h, 0,
                                     level_progress) });
            else
                levels.push_back(render_cube(env, spec.convention, w, 0, level_progress));
            continue;
        }
        const double roughness = spec.roughness[std::size_t(k)];
        levels.push_back(evaluate_map(proto, spec.layout, spec.convention, w, h, level_progress,
                                      [&](Vec3 r, float* px) {
                                          double v[max_channels];
                                          ggx(r, roughness, v);
                                          for (int c = 0; c < nc; ++c)
                                              px[c] = float(v[c]);
                                      }));
    }
    return levels;
}

Image lighting_proto(Image proto)
{
    proto.alpha_channel = -1; // every channel is convolved alike
    if (proto.channel_names.size() != std::size_t(proto.channels))
        proto.channel_names = default_channel_names(proto.channels);
    return proto;
}

LightingSet make_lighting_set(const Environment& env, const LightingSpec& spec,
                              const Progress& progress)
{
    LightingSet set;
    const Image proto = lighting_proto(env.proto());
    const int nc      = proto.channels;
    const auto tree   = std::make_unique<const LobeTree>(env);
    const GgxAt ggx   = [&](Vec3 r, double roughness, double* out) {
        tree->ggx(r, roughness * roughness, spec.tolerance, out);
    };
    GgxChainSpec chain;
    chain.layout      = Layout::vstrip;
    chain.convention  = spec.convention;
    chain.sizes       = spec.sizes;
    const int n       = int(spec.sizes.size());
    auto roughness_of = [&](RoughnessMapping m) {
        std::vector<float> r;
        for (int k = 0; k < n; ++k)
            r.push_back(float(level_roughness(m, k, n, spec.sizes[std::size_t(k)].first)));
        return r;
    };
    const bool again = spec.linear_chain && spec.mapping != RoughnessMapping::linear;
    chain.roughness = set.roughness = roughness_of(spec.mapping);
    set.specular = ggx_chain(env, proto, chain, ggx, part(progress, 0, again ? 0.45 : 0.85));
    if (again) {
        chain.roughness     = roughness_of(RoughnessMapping::linear);
        set.specular_linear = ggx_chain(env, proto, chain, ggx, part(progress, 0.45, 0.85));
    } else if (spec.linear_chain) {
        set.specular_linear = set.specular;
    }
    // The irradiance over pi, and the SH.
    std::unique_ptr<ExactIrradiance> exact;
    const bool by_tree = env.texels() > 2048 * 1024;
    if (!by_tree)
        exact = std::make_unique<ExactIrradiance>(env);
    set.irradiance =
        evaluate_map(proto, Layout::vstrip, spec.convention, spec.irradiance_size,
                     spec.irradiance_size, part(progress, 0.85, 1), [&](Vec3 d, float* px) {
                         double v[max_channels];
                         if (by_tree)
                             tree->irradiance(d, 1e-3, v);
                         else
                             exact->irradiance(d, v);
                         for (int c = 0; c < nc; ++c)
                             px[c] = float(v[c] * (1 / pi));
                     });
    set.sh = project_sh(env, spec.sh_order);
    if (spec.sh_window_auto) {
        set.sh_window = auto_sh_window(set.sh);
        window_sh(set.sh, set.sh_window);
    } else if (spec.sh_window > 0) {
        window_sh(set.sh, spec.sh_window);
    }
    return set;
}

namespace {

// A lat-long environment of w x w/2 texels, each f(direction, its channels
// as doubles).
template <class F>
Environment made_latlong(const Environment& e, int w, const std::string& name, F f)
{
    std::vector<Image> map = evaluate_map(e.proto(), Layout::latlong, Convention::openexr, w,
                                          w / 2, {}, [&](Vec3 d, float* px) {
                                              double v[max_channels];
                                              f(d, v);
                                              for (int c = 0; c < e.channels(); ++c)
                                                  px[c] = float(v[c]);
                                          });
    return Environment(std::move(map), Layout::latlong, Convention::openexr,
                       Projection::equirect, name);
}

} // namespace

Environment irradiance_latlong(const Environment& env, int width)
{
    ExactIrradiance exact(env);
    return made_latlong(env, width, "irradiance", [&](Vec3 d, double* v) {
        exact.irradiance(d, v);
        for (int c = 0; c < env.channels(); ++c)
            v[c] /= pi;
    });
}

Environment ggx_latlong(const Environment& env, double roughness, double tolerance)
{
    const double alpha = roughness * roughness;
    const int w        = int(std::clamp(8 * pi / alpha, 64.0, 512.0)) & ~1;
    LobeTree tree(env);
    return made_latlong(env, w, "ggx",
                        [&](Vec3 d, double* v) { tree.ggx(d, alpha, tolerance, v); });
}

} // namespace texkit::env
