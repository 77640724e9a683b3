// Directions for the environment-map tests: random unit vectors (fixed
// seed) and the angle between two.
#pragma once

#include <cmath>
#include <random>
#include <vector>

#include "texkit/algo/env/envmap.h"

namespace texkit_test {

using texkit::env::Vec3;

inline std::vector<Vec3> random_directions(int n, unsigned seed = 7)
{
    std::mt19937 rng(seed);
    std::normal_distribution<float> g;
    std::vector<Vec3> v;
    while (int(v.size()) < n) {
        Vec3 d { g(rng), g(rng), g(rng) };
        if (length(d) > 1e-3f)
            v.push_back(normalize(d));
    }
    return v;
}

// atan2(|a x b|, a . b): accurate for small angles, where acos is not.
inline float angle_between(Vec3 a, Vec3 b)
{
    Vec3 c { a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x };
    return std::atan2(length(c), dot(a, b));
}

} // namespace texkit_test
