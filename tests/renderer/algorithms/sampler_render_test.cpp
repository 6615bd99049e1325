// Whole renders with every sampler:
//   unbiased: the white furnace (albedo 0.5, Le 1: exact 2; v0 with its cap: 2 (1 - 0.5^(N+1))) through
//     every algorithm with every sampler; the image mean over 8 seeds (independent scrambles) passes a
//     t-test (7 degrees of freedom) with the variance across seeds, Sidak-corrected alpha = 0.01 over algorithms x
//     samplers;
//   honest variance: with the independent sampler the variance of a pixel across seeds matches what the
//     renders' own per-pixel variance of the mean predicts (the ratio, pooled over 4096 pixels with 7
//     degrees of freedom each, has a standard deviation of 0.008; the band is [0.96, 1.04]);
//   agreeing: on the Cornell box (16 x 16, box filter) the image mean of every algorithm with every sampler,
//     over 8 seeds, passes a t-test against an independent v1.1 reference at 16384 spp (the variance: across
//     seeds plus the reference's own), Sidak-corrected alpha = 0.01 over algorithms x samplers;
//   deterministic: byte-identical films for 1 and 2 threads.
#include <gtest/gtest.h>

#include "scene_loader.h"
#include "test_util.h"

namespace pathlab {

namespace {
json params_for(const std::string& algorithm) { return test::test_params(algorithm, 20); }
// Albedo 0.5, Le 1: 2, or truncated after the 20 bounces of a biased algorithm's cap, 2 (1 - 0.5^21).
double furnace_exact(const std::string& algorithm) {
  return Algorithms::info(algorithm).traits.unbiased ? 2.0 : 2.0 * (1.0 - std::pow(0.5, 21));
}

// The mean over 8 seeds of the image mean, with its standard error across the seeds.
test::MeanEstimate mean_over_seeds(const Scene& scene, const std::string& v, const json& params, std::uint32_t spp,
                                   const std::string& sampler) {
  const int seeds = 8;
  double s = 0.0, s2 = 0.0;
  for (int seed = 1; seed <= seeds; ++seed) {
    const double m = test::image_mean(test::render_scene(scene, v, params, spp, seed, 0, sampler).film).mean;
    s += m;
    s2 += m * m;
  }
  const double mean = s / seeds;
  return {mean, std::sqrt(std::max(0.0, s2 / seeds - mean * mean) / (seeds - 1))};
}

const Scene& cornell16() {
  static const Scene scene = [] {
    SceneDesc d = load_scene_desc(test::kSourceDir + "/configs/scenes/cornell-box.json");
    d.width = d.height = 16;
    return Scene(std::move(d));
  }();
  return scene;
}
}  // namespace

class SamplerRenderTest : public ::testing::TestWithParam<std::string> {};

TEST_P(SamplerRenderTest, FurnaceIsUnbiasedForEveryAlgorithm) {
  const std::string& sampler = GetParam();
  const Scene scene(test::furnace_desc(0.5f, 1.0f, 8));
  const auto algorithms = Algorithms::names();
  const double alpha = test::sidak(0.01, static_cast<double>(algorithms.size() * Samplers::names().size()));
  for (const auto& v : algorithms) {
    const auto [mean, se] = mean_over_seeds(scene, v, params_for(v), 64, sampler);
    if (!(se > 0.0)) {  // a depth-capped algorithm in the furnace: every path returns the same truncated sum
      EXPECT_NEAR(mean, furnace_exact(v), 1e-6) << v << " with " << sampler;
      continue;
    }
    const double t = (mean - furnace_exact(v)) / se;
    EXPECT_GT(test::student_two_sided(t, 7), alpha) << v << " with " << sampler << ": " << mean << " +/- " << se;
  }
}

TEST_P(SamplerRenderTest, CornellBoxImageMeanAgreesWithV11ForEveryAlgorithm) {
  const std::string& sampler = GetParam();
  static const test::MeanEstimate reference =
      test::image_mean(test::render_scene(cornell16(), "v1.1", json::object(), 16384, 1000).film);
  const auto algorithms = Algorithms::names();
  const double alpha = test::sidak(0.01, static_cast<double>(algorithms.size() * Samplers::names().size()));
  for (const auto& v : algorithms) {
    // Without light sampling a pixel finds the small light rarely: 4 times the samples.
    const std::uint32_t spp = Algorithms::info(v).traits.samples_lights ? 256 : 1024;
    const auto m = mean_over_seeds(cornell16(), v, test::test_params(v, 40), spp, sampler);
    const double t = (m.mean - reference.mean) / std::hypot(m.standard_error, reference.standard_error);
    EXPECT_GT(test::student_two_sided(t, 7), alpha)
        << v << " with " << sampler << ": " << m.mean << " +/- " << m.standard_error << " against " << reference.mean;
  }
}

TEST_P(SamplerRenderTest, ThreadCountDoesNotChangeTheImage) {
  const std::string& sampler = GetParam();
  // 20 x 20 pixels are four tiles, so bdpt's splats cross tiles and are merged in tile order.
  const Scene scene(test::furnace_desc(0.5f, 1.0f, 20));
  for (const auto& v : test::algorithms()) {
    const json params = test::test_params(v, 5);
    const auto a = test::render_scene(scene, v, params, 12, 3, 1, sampler);
    const auto b = test::render_scene(scene, v, params, 12, 3, 2, sampler);
    for (std::size_t p = 0; p < a.film.pixel_count(); ++p) {
      ASSERT_TRUE((a.film.mean(p) == b.film.mean(p)).all()) << v << " " << sampler;
      ASSERT_TRUE((a.film.variance_of_mean(p) == b.film.variance_of_mean(p)).all()) << v << " " << sampler;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(EverySampler, SamplerRenderTest, ::testing::ValuesIn(Samplers::names()),
                         [](const auto& info) { return info.param; });

TEST(IndependentSamplerRender, VarianceAcrossSeedsMatchesTheRendersOwnVariance) {
  const Scene scene(test::furnace_desc(0.5f, 1.0f, 64));
  const int seeds = 8;
  std::vector<test::RenderResult> r;
  for (int seed = 1; seed <= seeds; ++seed) r.push_back(test::render_scene(scene, "v1.1", json::object(), 256, seed));
  double across = 0.0, predicted = 0.0;
  for (std::size_t p = 0; p < r[0].film.pixel_count(); ++p) {
    double s = 0.0, s2 = 0.0, v = 0.0;
    for (const auto& x : r) {
      s += x.film.mean(p)[0];
      s2 += x.film.mean(p)[0] * x.film.mean(p)[0];
      v += x.film.variance_of_mean(p)[0];
    }
    across += (s2 - s * s / seeds) / (seeds - 1);
    predicted += v / seeds;
  }
  const double ratio = across / predicted;
  EXPECT_GE(ratio, 0.96);
  EXPECT_LE(ratio, 1.04);
  std::cout << "variance across seeds / predicted: " << ratio << "\n";
}

}  // namespace pathlab
