#include "config.h"

#include <gtest/gtest.h>

namespace pathlab {

TEST(JsonReader, ReadsTypedValuesAndRejectsUnknownKeys) {
  const json j = json::parse(R"({"a": 2.5, "b": [1, 2, 3], "c": "x", "comment": "ok", "typo": 1})");
  JsonReader r(j, "f.json");
  EXPECT_EQ(r.number("a"), 2.5);
  EXPECT_EQ(r.vec3("b"), Vec3(1, 2, 3));
  EXPECT_EQ(r.string("c"), "x");
  EXPECT_EQ(r.number("missing", 7.0), 7.0);
  try {
    r.finish();
    FAIL() << "expected ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_STREQ(e.what(), "f.json: /typo: unknown key (expected one of: a, b, c, missing)");
  }
}

TEST(JsonReader, MessagesNameFilePathAndExpectation) {
  const json j = json::parse(R"({"n": -1, "v": [1, 2], "s": 3, "o": {"k": "NaN"}})");
  JsonReader r(j, "g.json");
  EXPECT_THROW(
      {
        try {
          r.positive("n");
        } catch (const ConfigError& e) {
          EXPECT_STREQ(e.what(), "g.json: /n: expected a positive number, got -1");
          throw;
        }
      },
      ConfigError);
  try {
    r.vec3("v");
    FAIL();
  } catch (const ConfigError& e) {
    // A short array is shown as it is; a long one by its size.
    EXPECT_NE(std::string(e.what()).find("g.json: /v: expected"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(", got [1,2]"), std::string::npos) << e.what();
  }
  EXPECT_EQ(describe_value(json::array({1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17, 18, 19, 20})),
            "an array of 20");
  EXPECT_THROW(r.string("s"), ConfigError);
  JsonReader o = r.object("o");
  try {
    o.number("k");
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_STREQ(e.what(), "g.json: /o/k: expected a finite number, got \"NaN\"");
  }
}

TEST(Overrides, ParsesJsonValuesAndStrings) {
  const json o = parse_overrides({"max_depth=5", "heuristic=power", "q=0.5", "flag=true"});
  EXPECT_EQ(o["max_depth"], 5);
  EXPECT_EQ(o["heuristic"], "power");
  EXPECT_EQ(o["q"], 0.5);
  EXPECT_EQ(o["flag"], true);
  EXPECT_THROW(parse_overrides({"novalue"}), ConfigError);
}

}  // namespace pathlab
