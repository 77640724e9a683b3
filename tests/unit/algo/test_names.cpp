// The one name table mechanism (core/names.h) and option markers in
// messages (core/error.h).
#include <gtest/gtest.h>

#include "texkit/algo/env/envmap.h"
#include "texkit/core/error.h"
#include "texkit/core/names.h"
#include "texkit/core/wrap.h"

using namespace texkit;

TEST(Names, ChoicesListEveryValueOnceWithoutAliases)
{
    EXPECT_EQ(choices(wrap_names), "black, clamp, periodic or mirror");
    EXPECT_EQ(choices(env::convention_names), "openexr, gl or threejs");
    EXPECT_EQ(choices(env::projection_names), "equirect or cylindrical");
}

TEST(Names, AliasesParseToTheirValueAndNameBackToTheFirstName)
{
    EXPECT_EQ(parse_named(wrap_names, "repeat", "wrap mode"), Wrap::periodic);
    EXPECT_STREQ(name_of(wrap_names, Wrap::periodic), "periodic");
    EXPECT_EQ(parse_named(env::convention_names, "vulkan", "convention"), env::Convention::gl);
    EXPECT_EQ(parse_named(env::convention_names, "filament", "convention"),
              env::Convention::gl);
    EXPECT_EQ(parse_named(env::convention_names, "three.js", "convention"),
              env::Convention::threejs);
    EXPECT_STREQ(name_of(env::convention_names, env::Convention::gl), "gl");
    // Every value of a table names itself back.
    for (const auto& n : env::layout_names)
        EXPECT_EQ(parse_named(env::layout_names, name_of(env::layout_names, n.value), "layout"),
                  n.value);
}

TEST(Names, AnUnknownNameIsAUsageErrorListingTheChoices)
{
    try {
        parse_named(wrap_names, "tile", "--wrap");
        FAIL() << "no error";
    } catch (const Error& e) {
        EXPECT_EQ(e.kind(), Error::Kind::usage);
        EXPECT_STREQ(e.what(), "unknown --wrap 'tile' (use black, clamp, periodic or mirror)");
    }
    EXPECT_FALSE(find_named(wrap_names, "").has_value());
}

TEST(Names, OptionMarkersAreSpelledByTheFrontEnd)
{
    std::string m = "raise " + option("max-memory") + " or give " + option("fixnan") + " black";
    EXPECT_EQ(spell_options(m), "raise --max-memory or give --fixnan black");
    EXPECT_EQ(spell_options(m, ""), "raise max-memory or give fixnan black");
    EXPECT_EQ(spell_options("a {b} c {opt:"), "a {b} c {opt:"); // not markers: kept
}
