#include <gtest/gtest.h>

#include "texkit/core/error.h"
#include "texkit/core/sample.h"
#include "texkit/core/wrap.h"

#include "test_util.h"

using namespace texkit;

TEST(Wrap, InsideIsIdentityForEveryMode)
{
    for (Wrap w : { Wrap::black, Wrap::clamp, Wrap::periodic, Wrap::mirror })
        for (int i = 0; i < 5; ++i)
            EXPECT_EQ(wrap_index(i, 5, w), i);
}

TEST(Wrap, OutsideFollowsTheMode)
{
    // n = 4: ... indices -5..8
    const int n           = 4;
    int expect_clamp[]    = { 0, 0, 0, 0, 0, 0, 1, 2, 3, 3, 3, 3, 3, 3 };
    int expect_periodic[] = { 3, 0, 1, 2, 3, 0, 1, 2, 3, 0, 1, 2, 3, 0 };
    int expect_mirror[]   = { 3, 3, 2, 1, 0, 0, 1, 2, 3, 3, 2, 1, 0, 0 };
    for (int i = -5; i <= 8; ++i) {
        EXPECT_EQ(wrap_index(i, n, Wrap::clamp), expect_clamp[i + 5]) << i;
        EXPECT_EQ(wrap_index(i, n, Wrap::periodic), expect_periodic[i + 5]) << i;
        EXPECT_EQ(wrap_index(i, n, Wrap::mirror), expect_mirror[i + 5]) << i;
        EXPECT_EQ(wrap_index(i, n, Wrap::black), (i >= 0 && i < n) ? i : -1);
    }
}

TEST(Wrap, SizeOneAlwaysMapsToZero)
{
    for (Wrap w : { Wrap::clamp, Wrap::periodic, Wrap::mirror })
        for (int i = -7; i <= 7; ++i)
            EXPECT_EQ(wrap_index(i, 1, w), 0);
}

TEST(Wrap, ParseNames)
{
    EXPECT_EQ(parse_named(wrap_names, "periodic", "wrap mode"), Wrap::periodic);
    EXPECT_EQ(parse_named(wrap_names, "repeat", "wrap mode"), Wrap::periodic);
    EXPECT_EQ(parse_named(wrap_names, "mirror", "wrap mode"), Wrap::mirror);
    EXPECT_THROW(parse_named(wrap_names, "tile", "wrap mode"), Error);
    EXPECT_STREQ(name_of(wrap_names, Wrap::clamp), "clamp");
}

TEST(Sample, BilinearAtTexelCentresReturnsTheTexel)
{
    Image img = texkit_test::random_image(5, 4, 3);
    float out[3];
    for (int y = 0; y < 4; ++y)
        for (int x = 0; x < 5; ++x) {
            sample_bilinear(img, x + 0.5, y + 0.5, {}, out);
            for (int c = 0; c < 3; ++c)
                EXPECT_FLOAT_EQ(out[c], img.at(x, y)[c]);
        }
}

TEST(Sample, BilinearMidpointIsTheMeanOfFourTexels)
{
    Image img = texkit_test::random_image(4, 4, 1);
    float out;
    sample_bilinear(img, 2.0, 2.0, {}, &out);
    float mean = (img.at(1, 1)[0] + img.at(2, 1)[0] + img.at(1, 2)[0] + img.at(2, 2)[0]) / 4;
    EXPECT_NEAR(out, mean, 1e-6);
}

TEST(Sample, PeriodicWrapsAcrossTheEdge)
{
    Image img = texkit_test::random_image(4, 3, 1);
    float out;
    Wrap2D periodic { Wrap::periodic, Wrap::periodic };
    sample_bilinear(img, 4.0, 0.5, periodic, &out); // between x=3 and x=0
    EXPECT_NEAR(out, 0.5f * (img.at(3, 0)[0] + img.at(0, 0)[0]), 1e-6);
    Wrap2D black { Wrap::black, Wrap::black };
    sample_bilinear(img, 4.0, 0.5, black, &out);
    EXPECT_NEAR(out, 0.5f * img.at(3, 0)[0], 1e-6);
    fetch(img, -1, 0, black, &out);
    EXPECT_EQ(out, 0.0f);
}
