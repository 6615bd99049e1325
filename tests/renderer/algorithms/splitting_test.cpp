// Learnt roulette and splitting (algorithms/splitting.h), v1.1's rr = "adrrs" and "ears": the stochastic
// rounding of the splitting factor, the factor's formula, the cache's moments and memory bound, that both
// methods are unbiased given what they learnt (200 renders of the furnace and the box), that they do not
// depend on the thread count, and their bad input.
#include "algorithms/splitting.h"

#include <gtest/gtest.h>

#include <cmath>
#include <pcg_random.hpp>
#include <random>

#include "scene_loader.h"
#include "test_util.h"

namespace pathlab {

namespace {

using algorithms::SplittingCache;
using algorithms::SplittingParams;

Scene small_scene(const std::string& name, int res) {
  SceneDesc d = load_scene_desc(test::kSourceDir + "/configs/scenes/" + name + ".json");
  d.width = d.height = res;
  return Scene(std::move(d));
}

double image_mean(const Film& film) {
  double m = 0.0;
  for (std::size_t p = 0; p < film.pixel_count(); ++p) m += film.mean(p).mean();
  return m / static_cast<double>(film.pixel_count());
}

}  // namespace

// N = floor(n + xi) takes floor(n) + 1 with probability frac(n) and floor(n) otherwise: a chi-square test of
// the two counts at 10^5 draws for fractional, whole and clamped factors, and E[N] = n within 4 standard errors.
TEST(Splitting, TheCountIsTheStochasticRoundingOfTheFactor) {
  pcg32 rng(7);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  for (const float n : {0.05f, 0.37f, 1.0f, 2.71f, 19.5f, 20.0f}) {
    constexpr int kDraws = 100000;
    const int lo = static_cast<int>(std::floor(n));
    std::vector<double> observed(2, 0.0);
    double sum = 0.0;
    for (int i = 0; i < kDraws; ++i) {
      const int c = algorithms::split_count(n, u(rng));
      ASSERT_TRUE(c == lo || c == lo + 1) << n << ": " << c;
      observed[static_cast<std::size_t>(c - lo)] += 1.0;
      sum += c;
    }
    const double frac = n - static_cast<float>(lo);
    const double mean = sum / kDraws, se = std::sqrt(frac * (1.0 - frac) / kDraws);
    EXPECT_LE(std::abs(mean - n), 4.0 * se + 1e-9) << n;
    if (frac > 0.0) {
      const auto chi = test::chi_square(observed, {kDraws * (1.0 - frac), kDraws * frac});
      EXPECT_GT(chi.p_value, 1e-3) << n << ": chi2 " << chi.chi2;
    } else {
      EXPECT_EQ(observed[1], 0.0) << n;
    }
  }
}

// The factors of both methods for given moments (splitting.h's header): ADRRS's window around s = mean T Lr,
// EARS's n from the second moment (roulette), the variance (splitting) or 1 where they disagree, and the clamps.
TEST(Splitting, TheFactorIsThePapersFormula) {
  SplittingParams ears, adrrs;
  adrrs.method = SplittingParams::Method::Adrrs;
  SplittingCache::Learnt l;
  l.lr = Color(0.5f, 0.5f, 0.5f);
  l.weight = 1.0f;
  const auto adrrs_n = [&](float t) {
    return *algorithms::learnt_splitting_factor(adrrs, l, Color::Constant(t), 1.0f);
  };
  EXPECT_FLOAT_EQ(adrrs_n(0.2f), 3.0f * 0.1f);         // s = 0.1 below 1/3: roulette, n = 3 s
  EXPECT_FLOAT_EQ(adrrs_n(1.0f), 1.0f);                // s = 0.5 within the window
  EXPECT_FLOAT_EQ(adrrs_n(3.0f), 1.0f);                // s = 1.5, still below 5/3
  EXPECT_FLOAT_EQ(adrrs_n(8.0f), 4.0f * 3.0f / 5.0f);  // s = 4 above 5/3: split into 3 s / 5
  EXPECT_FLOAT_EQ(adrrs_n(1e-4f), 0.05f);              // clamped below
  EXPECT_FLOAT_EQ(adrrs_n(1e4f), 20.0f);               // and above
  l.factor_r = Color::Constant(0.04f);                 // second moment / cost
  l.factor_s = Color::Constant(0.01f);                 // variance / cost
  const auto ears_n = [&](float t, float f) {
    return *algorithms::learnt_splitting_factor(ears, l, Color::Constant(t), f);
  };
  EXPECT_FLOAT_EQ(ears_n(1.0f, 2.0f), 0.2f * 2.0f);    // r = 0.4: roulette by the second moment
  EXPECT_FLOAT_EQ(ears_n(1.0f, 7.0f), 1.0f);           // r = 1.4 splits, s = 0.7 does not: n = 1
  EXPECT_FLOAT_EQ(ears_n(1.0f, 30.0f), 0.1f * 30.0f);  // both split: the variance's n = 3
  l.factor_r = Color::Zero();
  EXPECT_FALSE(algorithms::learnt_splitting_factor(ears, l, Color::Ones(), 1.0f).has_value());
  l.lr = Color::Zero();
  EXPECT_FALSE(algorithms::learnt_splitting_factor(adrrs, l, Color::Ones(), 1.0f).has_value());
}

// The cache learns the moments it was given: a lookup's bin holds the mean, second moment over cost and
// variance over cost of the estimates recorded there; the root's children are used before any bin is
// learnt well enough; cells split past the threshold and stop at the memory bound.
TEST(Splitting, TheCacheLearnsTheMomentsItRecorded) {
  SplittingCache cache(Vec3::Zero(), Vec3::Ones(), 100.0, 64u << 20);
  EXPECT_EQ(cache.nodes(), 73u);
  const Vec3 p(0.3f, 0.6f, 0.2f), d = unit(Vec3(0.2f, -0.5f, 0.8f));
  const auto at = cache.lookup(p, d);
  // Values 1 and 3 alternately, at cost 2 and 4: mean 2, second moment 5, variance 1, cost 3.
  algorithms::SplitMoments m;
  for (int i = 0; i < 400; ++i) m.add(Color::Constant(i % 2 ? 3.0f : 1.0f), i % 2 ? 4.0 : 2.0);
  cache.add(at.training, m);
  cache.rebuild();
  const auto learnt = cache.lookup(p, d);
  EXPECT_NE(learnt.training, at.training) << "the leaf past the threshold split: records go to its child";
  // 400 >= 2 x 100: the split cell's bin is used (its new children have learnt nothing yet).
  EXPECT_FLOAT_EQ(learnt.learnt->weight, 400.0f);
  EXPECT_NEAR(learnt.learnt->lr.mean(), 2.0f, 1e-6f);
  EXPECT_NEAR(learnt.learnt->factor_r.mean(), 5.0f / 3.0f, 1e-6f);
  EXPECT_NEAR(learnt.learnt->factor_s.mean(), 1.0f / 3.0f, 1e-6f);
  EXPECT_EQ(cache.nodes(), 74u);
  // Another direction's bin at the same point knows nothing but what the root's child learnt: nothing here.
  EXPECT_FLOAT_EQ(cache.lookup(p, -d).learnt->weight, 0.0f);

  SplittingCache small(Vec3::Zero(), Vec3::Ones(), 1.0, 80 * SplittingCache::kNodeBytes);
  for (int round = 0; round < 4; ++round) {
    for (int i = 0; i < 5000; ++i) {
      const Vec3 q((i % 17) / 17.0f, (i % 13) / 13.0f, (i % 11) / 11.0f);
      algorithms::SplitMoments one;
      one.add(Color::Ones(), 1.0);
      small.add(small.lookup(q, d).training, one);
    }
    small.rebuild();
  }
  EXPECT_LE(small.nodes(), 80u);
  EXPECT_GT(small.nodes(), 73u);
}

// Unbiased given the learnt state, for v1.1 and guided: the mean over 200 renders (16 x 16, 64 spp) of the
// furnace equals its exact 5, and of the box the mean of a 16384-spp v1.1 render, within 3 standard errors (the
// reference's included).
TEST(Splitting, BothMethodsAreUnbiasedOnTheFurnaceAndTheBox) {
  for (const char* scene_name : {"furnace", "cornell-box"}) {
    const Scene scene = small_scene(scene_name, 16);
    double exact = 5.0, exact_se = 0.0;
    if (std::string(scene_name) != "furnace") {
      const auto ref = test::render_scene(scene, "v1.1", json::object(), 16384, 99);
      const auto m = test::image_mean(ref.film);
      exact = m.mean;
      exact_se = m.standard_error;
    }
    for (const char* algorithm : {"v1.1", "guided"})
      for (const char* rr : {"adrrs", "ears"}) {
        constexpr int kRenders = 200;
        double s = 0.0, s2 = 0.0;
        for (int seed = 1; seed <= kRenders; ++seed) {
          const double m = image_mean(test::render_scene(scene, algorithm, {{"rr", rr}}, 64, seed).film);
          s += m;
          s2 += m * m;
        }
        const double mean = s / kRenders;
        const double se = std::sqrt((s2 - s * s / kRenders) / (kRenders - 1) / kRenders + exact_se * exact_se);
        const std::string what = std::string(scene_name) + ", " + algorithm + ", " + rr;
        std::cout << what << ": mean " << mean << " +- " << se << " against " << exact
                  << " (z = " << (mean - exact) / se << ")\n";
        EXPECT_LT(std::abs(mean - exact), 3.0 * se) << what;
        EXPECT_LT(se, 0.01 * exact) << what;
      }
  }
}

// The records reach the cache in tile order, so the cache, the factors and the image do not depend on the
// thread count, splitting included (32 x 32 pixels are four tiles).
TEST(Splitting, ThreadCountDoesNotChangeTheCacheOrTheImage) {
  const Scene scene = small_scene("cornell-box", 32);
  for (const char* rr : {"adrrs", "ears", "guided+ears"}) {
    for (const char* sampler : {"independent", "sobol"}) {
      const bool guided = std::string(rr) == "guided+ears";
      const json params = {{"rr", guided ? "ears" : rr}, {"rr_leaf_samples", 10}};
      const char* algorithm = guided ? "guided" : "v1.1";
      const auto a = test::render_scene(scene, algorithm, params, 32, 3, 1, sampler);
      const auto b = test::render_scene(scene, algorithm, params, 32, 3, 2, sampler);
      EXPECT_EQ(a.stats.pass, b.stats.pass) << rr << ", " << sampler;
      EXPECT_GT(a.stats.pass["splitting_cache"]["nodes"].get<int>(), 73) << rr;
      EXPECT_EQ(a.stats.paths.indirect_rays, b.stats.paths.indirect_rays) << rr << ", " << sampler;
      for (std::size_t p = 0; p < a.film.pixel_count(); ++p) {
        ASSERT_TRUE((a.film.mean(p) == b.film.mean(p)).all()) << rr << ", " << sampler;
        ASSERT_TRUE((a.film.variance_of_mean(p) == b.film.variance_of_mean(p)).all()) << rr << ", " << sampler;
      }
    }
  }
}

// EARS spends paths where they are worth their cost: on the box (32 x 32, point filter, 256 spp) the variance
// per sample times the rays per sample falls, and the first hit's L_r is split (more B rays per camera ray).
TEST(Splitting, EarsLowersTheVarianceTimesCostOnTheBox) {
  const Scene scene = small_scene("cornell-box", 32);
  const auto measure = [&](const json& params) {
    const auto r = test::render_scene(scene, "v1.1", params, 256, 5, 0, "independent", /*point_filter=*/true);
    const std::uint32_t spp = r.stats.iterations.empty() ? 256 : r.stats.iterations.back().spp;
    double v = 0.0;
    for (std::size_t p = 0; p < r.film.pixel_count(); ++p) v += r.film.variance_of_mean(p).mean();
    v *= spp / static_cast<double>(r.film.pixel_count());
    const auto& c = r.stats.paths;
    const double rays = double(c.camera_rays + c.shadow_rays + c.indirect_rays) / double(r.stats.samples);
    return std::pair{v, rays};
  };
  const auto [var_v11, rays_v11] = measure(json::object());
  const auto [var_ears, rays_ears] = measure({{"rr", "ears"}, {"combine", "last"}});
  std::cout << "variance per sample: v1.1 " << var_v11 << ", ears " << var_ears << "; rays per sample: v1.1 "
            << rays_v11 << ", ears " << rays_ears << "; variance x cost ratio "
            << var_ears * rays_ears / (var_v11 * rays_v11) << "\n";
  EXPECT_GT(rays_ears, 1.2 * rays_v11);
  EXPECT_LT(var_ears * rays_ears, 0.9 * var_v11 * rays_v11);
}

// Bad values and keys: one line naming the key.
TEST(Splitting, BadInputNamesTheKey) {
  const auto rejects = [](const std::string& algorithm, const json& params, const std::string& key) {
    try {
      Algorithms::make(algorithm, params, "test.json");
      ADD_FAILURE() << params.dump() << " accepted";
    } catch (const ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
    }
  };
  rejects("v1.0m", {{"rr", "ears"}}, "rr");
  rejects("v0.75", {{"rr", "adrrs"}}, "rr");
  rejects("v1.1", {{"rr_depth", 2}}, "rr_depth");
  rejects("v1.1", {{"rr", "throughput"}, {"split_max", 4}}, "split_max");
  rejects("v1.1", {{"rr", "ears"}, {"split_max", 0.5}}, "split_max");
  rejects("v1.1", {{"rr", "ears"}, {"split_min", 0}}, "split_min");
  rejects("v1.1", {{"rr", "ears"}, {"rr_error", "squared"}}, "rr_error");
  rejects("v1.1", {{"rr", "adrrs"}, {"rr_error", "absolute"}}, "rr_error");
  rejects("v1.1", {{"rr", "ears"}, {"rr_memory_mb", -1}}, "rr_memory_mb");
  rejects("v1.1", {{"rr", "ears"}, {"combine", "mean"}}, "combine");
  rejects("guided", {{"rr", "ears"}, {"splitting", "adrrs"}}, "splitting");
  rejects("guided", {{"rr", "adrrs"}, {"rr_depth", -1}}, "rr_depth");
  EXPECT_EQ(
      Algorithms::make("guided", {{"rr", "ears"}, {"combine", "inverse_variance"}}, "test.json")->describe()["combine"],
      "inverse_variance");
  // v1.1 at its defaults describes itself as before (earlier runs keep their fingerprints); learnt, it learns.
  const auto plain = Algorithms::make("v1.1", json::object(), "test.json");
  EXPECT_FALSE(plain->describe().contains("rr_depth"));
  EXPECT_FALSE(plain->traits().learns);
  const auto learnt = Algorithms::make("v1.1", {{"rr", "ears"}}, "test.json");
  EXPECT_TRUE(learnt->traits().learns);
  EXPECT_EQ(learnt->describe()["rr_depth"], 0);
  EXPECT_EQ(learnt->describe()["rr_error"], "absolute");
  EXPECT_EQ(Algorithms::make("v1.1", {{"rr", "adrrs"}}, "test.json")->describe()["rr_depth"], 1);
}

}  // namespace pathlab
