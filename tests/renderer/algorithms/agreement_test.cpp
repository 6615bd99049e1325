// Every registered algorithm agrees on the Cornell box: a per-pixel z-test of each algorithm against a v1.1
// reference (the method of Mitsuba's render regression tests), Sidak-corrected alpha = 0.01 over the
// pixels and channels; at least 99% of pixels must pass. Under the sanitizers the image is 8 x 8 instead of
// 16 x 16 (the same samples per pixel).
#include <gtest/gtest.h>

#include "scene_loader.h"
#include "test_util.h"

namespace pathlab {

namespace {
constexpr int kRes = test::kSanitized ? 8 : 16;

const Scene& cornell() {
  static const Scene scene = [] {
    SceneDesc d = load_scene_desc(test::kSourceDir + "/configs/scenes/cornell-box.json");
    d.width = d.height = kRes;
    return Scene(std::move(d));
  }();
  return scene;
}

const test::RenderResult& reference() {
  static const test::RenderResult r = test::render_scene(cornell(), "v1.1", json::object(), 16384, 1000);
  return r;
}
}  // namespace

class AgreementTest : public ::testing::TestWithParam<std::string> {};

TEST_P(AgreementTest, PerPixelZTestAgainstV11) {
  const std::string& name = GetParam();
  // A biased algorithm gets a depth cap: with albedos <= 0.725 and an open box, the tail beyond 40 bounces
  // is below 0.725^40 = 2.6e-6 of the image, far below the per-pixel noise at these sample counts.
  const json params = test::test_params(name, 40);
  // Without light sampling, pixels lit only indirectly (the blocks' front faces) are heavy-tailed: at
  // 2048 spp v0.5 finds the light in 1 sample of 2048 there, and a z-test on so few non-zero samples is
  // not normal. Algorithms that do not sample lights get 8 times the samples, and so does a learning one
  // (guided): its image is its last iteration's half of them, and where its guide has no mass a bounce
  // weighs up to albedo / a, so its pixels are heavy-tailed too (guided.cpp).
  const auto& traits = Algorithms::info(name).traits;
  const auto r = test::render_scene(cornell(), name, params, traits.samples_lights && !traits.learns ? 2048 : 16384, 7);
  const auto z = test::pixel_z_test(r.film, reference().film, test::sidak(0.01, 3.0 * kRes * kRes));
  EXPECT_EQ(r.stats.invalid_samples(), 0u);
  EXPECT_LE(z.failed, static_cast<int>(0.01 * kRes * kRes)) << name << ": " << z.failed << " pixels failed" << z.report;
}

INSTANTIATE_TEST_SUITE_P(Algorithms, AgreementTest, ::testing::ValuesIn(test::algorithms()),
                         [](const auto& info) { return test::gtest_name(info.param); });

// The pair that exposed the shadow-ray bug of renderer 0.5.0 (results/agreement-large-light): under
// cornell-large-light's light the back wall sees the light at grazing angles, where next-event estimation
// lost light. Only that patch of the 64 x 64 image is rendered (a crop, 23 x 14 pixels), by BRDF sampling
// (v0.75) and by MIS (v1.1), and their patch means must agree in a two-sided z-test at alpha = 0.001.
// The independent sampler's per-pixel variances give each channel's variance of the mean; the channels
// are correlated, so the standard error of their average is bounded by the average of theirs. On the old
// shadow rays this test measured v0.75 - v1.1 = +0.200% +- 0.042% of the mean (z = 4.7, failing), on
// the fixed ones -0.018% (z = -0.43). The standard error must stay below 0.05% of the mean, so that a
// loss of 0.2% stays 4 standard errors away.
TEST(ShadowRayAgreement, BrdfSamplingAndMisAgreeUnderTheLargeLight) {
  SceneDesc d = load_scene_desc(test::kSourceDir + "/configs/scenes/cornell-large-light.json");
  d.width = d.height = 64;
  d.crop = {0.14f, 0.5f, 0.2f, 0.42f};
  const Scene scene(std::move(d));
  auto patch_mean = [&](const std::string& algorithm) {
    const auto r = test::render_scene(scene, algorithm, json::object(), 65536, 5, 0, "independent", true);
    Eigen::Array3d sum = Eigen::Array3d::Zero(), var = Eigen::Array3d::Zero();
    for (std::size_t p = 0; p < r.film.pixel_count(); ++p) {
      sum += r.film.mean(p).cast<double>();
      var += r.film.variance_of_mean(p).cast<double>();
    }
    const double n = static_cast<double>(r.film.pixel_count());
    return std::pair{sum.sum() / (3 * n), var};
  };
  const auto [a, var_a] = patch_mean("v0.75");
  const auto [b, var_b] = patch_mean("v1.1");
  const double n = static_cast<double>(scene.pixel_bounds().width() * scene.pixel_bounds().height());
  double se = 0;
  for (int c = 0; c < 3; ++c) se += std::sqrt(var_a[c] + var_b[c]) / n / 3;
  EXPECT_LT(se, 5e-4 * b);
  EXPECT_LT(std::abs(a - b), 3.29 * se) << "v0.75 " << a << ", v1.1 " << b << ": " << 100 * (a - b) / b << "% +- "
                                        << 100 * se / b << "%";
}

}  // namespace pathlab
