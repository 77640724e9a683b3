// app/measure.h: which reference --reference, --stats and --compare ask
// for, parsed as the tools parse them, and the --stats lines.
#include <algorithm>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "texkit/app/measure.h"
#include "texkit/core/error.h"

using namespace texkit;
using namespace texkit::tf;

namespace {

MeasureOptions parse(std::vector<std::string> args)
{
    CLI::App app;
    MeasureOptions m;
    add_measure_options(app, m);
    std::reverse(args.begin(), args.end()); // CLI11 takes them last first
    app.parse(args);
    return m;
}

} // namespace

TEST(MeasureOptions, TheReferenceIsTheGivenOneElseExactWhenMeasuringElseNone)
{
    EXPECT_EQ(parse({}).resolved(), "");
    EXPECT_EQ(parse({ "--stats" }).resolved(), "exact");
    EXPECT_EQ(parse({ "--compare", "c.exr" }).resolved(), "exact");
    EXPECT_EQ(parse({ "--reference", "ewa", "--stats" }).resolved(), "ewa");
    EXPECT_EQ(parse({ "--reference", "box" }).resolved(), "box");
    try {
        parse({ "--reference", "gaussian" }).resolved();
        FAIL() << "an unknown filter was taken";
    } catch (const Error& e) {
        EXPECT_EQ(e.kind(), Error::Kind::usage);
        EXPECT_NE(std::string(e.what()).find("gaussian"), std::string::npos) << e.what();
    }
}

TEST(MeasureReport, ThreeLinesWithTheFiguresPerPixel)
{
    RenderStats result, ref;
    result.seconds         = 0.5;
    result.reads_per_pixel = 12.25;
    ref.seconds            = 2;
    ref.reads_per_pixel    = 100;
    Difference diff;
    diff.rmse  = 0.125;
    diff.psnr  = 18.06;
    auto lines = measure_report("ewa", "exact", result, ref, diff, 1000, 500);
    ASSERT_EQ(lines.size(), 3u);
    // 0.5 s over 500000 pixels: 1 us each.
    EXPECT_EQ(lines[0], "ewa: 1000x500, 1 us/pixel, 12.2 reads/pixel");
    EXPECT_EQ(lines[1], "exact (reference): 4 us/pixel, 100.0 reads/pixel");
    EXPECT_EQ(lines[2], "ewa vs exact: RMSE 0.125000, PSNR 18.06 dB");
}
