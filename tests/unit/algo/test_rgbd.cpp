// RGBD (glTF EXT_lights_image_based, Babylon.js): what an 8-bit write keeps
// decodes back to the colour within the encoding's own step.
#include <cmath>

#include <gtest/gtest.h>

#include "texkit/algo/ibl/rgbd.h"

using namespace texkit;

TEST(Rgbd, RoundTripsWithinItsStepAndStoresWholeBytes)
{
    // Colours from 1e-3 to 250, bright and dim channels together.
    Image in(64, 4, 3);
    for (int x = 0; x < 64; ++x)
        for (int y = 0; y < 4; ++y) {
            const float v = float(1e-3 * std::pow(250e3, x / 63.0));
            float* p      = in.at(x, y);
            p[0] = v, p[1] = v * (0.25f + 0.25f * float(y)), p[2] = v * 0.05f;
        }
    Image e = rgbd_encode(in), d = rgbd_decode(e);
    ASSERT_EQ(e.channels, 4);
    for (int y = 0; y < 4; ++y)
        for (int x = 0; x < 64; ++x) {
            const float* q = e.at(x, y);
            for (int c = 0; c < 4; ++c) // 8-bit exact
                EXPECT_FLOAT_EQ(q[c] * 255, std::round(q[c] * 255));
            // D: 255 / max, floored, over 255 (1 at most).
            const double m = in.at(x, y)[0];
            EXPECT_NEAR(q[3], std::min(255.0, std::floor(255 / m)) / 255, 1e-7);
            // Half an 8-bit step of the gamma value g is, in linear terms,
            // 2.2 g^1.2 (0.5 / 255) / D: relative to the brightest channel
            // 1.1 / 255 / g (D's floor keeps m D above 1/2 for m from 1 to
            // 255), and no more than that in absolute terms for the dimmer
            // ones.
            const double tol = 1.1 / 255 / q[0] * 1.01;
            EXPECT_NEAR(d.at(x, y)[0], m, m * tol) << x;
            if (m > 1 && m < 255)
                EXPECT_GT(q[0], std::pow(0.5, 1 / 2.2));
            for (int c = 1; c < 3; ++c)
                EXPECT_NEAR(d.at(x, y)[c], in.at(x, y)[c], m * tol) << x << " " << c;
        }
    // Beyond 255 the encoding saturates; a black texel stays black.
    Image hot(2, 1, 3);
    hot.pixels = { 1000, 1000, 1000, 0, 0, 0 };
    Image hd   = rgbd_decode(rgbd_encode(hot));
    EXPECT_NEAR(hd.at(0, 0)[0], 255, 1e-3);
    EXPECT_EQ(hd.at(1, 0)[0], 0);
}
