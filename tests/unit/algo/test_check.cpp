// TEXKIT_CHECK: a failed invariant is an InternalError naming the file (its
// name alone, not the build's path) and line, never an abort; a held one
// costs nothing and evaluates its message not at all.
#include <string>

#include <gtest/gtest.h>

#include "texkit/core/check.h"

TEST(Check, AFailedInvariantThrowsNamingTheFileAndLine)
{
    int line = 0;
    try {
        line = __LINE__ + 1;
        TEXKIT_CHECK(1 + 1 == 3, "arithmetic");
        FAIL() << "no throw";
    } catch (const texkit::InternalError& e) {
        const std::string what = e.what();
        EXPECT_EQ(what, "internal error at test_check.cpp:" + std::to_string(line)
                            + ": arithmetic (a texkit bug: please report it)");
    }
    int evaluated = 0;
    auto message  = [&] {
        ++evaluated;
        return std::string("never");
    };
    TEXKIT_CHECK(2 + 2 == 4, message());
    EXPECT_EQ(evaluated, 0);
}
