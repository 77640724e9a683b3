#include <cmath>

#include <gtest/gtest.h>

#include "texkit/core/error.h"
#include "texkit/io/color.h"

#include "test_util.h"

using namespace texkit;

TEST(Color, SrgbCurveKnownValues)
{
    EXPECT_FLOAT_EQ(srgb_to_linear(0.0f), 0.0f);
    EXPECT_FLOAT_EQ(srgb_to_linear(1.0f), 1.0f);
    EXPECT_NEAR(srgb_to_linear(0.5f), 0.21404114f, 1e-7);
    EXPECT_NEAR(srgb_to_linear(0.04045f), 0.04045f / 12.92f, 1e-9);
    EXPECT_NEAR(linear_to_srgb(0.18f), 0.46135613f, 1e-6);
}

TEST(Color, EveryEightBitCodeRoundTrips)
{
    for (int i = 0; i < 256; ++i) {
        float v = i / 255.0f;
        EXPECT_EQ(std::lround(linear_to_srgb(srgb_to_linear(v)) * 255.0f), i);
    }
}

TEST(Color, ConvertLeavesAlphaAndDataAlone)
{
    Image img(2, 1, 4);
    img.colorspace = "sRGB";
    for (float& v : img.pixels)
        v = 0.5f;
    convert_colorspace(img, "linear");
    EXPECT_EQ(img.colorspace, "linear");
    EXPECT_NEAR(img.pixels[0], 0.21404114f, 1e-6);
    EXPECT_EQ(img.pixels[3], 0.5f); // alpha untouched
    Image data(1, 1, 3);
    data.colorspace = "data";
    data.pixels     = { 0.5f, 0.5f, 0.5f };
    convert_colorspace(data, "sRGB");
    EXPECT_EQ(data.pixels[0], 0.5f);
}

TEST(Color, EightBitTableMatchesTheCurve)
{
    Image img(256, 1, 1);
    img.colorspace    = "sRGB";
    img.source_format = DataFormat::uint8;
    for (int i = 0; i < 256; ++i)
        img.pixels[i] = i / 255.0f;
    convert_colorspace(img, "linear");
    for (int i = 0; i < 256; ++i)
        EXPECT_EQ(img.pixels[i], srgb_to_linear(i / 255.0f));
}

TEST(Color, FixNanPolicies)
{
    Image img     = texkit_test::constant_image(3, 3, 1, 2.0f);
    img.pixels[4] = std::nanf("");
    img.pixels[0] = 4.0f;
    Image a       = img;
    try {
        fix_nonfinite(a, FixNan::error, "in.exr");
        FAIL() << "expected an error";
    } catch (const Error& e) {
        EXPECT_EQ(e.file(), "in.exr");
        EXPECT_NE(std::string(e.what()).find("(1, 1)"), std::string::npos) << e.what();
    }
    Image b = img;
    EXPECT_EQ(fix_nonfinite(b, FixNan::black, ""), 1u);
    EXPECT_EQ(b.pixels[4], 0.0f);
    Image c     = img;
    c.pixels[5] = INFINITY;
    EXPECT_EQ(fix_nonfinite(c, FixNan::box3, ""), 2u);
    // Mean of the finite neighbours: 4 + 6*2 over 7.
    EXPECT_FLOAT_EQ(c.pixels[4], 16.0f / 7.0f);
    EXPECT_TRUE(std::isfinite(c.pixels[5]));
    EXPECT_THROW(parse_named(fixnan_names, "zero", "--fixnan policy"), Error);
}
