// The analytic furnace through every algorithm: a closed diffuse cube of albedo a emitting Le everywhere.
// Unbiased algorithms must give Le / (1 - a) within 3 standard errors estimated from the render itself;
// v0 with max_depth N must give exactly the truncated sum Le (1 - a^(N+1)) / (1 - a). Under the sanitizers the
// unbiased algorithms render 128 spp instead of 512.
#include <gtest/gtest.h>

#include "test_util.h"

namespace pathlab {

struct FurnaceCase {
  std::string algorithm;
  float albedo;
  json params = json::object();
};

void PrintTo(const FurnaceCase& c, std::ostream* os) { *os << c.algorithm << " a=" << c.albedo; }

class FurnaceTest : public ::testing::TestWithParam<FurnaceCase> {};

TEST_P(FurnaceTest, UnbiasedAlgorithmsConvergeToLeOverOneMinusA) {
  const auto c = GetParam();
  const float Le = 0.5f;
  const Scene scene(test::furnace_desc(c.albedo, Le, 8));
  const auto r = test::render_scene(scene, c.algorithm, c.params, test::kSanitized ? 128 : 512, 17);
  const auto m = test::image_mean(r.film);
  const double exact = Le / (1.0 - c.albedo);
  EXPECT_EQ(r.stats.invalid_samples(), 0u);
  EXPECT_EQ(r.stats.paths.depth_cap_hits, 0u);
  EXPECT_GT(m.standard_error, 0.0);
  EXPECT_NEAR(m.mean, exact, 3.0 * m.standard_error) << c.algorithm << " a=" << c.albedo << " se=" << m.standard_error;
}

std::vector<FurnaceCase> furnace_cases() {
  std::vector<FurnaceCase> out;
  // guided's mixture has a finite variance only while its second moment per bounce stays below q_max
  // (guided.cpp): in the furnace its learnt density is uniform, and with brdf_probability 0.5 that holds
  // for albedos below 0.82 only, so at 0.95 it draws 99% of its directions from the BRDF (limit 0.97).
  for (const auto& a : test::unbiased_algorithms())
    for (float albedo : {0.3f, 0.8f, 0.95f}) {
      json params = json::object();
      if (Algorithms::info(a).traits.learns && albedo > 0.82f) params["brdf_probability"] = 0.99;
      out.push_back({a, albedo, params});
    }
  return out;
}
INSTANTIATE_TEST_SUITE_P(Algorithms, FurnaceTest, ::testing::ValuesIn(furnace_cases()), [](const auto& info) {
  return test::gtest_name(info.param.algorithm + "_a" + std::to_string(static_cast<int>(info.param.albedo * 100)));
});

TEST(FurnaceV0, BiasIsExactlyTheMissingTail) {
  // Every v0 path in the closed furnace has the same value, so the standard error is 0 and the check is
  // exact up to float rounding: Le (1 - a^(N+1)) / (1 - a).
  for (float a : {0.3f, 0.8f, 0.95f})
    for (int N : {0, 1, 3, 10}) {
      const float Le = 0.5f;
      const Scene scene(test::furnace_desc(a, Le, 4));
      const auto r = test::render_scene(scene, "v0", json{{"max_depth", N}}, 16);
      const auto m = test::image_mean(r.film);
      const double expected = Le * (1.0 - std::pow(static_cast<double>(a), N + 1)) / (1.0 - a);
      EXPECT_NEAR(m.mean, expected, std::max(3.0 * m.standard_error, 1e-5 * expected)) << "a=" << a << " N=" << N;
      EXPECT_EQ(r.stats.paths.depth_cap_hits, r.stats.samples);  // every path is cut: that is the bias
    }
}

TEST(FurnaceV0, RequiresMaxDepth) { EXPECT_THROW(Algorithms::make("v0", json::object(), "test"), ConfigError); }

}  // namespace pathlab
