// texkit.h: the version every tool's --version prints, MAJOR.MINOR.PATCH
// as the top CMakeLists.txt's project() gives it (an empty or partial
// project version would print a malformed one).
#include <regex>
#include <string>

#include <gtest/gtest.h>

#include "texkit/texkit.h"

TEST(Version, IsMajorMinorPatch)
{
    const std::string v = texkit::version();
    EXPECT_TRUE(
        std::regex_match(v, std::regex("(0|[1-9][0-9]*)\\.(0|[1-9][0-9]*)\\.(0|[1-9][0-9]*)")))
        << "'" << v << "'";
}
