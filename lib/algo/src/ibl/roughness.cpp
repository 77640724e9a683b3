#include "texkit/algo/ibl/roughness.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace texkit::env {

namespace {

// three.js's roughnessToMip, its constants as published: log2 of the face
// size of the level it reads (m < 4: three.js's extra 16^2 blur levels).
double threejs_roughness_to_mip(double r)
{
    const double r0 = 1.0, m0 = -2.0, r1 = 0.8, m1 = -1.0, r4 = 0.4, m4 = 2.0, r5 = 0.305,
                 m5 = 3.0, r6 = 0.21, m6 = 4.0;
    if (r >= r1)
        return (r0 - r) * (m1 - m0) / (r0 - r1) + m0;
    if (r >= r4)
        return (r1 - r) * (m4 - m1) / (r1 - r4) + m1;
    if (r >= r5)
        return (r4 - r) * (m5 - m4) / (r4 - r5) + m4;
    if (r >= r6)
        return (r5 - r) * (m6 - m5) / (r5 - r6) + m5;
    return -2.0 * std::log2(1.16 * r);
}

} // namespace

double threejs_mip_roughness(double m)
{
    // roughnessToMip decreases from +inf (r -> 0) to -2 (r = 1), with a
    // step down from 4.07 to 4 at r = 0.21: bisect, keeping the end that
    // reads back at or below m (r = 0.21 for m = 4).
    if (m <= -2)
        return 1;
    double lo = 1e-6, hi = 1;
    for (int it = 0; it < 60; ++it) {
        const double mid                              = 0.5 * (lo + hi);
        (threejs_roughness_to_mip(mid) > m ? lo : hi) = mid;
    }
    return hi;
}

std::string roughness_text(const std::vector<double>& roughness)
{
    std::string list;
    for (double r : roughness) {
        char text[24];
        std::snprintf(text, sizeof text, "%s%g", list.empty() ? "" : " ", r);
        list += text;
    }
    return list;
}

double level_roughness(RoughnessMapping mapping, int k, int n, int face_size)
{
    if (k <= 0)
        return 0;
    const double t = n > 1 ? std::min(1.0, double(k) / (n - 1)) : 1.0;
    const double m = std::log2(double(std::max(1, face_size)));
    switch (mapping) {
    case RoughnessMapping::linear: return t;
    case RoughnessMapping::filament: return 1 - std::sqrt(1 - t);
    case RoughnessMapping::unreal: return std::min(1.0, std::exp2((1 - m) / 1.2));
    case RoughnessMapping::threejs: return threejs_mip_roughness(m);
    }
    return t;
}

double consumer_level(RoughnessMapping mapping, double r, int n)
{
    switch (mapping) {
    case RoughnessMapping::linear: return r * (n - 1);
    case RoughnessMapping::filament: return (n - 1) * r * (2 - r);
    case RoughnessMapping::threejs: return threejs_roughness_to_mip(r);
    case RoughnessMapping::unreal: // ComputeReflectionCaptureMipFromRoughness: a mip index
        return (n - 1) - (1 - 1.2 * std::log2(std::max(r, 0.001)));
    }
    return 0;
}

} // namespace texkit::env
