// app/envmap_options.h: the options the environment tools share, parsed
// as the tools parse them: defaults, ranges, and what the names become.
#include <algorithm>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "texkit/app/envmap_options.h"
#include "texkit/core/error.h"

using namespace texkit;
using namespace texkit::env;

namespace {

struct Parsed {
    SharedOptions o;
    EnvJob job;
};

// Throws CLI::ParseError for what CLI11 refuses, texkit::Error for what
// parse_shared_options does.
Parsed parse(std::vector<std::string> args)
{
    CLI::App app;
    Parsed p;
    add_shared_options(app, p.o, p.job, "projection");
    std::reverse(args.begin(), args.end());
    app.parse(args);
    parse_shared_options(p.o, p.job);
    return p;
}

} // namespace

TEST(EnvmapOptions, DefaultsAreOpenexrAreaAndFoundFaceNames)
{
    Parsed p = parse({});
    EXPECT_EQ(p.job.convention, Convention::openexr);
    EXPECT_EQ(p.job.filter, Resampling::area);
    EXPECT_EQ(p.job.rotate, 0);
    EXPECT_EQ(p.job.exposure, 0);
    EXPECT_EQ(p.job.in_face_names, FaceNames::automatic);
}

TEST(EnvmapOptions, NamesParseAndRangesAreChecked)
{
    Parsed p = parse({ "--convention", "gl", "--filter", "lanczos3", "--rotate", "-90",
                       "--exposure", "1.5", "--samples", "4" });
    EXPECT_EQ(p.job.convention, Convention::gl);
    EXPECT_EQ(p.job.filter, Resampling::lanczos3);
    EXPECT_EQ(p.job.rotate, -90);
    EXPECT_EQ(p.job.exposure, 1.5);
    EXPECT_EQ(p.job.samples, 4);
    EXPECT_THROW(parse({ "--rotate", "40000" }), CLI::ParseError);
    EXPECT_THROW(parse({ "--exposure", "65" }), CLI::ParseError);
    EXPECT_THROW(parse({ "--samples", "0" }), CLI::ParseError);
    EXPECT_THROW(parse({ "--convention", "dx" }), Error);
    EXPECT_THROW(parse({ "--filter", "box" }), Error);
}

TEST(EnvmapOptions, GivenFaceNamesServeInputsAndOutputsAndAutomaticWritesSignedAxes)
{
    Parsed px = parse({ "--face-names", "px" });
    EXPECT_EQ(px.job.in_face_names, px.job.out_face_names);
    EXPECT_EQ(px.job.out_face_names, FaceNames::short_axes);
    Parsed a = parse({ "--face-names", "auto" });
    EXPECT_EQ(a.job.in_face_names, FaceNames::automatic);
    EXPECT_EQ(a.job.out_face_names, FaceNames::signed_axes);
}
