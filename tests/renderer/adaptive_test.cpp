// Adaptive sampling (renderer/adaptive.h): Cycles' criterion and defaults, the stopping rule at its two ends (a
// constant image stops at the minimum, a pixel that never converges at the maximum), two_stage's unbiasedness
// on the furnace, the thread-count identity, and what is refused.
#include "adaptive.h"

#include <gtest/gtest.h>

#include <cmath>

#include "render.h"
#include "render_job.h"
#include "scene_loader.h"
#include "test_util.h"

namespace pathlab {

namespace {

AdaptiveSettings settings(AdaptiveSettings::Mode mode, double threshold, std::uint32_t min_spp, std::uint32_t step) {
  AdaptiveSettings a;
  a.mode = mode;
  a.threshold = threshold;
  a.min_spp = min_spp;
  a.step = step;
  return a;
}

test::RenderResult render_adaptive(const Scene& scene, const AdaptiveSettings& a, std::uint32_t max_spp,
                                   std::uint64_t seed = 1, int threads = 0, const std::string& algorithm = "v1.1") {
  auto made = Algorithms::make(algorithm, json::object(), "test");
  test::RenderResult r{make_film(scene), RenderStats()};
  RenderSettings st;
  st.spp = max_spp;
  st.seed = seed;
  st.threads = threads;
  st.adaptive = a;
  r.stats = render(scene, *made, st, r.film);
  return r;
}

SceneDesc cornell_box(int width) {
  SceneDesc d = load_scene_desc(test::kSourceDir + "/configs/scenes/cornell-box.json");
  set_resolution(d, width, 0);
  return d;
}

}  // namespace

// Christensen et al.'s split: every aligned block of 4 indices has 2 in class A, so the halves are equal at each
// check (a multiple of the step, itself a multiple of 4).
TEST(Adaptive, ClassAIsHalfOfEveryAlignedBlockOfFour) {
  for (std::uint32_t b = 0; b < (1u << 16); b += 4) {
    int a = 0;
    for (std::uint32_t i = b; i < b + 4; ++i) a += sample_is_class_a(i);
    ASSERT_EQ(a, 2) << "block " << b;
  }
}

// The error of Cycles' kernel, by hand: e = sum_c |I_c - A_c| / (1e-4 + s), s = sqrt(sum I) below 1, sum I above.
TEST(Adaptive, TheErrorIsCyclesFormula) {
  // N = 4, I = 0.5 per channel, A = 2 x 0.5 / 4 = 0.25: sum |I - A| = 0.75, sum I = 1.5 >= 1.
  EXPECT_NEAR(adaptive_error(Color3d::Constant(2.0), Color3d::Constant(0.5), 4), 0.75 / (1e-4 + 1.5), 1e-12);
  // I = 0.1, A = 0.05: sum |I - A| = 0.15, sum I = 0.3 < 1, normalised by sqrt(0.3).
  EXPECT_NEAR(adaptive_error(Color3d::Constant(0.4), Color3d::Constant(0.1), 4), 0.15 / (1e-4 + std::sqrt(0.3)), 1e-12);
  EXPECT_EQ(adaptive_error(Color3d::Constant(1.0), Color3d::Constant(0.5), 4), 0.0);  // halves agree
  EXPECT_TRUE(std::isinf(adaptive_error(Color3d::Zero(), Color3d::Zero(), 0)));
}

// Cycles' automatic minimum ("Threshold 0.1 -> 32, 0.01 -> 64, 0.001 -> 128"), rounded up to the step.
TEST(Adaptive, TheAutomaticMinimumIsCycles) {
  EXPECT_EQ(automatic_min_spp(0.1), 32u);
  EXPECT_EQ(automatic_min_spp(0.01), 64u);
  EXPECT_EQ(automatic_min_spp(0.001), 128u);
  EXPECT_EQ(automatic_min_spp(1000.0), 4u);  // ceil(16 / 7.94) = 3, at least 4
  EXPECT_EQ(effective_min_spp(settings(AdaptiveSettings::Mode::Cycles, 0.01, 0, 16), 1024), 64u);
  EXPECT_EQ(effective_min_spp(settings(AdaptiveSettings::Mode::Cycles, 0.01, 20, 16), 1024), 32u);
  EXPECT_EQ(effective_min_spp(settings(AdaptiveSettings::Mode::Cycles, 0.01, 20, 16), 24), 24u);
}

// two_stage's prediction: the error falls as N^-1/2, so N = n (e / 5t)^2, rounded up to the step and clamped.
TEST(Adaptive, TwoStagePredictsTheCountFromThePilot) {
  const AdaptiveSettings a = settings(AdaptiveSettings::Mode::TwoStage, 0.01, 16, 16);
  EXPECT_EQ(predicted_spp(0.1, 16, a, 16, 1024), 64u);     // 16 x (0.1 / 0.05)^2 = 64
  EXPECT_EQ(predicted_spp(0.11, 16, a, 16, 1024), 80u);    // 77.4, rounded up to 80
  EXPECT_EQ(predicted_spp(0.0, 16, a, 16, 1024), 16u);     // converged: the minimum
  EXPECT_EQ(predicted_spp(10.0, 16, a, 16, 1024), 1024u);  // the maximum
  EXPECT_EQ(predicted_spp(INFINITY, 16, a, 16, 1000), 1000u);
}

// A pixel whose samples all agree has converged at its first check: in a furnace of albedo 0 every sample is the
// wall's emission, so every pixel stops at min_spp, in both modes, with the exact value.
TEST(Adaptive, AConstantImageStopsAtTheMinimum) {
  const Scene scene(test::furnace_desc(0.0f, 1.0f, 8));
  for (auto mode : {AdaptiveSettings::Mode::Cycles, AdaptiveSettings::Mode::TwoStage}) {
    const auto r = render_adaptive(scene, settings(mode, 0.01, 8, 4), 64);
    for (std::size_t p = 0; p < r.film.pixel_count(); ++p) {
      ASSERT_EQ(r.film.count(p), 8u) << adaptive_mode_name(mode) << " pixel " << p;
      ASSERT_EQ(r.film.mean(p)[0], 1.0) << adaptive_mode_name(mode) << " pixel " << p;
    }
    EXPECT_EQ(r.stats.adaptive["spp"]["max"], 8) << adaptive_mode_name(mode);
    if (mode == AdaptiveSettings::Mode::Cycles) {
      EXPECT_EQ(r.stats.adaptive["checks"], 1);
      EXPECT_EQ(r.stats.samples, 64u * 8u);
    } else {
      EXPECT_EQ(r.stats.adaptive["pilot_samples"], 64 * 8);
      EXPECT_EQ(r.stats.samples, 2u * 64u * 8u);  // the pilot's cost counts
    }
  }
}

// With a threshold no Monte Carlo estimate meets, every pixel renders the maximum.
TEST(Adaptive, APixelThatNeverConvergesStopsAtTheMaximum) {
  const Scene scene(cornell_box(8));
  for (auto mode : {AdaptiveSettings::Mode::Cycles, AdaptiveSettings::Mode::TwoStage}) {
    const auto r = render_adaptive(scene, settings(mode, 1e-9, 8, 8), 40);
    for (std::size_t p = 0; p < r.film.pixel_count(); ++p)
      ASSERT_EQ(r.film.count(p), 40u) << adaptive_mode_name(mode) << " pixel " << p;
    EXPECT_EQ(r.stats.adaptive["spp"]["min"], 40) << adaptive_mode_name(mode);
  }
}

// Between the ends, the counts vary, lie on the step's grid (or at the maximum), and the image does not depend on
// the thread count.
TEST(Adaptive, CountsVaryOnTheStepsGridAndAreBitIdenticalForAnyThreadCount) {
  const Scene scene(cornell_box(24));
  for (auto mode : {AdaptiveSettings::Mode::Cycles, AdaptiveSettings::Mode::TwoStage}) {
    const AdaptiveSettings a = settings(mode, 0.05, 16, 16);
    const auto one = render_adaptive(scene, a, 256, 3, 1), two = render_adaptive(scene, a, 256, 3, 2);
    std::uint64_t lo = UINT64_MAX, hi = 0;
    for (std::size_t p = 0; p < one.film.pixel_count(); ++p) {
      ASSERT_EQ(one.film.count(p), two.film.count(p)) << adaptive_mode_name(mode) << " pixel " << p;
      ASSERT_TRUE((one.film.mean(p) == two.film.mean(p)).all()) << adaptive_mode_name(mode) << " pixel " << p;
      const std::uint64_t n = one.film.count(p);
      // valid samples: an invalid one (none expected here) would leave the grid
      EXPECT_TRUE(n % 16 == 0 || n == 256) << adaptive_mode_name(mode) << " pixel " << p << ": " << n;
      lo = std::min(lo, n);
      hi = std::max(hi, n);
    }
    EXPECT_GE(lo, 16u) << adaptive_mode_name(mode);
    EXPECT_LT(lo, hi) << adaptive_mode_name(mode) << ": every pixel took the same count";
  }
}

// two_stage's counts come from a pilot with a seed of its own, so the image's samples are independent of them
// and the image mean is unbiased: on the furnace (albedo 0.5, radiance 2 everywhere) it lies within 4.5 standard
// errors of 2, the standard error from the per-pixel variances of the mean (valid: each pixel's N is fixed
// before its samples, and its samples are independent).
TEST(Adaptive, TwoStageIsUnbiasedOnTheFurnace) {
  const Scene scene(test::furnace_desc(0.5f, 1.0f, 16));
  const auto r = render_adaptive(scene, settings(AdaptiveSettings::Mode::TwoStage, 0.02, 16, 16), 512, 7);
  const test::MeanEstimate m = test::image_mean(r.film);
  EXPECT_LT(std::abs(m.mean - 2.0), 4.5 * m.standard_error) << m.mean << " +/- " << m.standard_error;
  EXPECT_LT(r.stats.adaptive["spp"]["min"].get<int>(), 512);
}

TEST(Adaptive, RefusesLearningAndLightTracingAlgorithmsAndTheStratifiedSampler) {
  const Scene scene(test::furnace_desc(0.5f, 1.0f, 4));
  const AdaptiveSettings a = settings(AdaptiveSettings::Mode::Cycles, 0.01, 8, 8);
  EXPECT_THROW(render_adaptive(scene, a, 16, 1, 0, "bdpt"), std::invalid_argument);
  EXPECT_THROW(render_adaptive(scene, a, 16, 1, 0, "guided"), std::invalid_argument);
  RenderJob job;
  job.scene = test::furnace_desc(0.5f, 1.0f, 4);
  job.algorithm = "v1.1";
  job.adaptive = a;
  job.sampler = SamplerSpec{"stratified", json::object()};
  EXPECT_THROW(prepare_render(job, RenderJobNames{}), ConfigError);
  job.sampler = SamplerSpec{"independent", json::object()};
  job.algorithm = "bdpt";
  EXPECT_THROW(prepare_render(job, RenderJobNames{}), ConfigError);
  EXPECT_THROW(validate_adaptive(settings(AdaptiveSettings::Mode::Cycles, 0.0, 0, 16), 64,
                                 [](const std::string& k) { return k; }),
               ConfigError);
  EXPECT_THROW(validate_adaptive(settings(AdaptiveSettings::Mode::Cycles, 0.01, 0, 6), 64,
                                 [](const std::string& k) { return k; }),
               ConfigError);
  EXPECT_THROW(validate_adaptive(settings(AdaptiveSettings::Mode::Cycles, 0.01, 128, 16), 64,
                                 [](const std::string& k) { return k; }),
               ConfigError);
}

}  // namespace pathlab
