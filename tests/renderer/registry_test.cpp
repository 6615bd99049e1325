// The registry template with a throwaway kind of its own: what registers next gets listing, lookup, the
// one-line errors and parameter reading without code of its own.
#include "registry.h"

#include <gtest/gtest.h>

namespace pathlab {
namespace {

struct WidgetInfo {
  static constexpr const char* kKind = "widget";
  std::string name;
  int size = 0;
  std::function<int(JsonReader&)> make;
};
using Widgets = Registry<WidgetInfo>;

int read_scaled(JsonReader& r) { return static_cast<int>(r.integer("scale", 1, 1, 10)); }

const bool kRegistered = Widgets::add({"small", 1, &read_scaled}) && Widgets::add({"large", 9, &read_scaled});

}  // namespace

TEST(RegistryTemplate, ListsLooksUpAndMakesByName) {
  ASSERT_TRUE(kRegistered);
  EXPECT_FALSE(Widgets::add({"small", 2, &read_scaled}));  // a taken name: the first registration stays
  EXPECT_EQ(Widgets::info("small").size, 1);
  EXPECT_EQ(Widgets::names(), (std::vector<std::string>{"large", "small"}));  // sorted
  EXPECT_EQ(Widgets::entries().size(), 2u);
  EXPECT_EQ(Widgets::make("large", json::object(), "x"), 1);
  EXPECT_EQ(Widgets::make("large", json(nullptr), "x"), 1);  // null: no parameters
  EXPECT_EQ(Widgets::make("large", json{{"scale", 7}}, "x"), 7);
}

TEST(RegistryTemplate, UnknownNamesAndParametersAreOneLineConfigErrors) {
  ASSERT_TRUE(kRegistered);
  try {
    Widgets::make("medium", json::object(), "exp.json", "/widgets/3");
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_STREQ(e.what(), "exp.json: /widgets/3/widget: unknown widget \"medium\" (registered: large, small)");
  }
  for (const json& bad : {json{{"scale", 11}}, json{{"scale", "big"}}, json{{"colour", 1}}}) {
    try {
      Widgets::make("small", bad, "exp.json", "/widgets/0");
      ADD_FAILURE() << bad.dump();
    } catch (const ConfigError& e) {
      const std::string what = e.what();
      EXPECT_EQ(what.rfind("exp.json: /widgets/0/params/", 0), 0u) << what;
      EXPECT_EQ(what.find('\n'), std::string::npos) << what;
    }
  }
}

}  // namespace pathlab
