// Each consumer's roughness for a level, against values worked from its
// published formula by hand, and back through the consumer's own
// roughness-to-level function (consumer_level, each shader's formula).
#include <cmath>

#include <gtest/gtest.h>

#include "texkit/algo/ibl/roughness.h"

using namespace texkit::env;

TEST(RoughnessMapping, ValuesFromEachConsumersFormula)
{
    // linear: k / (n - 1).
    EXPECT_DOUBLE_EQ(level_roughness(RoughnessMapping::linear, 2, 5, 64), 0.5);
    // Filament: cmgen prints level 1 of 3 at perceptual roughness 0.293.
    EXPECT_NEAR(level_roughness(RoughnessMapping::filament, 1, 3, 32), 1 - std::sqrt(0.5),
                1e-12);
    EXPECT_NEAR(level_roughness(RoughnessMapping::filament, 1, 3, 32), 0.293, 5e-4);
    EXPECT_DOUBLE_EQ(level_roughness(RoughnessMapping::filament, 4, 5, 16), 1.0);
    // Unreal: 2^((1 - log2 size) / 1.2): 128 -> 2^-5, 16 -> 2^(-3 / 1.2).
    EXPECT_NEAR(level_roughness(RoughnessMapping::unreal, 1, 8, 128), 0.03125, 1e-12);
    EXPECT_NEAR(level_roughness(RoughnessMapping::unreal, 4, 8, 16), std::exp2(-3 / 1.2),
                1e-12);
    EXPECT_DOUBLE_EQ(level_roughness(RoughnessMapping::unreal, 7, 8, 2), 1.0);
    EXPECT_DOUBLE_EQ(level_roughness(RoughnessMapping::unreal, 8, 9, 1), 1.0); // 1.78, capped
    // three.js: faces of 32 -> 2^-2.5 / 1.16; 16 -> 0.21; 8 -> 0.305; 4 -> 0.4;
    // 2 (m = 1) -> 0.8 - 2 (0.4 / 3); 1 (m = 0) -> 0.8 - 0.4 / 3.
    EXPECT_NEAR(level_roughness(RoughnessMapping::threejs, 1, 4, 32), std::exp2(-2.5) / 1.16,
                1e-9);
    EXPECT_NEAR(level_roughness(RoughnessMapping::threejs, 1, 4, 16), 0.21, 1e-9);
    EXPECT_NEAR(level_roughness(RoughnessMapping::threejs, 2, 4, 8), 0.305, 1e-9);
    EXPECT_NEAR(level_roughness(RoughnessMapping::threejs, 3, 4, 4), 0.4, 1e-9);
    EXPECT_NEAR(level_roughness(RoughnessMapping::threejs, 4, 6, 2), 0.8 - 2 * 0.4 / 3, 1e-9);
    EXPECT_NEAR(level_roughness(RoughnessMapping::threejs, 5, 6, 1), 0.8 - 0.4 / 3, 1e-9);
    // Level 0 is the environment in every mapping.
    for (auto m : { RoughnessMapping::linear, RoughnessMapping::filament,
                    RoughnessMapping::threejs, RoughnessMapping::unreal })
        EXPECT_EQ(level_roughness(m, 0, 6, 256), 0.0);
}

TEST(RoughnessMapping, TheConsumersShaderReadsTheLevelBack)
{
    // A 256^2 chain to 1x1: level k has face 2^(8-k).
    const int n = 9;
    for (int k = 1; k < n; ++k) {
        const int face = 1 << (8 - k);
        double r       = level_roughness(RoughnessMapping::linear, k, n, face);
        EXPECT_NEAR(consumer_level(RoughnessMapping::linear, r, n), k, 1e-9);
        r = level_roughness(RoughnessMapping::filament, k, n, face);
        EXPECT_NEAR(consumer_level(RoughnessMapping::filament, r, n), k, 1e-9) << k;
        r = level_roughness(RoughnessMapping::threejs, k, n, face);
        EXPECT_NEAR(consumer_level(RoughnessMapping::threejs, r, n), 8 - k, 1e-9) << k;
        r = level_roughness(RoughnessMapping::unreal, k, n, face);
        if (r < 1) // the 2x2 and 1x1 levels are capped at roughness 1
            EXPECT_NEAR(consumer_level(RoughnessMapping::unreal, r, n), k, 1e-9) << k;
    }
}
