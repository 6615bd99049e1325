// `guided` (algorithms/guiding/guided.cpp): its iteration schedule, that its variance estimate holds across
// renders whose trees differ, that it agrees with v1.1 on every scene, that it learns, and its bad input.
// (The furnace, thread-count identity, every scene and the Cornell-box agreement cover it with every
// other algorithm.)
#include <gtest/gtest.h>
#include <sys/resource.h>

#include <map>
#include <numeric>
#include <pcg_random.hpp>
#include <random>
#include <tuple>

#include "algorithms/common.h"
#include "algorithms/guiding/sd_tree.h"
#include "scene_loader.h"
#include "test_util.h"

namespace pathlab {

namespace {

Scene small_scene(const std::string& name, int res) {
  SceneDesc d = load_scene_desc(test::kSourceDir + "/configs/scenes/" + name + ".json");
  d.width = d.height = res;
  return Scene(std::move(d));
}

std::vector<std::uint32_t> schedule(std::uint32_t spp, int max_iterations) {
  std::vector<std::uint32_t> out;
  std::uint32_t done = 0;
  for (int k = 0;; ++k) {
    const IterationPlan it = next_iteration(done, spp, k, max_iterations);
    if (!it.spp) break;
    out.push_back(it.spp);
    done += it.spp;
    if (it.last) break;
  }
  return out;
}

}  // namespace

TEST(GuidedSchedule, IterationsDoubleAndTheLastTakesTheRest) {
  using V = std::vector<std::uint32_t>;
  EXPECT_EQ(schedule(1, 16), V({1}));
  EXPECT_EQ(schedule(4, 16), V({1, 1, 2}));
  EXPECT_EQ(schedule(64, 16), V({1, 1, 2, 4, 8, 16, 32}));
  EXPECT_EQ(schedule(12, 16), V({1, 1, 2, 8}));  // 1, 1, 2, 4, 4 would end on a smaller iteration
  EXPECT_EQ(schedule(64, 3), V({1, 1, 62}));
  for (std::uint32_t spp = 1; spp <= 3000; ++spp) {
    const V s = schedule(spp, 16);
    ASSERT_EQ(std::accumulate(s.begin(), s.end(), 0u), spp);
    if (s.size() > 1) {
      ASSERT_GE(s.back(), s[s.size() - 2]) << spp;
    }
  }
  // Within a time budget, at a steady 1 ms per spp: the same doubling, and the last fills the rest.
  std::uint32_t done = 0;
  int k = 0;
  for (;; ++k) {
    const IterationPlan it = next_timed_iteration(done, 0.001 * done, 1.0, k, 16);
    if (!it.spp) break;
    done += it.spp;
    if (it.last) break;
  }
  EXPECT_GE(done, 990u);
  EXPECT_LE(done, 1000u);
  // With a preparation of 20 ms per iteration besides the 1 ms per spp (2% of the budget each), the latest
  // iteration's rate and preparation fill the budget to within 3%; the average rate, inflated by the first
  // iterations' preparations, stops at 62%.
  for (const bool latest : {true, false}) {
    double t = 0.0, rate = 0.0;
    done = 0;
    for (k = 0;; ++k) {
      const IterationPlan it = next_timed_iteration(done, t, 1.0, k, 16, latest ? rate : 0.0, latest ? 0.02 : 0.0);
      if (!it.spp) break;
      t += 0.02 + 0.001 * it.spp;
      rate = 0.001;
      done += it.spp;
      if (it.last) break;
    }
    if (latest) {
      EXPECT_GT(t, 0.97);
    } else {
      EXPECT_LT(t, 0.7);
    }
    EXPECT_LE(t, 1.0);
    std::cout << (latest ? "latest" : "average") << " rate: " << done << " spp in " << t << " s of 1 s\n";
  }
}

// The MIS weight of a light sample needs the density B would give its direction: the BRDF's (pdf_brdf) and,
// in guided, the guide's, both at DirectLightSample::wi, the direction from x to the sample. It is that
// direction exactly (pdf_brdf is the BRDF's density there, bit for bit), and not the shadow ray's, which
// runs between the two offset ends and differs from it by about 1e-5 rad here: near a D-tree cell's edge
// the guide's density would differ between the two, and the weights of one direction would not sum to 1.
TEST(Guided, TheLightSampleNamesTheDirectionOfItsBDensities) {
  const Scene scene = small_scene("cornell-glossy", 16);
  const auto sampler = create_sampler({"independent", json::object()}, {5, 0, 1});
  PathCounters counters;
  algorithms::PathContext ctx{scene, *sampler, counters};
  int samples = 0, shifted = 0;
  for (int i = 0; i < 4000; ++i) {
    sampler->start_pixel_sample(static_cast<std::uint64_t>(i), 0);
    const Vec2 u = sampler->next_2d();
    const Ray ray = scene.camera().generate_ray(u.x() * 16.0f, u.y() * 16.0f, 16, 16);
    const auto hit = scene.intersect(ray, true);
    if (!hit || scene.is_emitter(*hit)) continue;
    const auto x = algorithms::make_shading_point(scene, *hit, -ray.d);
    const auto ls = algorithms::draw_direct_light(ctx, x);
    if (!ls) continue;
    ++samples;
    EXPECT_NEAR(ls->wi.norm(), 1.0f, 1e-6f);
    EXPECT_EQ(ls->pdf_brdf, bsdf_pdf(*x.material, x.wo_local, x.frame.to_local(ls->wi)));
    const float angle = std::acos(std::clamp(ls->wi.dot(ls->shadow.d), -1.0f, 1.0f));
    EXPECT_LT(angle, 1e-3f);
    shifted += ls->wi != ls->shadow.d;
  }
  EXPECT_GT(samples, 1000);
  EXPECT_GT(shifted, samples / 2);  // the two directions differ for most samples
}

TEST(Guided, RenderStatsListTheIterationsAndTheTree) {
  const Scene scene = small_scene("cornell-occluded", 16);
  const auto r = test::render_scene(scene, "guided", json{{"spatial_threshold", 20}}, 64, 3);
  ASSERT_EQ(r.stats.iterations.size(), 7u);
  EXPECT_EQ(r.stats.iterations.back().spp, 32u);
  EXPECT_EQ(r.stats.samples, 64u * 16 * 16);
  const json tree = r.stats.to_json()["pass"]["sd_tree"];
  EXPECT_GT(tree["spatial_leaves"].get<int>(), 8);  // the threshold of 20 sqrt(spp) records splits it
  EXPECT_GT(tree["dtree_depth"].get<int>(), 2);     // and the D-trees refine toward the lit ceiling
  EXPECT_LE(tree["peak_bytes"].get<std::size_t>(), std::size_t{64} << 20);
  // last (the default): the last iteration's 32 samples alone.
  for (std::size_t p = 0; p < r.film.pixel_count(); ++p) ASSERT_EQ(r.film.count(p), 32u);
  for (std::size_t k = 0; k + 1 < r.stats.iterations.size(); ++k) EXPECT_EQ(r.stats.iterations[k].weight, 0.0) << k;
  // inverse_variance predicts an iteration's weight from the one before: the first iteration, and the two
  // after an iteration of one sample per pixel (no variance estimate), weigh 0: 64 - 1 - 1 - 2.
  const auto iv =
      test::render_scene(scene, "guided", json{{"spatial_threshold", 20}, {"combine", "inverse_variance"}}, 64, 3);
  for (std::size_t p = 0; p < iv.film.pixel_count(); ++p) ASSERT_EQ(iv.film.count(p), 60u);
  for (int k = 0; k < 3; ++k) EXPECT_EQ(iv.stats.iterations[k].weight, 0.0) << k;
  EXPECT_GT(iv.stats.iterations[3].weight, 0.0);
}

// Every combination is unbiased, and so is splitting: over 64 seeds of the furnace (16 x 16, 256 spp, exact
// value 5), the mean of the image means is 5 within 3 of its standard errors (two-sided, alpha = 0.0027 per
// case). Weighing an iteration by its own variance failed this (z = -3.4 over 24 seeds at 32 x 32).
TEST(Guided, EveryCombinationIsUnbiasedOnTheFurnace) {
  const Scene scene = small_scene("furnace", 16);
  for (const json& params : {json{{"combine", "last"}}, json{{"combine", "inverse_variance"}},
                             json{{"combine", "last"}, {"splitting", "weight_window"}, {"brdf_probability", 0.2}},
                             json{{"combine", "last"}, {"learn_brdf_probability", false}}, json{{"splitting", "adrrs"}},
                             json{{"splitting", "adrrs_split"}}}) {
    const std::string combine = params.dump();
    constexpr int kSeeds = 64;
    double s = 0.0, s2 = 0.0;
    for (int seed = 1; seed <= kSeeds; ++seed) {
      const auto r = test::render_scene(scene, "guided", params, 256, seed);
      double m = 0.0;
      for (std::size_t p = 0; p < r.film.pixel_count(); ++p) m += r.film.mean(p).mean();
      m /= static_cast<double>(r.film.pixel_count());
      s += m;
      s2 += m * m;
    }
    const double mean = s / kSeeds;
    const double se = std::sqrt((s2 - s * s / kSeeds) / (kSeeds - 1) / kSeeds);
    std::cout << combine << ": furnace mean " << mean << " +- " << se << " (z = " << (mean - 5.0) / se << ")\n";
    EXPECT_LT(std::abs(mean - 5.0), 3.0 * se) << combine << ": " << mean << " +- " << se;
    EXPECT_LT(se, 0.02) << combine;
  }
}

// The records reach the tree in tile order, so the trees, and the images drawn from them, do not depend on the
// thread count: 32 x 32 pixels are four tiles, and the low threshold splits the tree in space.
TEST(Guided, ThreadCountDoesNotChangeTheTreeOrTheImage) {
  const Scene scene = small_scene("cornell-occluded", 32);
  for (const char* sampler : {"independent", "sobol", "sobol+splitting", "independent+adrrs"}) {
    json params = {{"spatial_threshold", 20}};
    if (std::string(sampler) == "sobol+splitting") {
      params["splitting"] = "weight_window";
      params["brdf_probability"] = 0.2;
      sampler = "sobol";
    } else if (std::string(sampler) == "independent+adrrs") {
      params["splitting"] = "adrrs";
      sampler = "independent";
    }
    const auto a = test::render_scene(scene, "guided", params, 16, 3, 1, sampler);
    const auto b = test::render_scene(scene, "guided", params, 16, 3, 2, sampler);
    EXPECT_EQ(a.stats.pass, b.stats.pass) << sampler;
    EXPECT_GT(a.stats.pass["sd_tree"]["spatial_leaves"].get<int>(), 4) << sampler;
    for (std::size_t p = 0; p < a.film.pixel_count(); ++p) {
      ASSERT_TRUE((a.film.mean(p) == b.film.mean(p)).all()) << sampler;
      ASSERT_TRUE((a.film.variance_of_mean(p) == b.film.variance_of_mean(p)).all()) << sampler;
    }
  }
}

// Each render trains its own tree, so renders with different seeds differ in their trees as well as their
// samples; the variance of a pixel across them must still be what each render reports (the martingale
// argument of guided.cpp's header). Per combination: 32 seeds of a 24 x 24 render of cornell-occluded;
// R = sum over pixels and channels of the across-seed variance / sum of the mean reported variance, with
// its standard error from the pixels' spread (pixels are uncorrelated, a pixel's channels are not); |R - 1| must be below 4 standard errors, and
// the standard error below 0.05 so that the test can tell a factor of 1.2.
TEST(Guided, VarianceAcrossSeedsMatchesTheRendersOwnVariance) {
  const Scene scene = small_scene("cornell-occluded", 24);
  for (const char* combine : {"last", "inverse_variance"}) {
    const json params = {{"spatial_threshold", 20}, {"combine", combine}};
    constexpr int kSeeds = 64;
    std::vector<test::RenderResult> r;
    for (int seed = 1; seed <= kSeeds; ++seed)
      r.push_back(test::render_scene(scene, "guided", params, 64, seed, 0, "independent", true));
    // Per pixel and channel (a channel average's variance is not the average of the channels' variances).
    std::vector<double> across, predicted;
    for (std::size_t p = 0; p < r[0].film.pixel_count(); ++p)
      for (int c = 0; c < 3; ++c) {
        double s = 0.0, s2 = 0.0, v = 0.0;
        for (const auto& x : r) {
          const double m = x.film.mean(p)[c];
          s += m;
          s2 += m * m;
          v += x.film.variance_of_mean(p)[c];
        }
        across.push_back((s2 - s * s / kSeeds) / (kSeeds - 1));
        predicted.push_back(v / kSeeds);
      }
    const double a = std::accumulate(across.begin(), across.end(), 0.0);
    const double b = std::accumulate(predicted.begin(), predicted.end(), 0.0);
    const double ratio = a / b;
    double spread = 0.0;  // of the residuals summed per pixel: its channels are correlated
    for (std::size_t p = 0; p < across.size(); p += 3) {
      double residual = 0.0;
      for (std::size_t c = p; c < p + 3; ++c) residual += across[c] - ratio * predicted[c];
      spread += residual * residual;
    }
    const double se = std::sqrt(spread) / b;
    EXPECT_LT(se, 0.05) << combine;
    EXPECT_LT(std::abs(ratio - 1.0), 4.0 * se) << combine << ": ratio " << ratio << " +- " << se;
    std::cout << combine << ": variance across seeds / reported = " << ratio << " +- " << se << "\n";
  }
}

// guided against v1.1 on every scene (16 x 16, pixel centres): the image means agree in a two-sided z-test
// at alpha = 0.01, Sidak over the scenes, and the per-pixel z-test of AgreementTest passes on 99% of the
// pixels.
TEST(Guided, AgreesWithV11OnEveryScene) {
  std::vector<std::string> scenes;
  for (const auto& e : std::filesystem::directory_iterator(test::kSourceDir + "/configs/scenes"))
    if (e.path().extension() == ".json") scenes.push_back(e.path().stem().string());
  std::sort(scenes.begin(), scenes.end());
  ASSERT_GE(scenes.size(), 9u);
  const double alpha = test::sidak(0.01, static_cast<double>(scenes.size()));
  for (const auto& name : scenes) {
    const Scene scene = small_scene(name, 16);
    const auto ref = test::render_scene(scene, "v1.1", json::object(), 4096, 1001, 0, "independent", true);
    // 4096 samples per pixel, of which the last iteration (the default combination) takes 2048: a pixel's
    // z-test needs its rare bright samples (below) to show in its own variance.
    const auto g =
        test::render_scene(scene, "guided", json{{"spatial_threshold", 50}}, 4096, 5, 0, "independent", true);
    const auto a = test::image_mean(g.film), b = test::image_mean(ref.film);
    const double z = (a.mean - b.mean) / std::hypot(a.standard_error, b.standard_error);
    EXPECT_GT(test::normal_two_sided(z), alpha)
        << name << ": " << a.mean << " +- " << a.standard_error << " against " << b.mean << " +- " << b.standard_error;
    // On cornell-door the bounce weight f cos / p_B reaches albedo / a wherever the guide has no mass, and
    // the second moment of a bounce exceeds 1: its pixels are heavy-tailed (a few samples carry most of a
    // pixel's value), so a pixel's own variance estimate is not a valid z-test scale even at 4096 spp. Its image
    // mean is tested above.
    if (name == "cornell-door") continue;
    const auto px = test::pixel_z_test(g.film, ref.film, test::sidak(0.01, 3.0 * 16 * 16));
    EXPECT_LE(px.failed, static_cast<int>(0.01 * 16 * 16)) << name << px.report;
    EXPECT_EQ(g.stats.invalid_samples(), 0u) << name;
  }
}

// The memory bound: a 512 x 512 render with the default parameters peaks at 256 MB or less (this test's
// process: one test per process under ctest).
TEST(Guided, A512SquaredRenderStaysWithin256MB) {
  const Scene scene = small_scene("cornell-occluded", 512);
  const auto r = test::render_scene(scene, "guided", json::object(), 8, 1);
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  const double mb = static_cast<double>(u.ru_maxrss) / 1024.0;
  EXPECT_LE(mb, 256.0);
  EXPECT_LE(r.stats.pass["sd_tree"]["peak_bytes"].get<double>(), 64.0 * 1024 * 1024);
  std::cout << "peak resident set " << mb << " MB; tree " << r.stats.pass["sd_tree"].dump() << "\n";
}

TEST(Guided, ParametersOutOfRangeAreRejectedWithTheKey) {
  const std::vector<std::pair<json, std::string>> bad = {{{{"brdf_probability", 0}}, "brdf_probability"},
                                                         {{{"brdf_probability", 1}}, "brdf_probability"},
                                                         {{{"brdf_probability", -0.5}}, "brdf_probability"},
                                                         {{{"rho", 0}}, "rho"},
                                                         {{{"rho", 1.5}}, "rho"},
                                                         {{{"spatial_threshold", 0}}, "spatial_threshold"},
                                                         {{{"max_iterations", 0}}, "max_iterations"},
                                                         {{{"max_iterations", 33}}, "max_iterations"},
                                                         {{{"max_memory_mb", 0}}, "max_memory_mb"},
                                                         {{{"combine", "average"}}, "combine"},
                                                         {{{"guide", true}}, "guide"}};
  for (const auto& [params, key] : bad) {
    try {
      Algorithms::make("guided", params, "test.json", "/algorithms/0");
      ADD_FAILURE() << params.dump() << " was accepted";
    } catch (const ConfigError& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find("test.json"), std::string::npos) << what;
      EXPECT_NE(what.find(key), std::string::npos) << what;
      EXPECT_EQ(what.find('\n'), std::string::npos) << what;
    }
  }
  std::string out;
  const int status = test::run_command(
      "cd " + test::kSourceDir + " && " + test::kBinary +
          " render --scene configs/scenes/cornell-occluded.json --algorithm guided --set rho=0 --spp 1 --out " +
          (test::scratch_dir("guided_bad") / "x.exr").string(),
      &out);
  EXPECT_EQ(status, 2) << out;
  EXPECT_EQ(std::count(out.begin(), out.end(), '\n'), 1) << out;
  EXPECT_NE(out.find("rho"), std::string::npos) << out;
}

}  // namespace pathlab

namespace pathlab {

namespace {

// A diffuse floor (z = 0, 4 x 4 m, albedo 0.7) seen from above, under square emitters facing it (each
// {name, emission, vertices}), whose backs are black, and nothing else: the incident radiance at a floor
// point is exactly Le where a ray meets an emitter's front and 0 everywhere else.
Scene floor_under(int res, const std::vector<std::tuple<std::string, float, json>>& lamps, const std::string& name) {
  json shapes = json::array({{{"type", "quad"},
                              {"name", "floor"},
                              {"material", "floor"},
                              {"vertices", {{-2, -2, 0}, {2, -2, 0}, {2, 2, 0}, {-2, 2, 0}}}}});
  for (const auto& [lamp, le, vertices] : lamps)
    shapes.push_back(
        {{"type", "quad"}, {"name", lamp}, {"material", "black"}, {"emission", le}, {"vertices", vertices}});
  const json root = {
      {"camera", {{"position", {0, -4, 3}}, {"look_at", {0, 0, 0}}, {"up", {0, 0, 1}}, {"fov_y", 50}}},
      {"film", {{"width", res}, {"height", res}}},
      {"materials",
       {{"floor", {{"type", "diffuse"}, {"albedo", 0.7}}}, {"black", {{"type", "diffuse"}, {"albedo", 0}}}}},
      {"shapes", shapes}};
  return Scene(parse_scene_desc(root, name + " (guided_test.cpp)"));
}

// Two lamps (no surface sees a lit one but the floor, which sees none).
Scene lamps_over_a_floor(int res) {
  return floor_under(res,
                     {{"high", 20.0f, {{0.6, 0.1, 1.5}, {0.6, 0.9, 1.5}, {1.4, 0.9, 1.5}, {1.4, 0.1, 1.5}}},
                      {"low", 10.0f, {{-2, -1.5, 0.8}, {-2, -0.5, 0.8}, {-1, -0.5, 0.8}, {-1, -1.5, 0.8}}}},
                     "lamps-over-a-floor");
}

constexpr int kBins = 16;  // per side of the cylindrical square: 256 bins of equal solid angle

// The normalised incident radiance over the bins, summed over the floor points the camera sees through a
// res x res grid of pixel centres whose point lies in spatial leaf `leaf` (every leaf when the tree is
// null), each bin integrated by a stratified 2 x 2 grid of rays: what the leaf's records estimate.
std::vector<double> incident_radiance_bins(const Scene& scene, int res, const guiding::SDTree* tree, std::uint32_t leaf,
                                           int supersample = 1) {
  res *= supersample;
  std::vector<double> bins(kBins * kBins, 0.0);
  pcg32 rng(11);
  std::uniform_real_distribution<float> jitter(0.0f, 1.0f);
  for (int y = 0; y < res; ++y)
    for (int x = 0; x < res; ++x) {
      const Ray camera = scene.camera().generate_ray(x + 0.5f, y + 0.5f, res, res);
      const auto hit = scene.intersect(camera);
      if (!hit || scene.is_emitter(*hit) || (tree && tree->leaf_of(hit->p) != leaf)) continue;
      for (int b = 0; b < kBins * kBins; ++b)
        for (int s = 0; s < 4; ++s) {
          const Vec2 u{(b % kBins + (s % 2 + jitter(rng)) / 2.0f) / kBins,
                       (b / kBins + (s / 2 + jitter(rng)) / 2.0f) / kBins};
          const Vec3 d = guiding::square_to_direction(u);
          if (d.dot(hit->ng) <= 0.0f) continue;
          if (const auto y_hit = scene.intersect(scene.spawn_ray(*hit, d)))
            bins[static_cast<std::size_t>(b)] += luminance(scene.emitted(*y_hit, -d));
        }
    }
  const double total = std::accumulate(bins.begin(), bins.end(), 0.0);
  EXPECT_GT(total, 0.0);
  for (double& v : bins) v /= total;
  return bins;
}

// A D-tree's probability of each bin, by a 64 x 64 midpoint grid per bin.
std::vector<double> guide_bins(const guiding::DTreeDensity& g) {
  constexpr int kSub = 64, kGrid = kBins * kSub;  // 1024 x 1024: exact to depth 10
  std::vector<double> bins(kBins * kBins, 0.0);
  for (int j = 0; j < kGrid; ++j)
    for (int i = 0; i < kGrid; ++i)
      bins[static_cast<std::size_t>((i / kSub) + kBins * (j / kSub))] +=
          g.pdf({(i + 0.5f) / kGrid, (j + 0.5f) / kGrid}) / (double(kGrid) * kGrid);
  return bins;
}

double total_variation(const std::vector<double>& p, const std::vector<double>& q) {
  double d = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i) d += std::abs(p[i] - q[i]);
  return 0.5 * d;
}

}  // namespace

// The guide learns the incident radiance: at the floor's centre in lamps_over_a_floor, the sampling D-tree
// of the last iteration (learnt from the one before it, a quarter of the samples) converges bin by bin to
// the normalised incident radiance of its leaf's floor points (incident_radiance_bins, 8 x 8 points per
// pixel), in total variation over 256 bins of equal solid angle. Measured at 32 x 32, independent sampler,
// seed 3, after 16 / 64 / 256 / 1024 training samples per pixel (16k / 65k / 262k / 1M records in all), with
// the cosine density of a BRDF sample at 0.24 for scale:
//   spatial_threshold 12000 (1 or 2 leaves): 0.17 / 0.098 / 0.066 / 0.054;
//   spatial_threshold 1000 (4 to 31 leaves): 0.59 / 0.19 / 0.19 / 0.034;
//   spatial_threshold 20 (250 to 1836 leaves, c sqrt(n) = 20 sqrt(n) records each): 0.60 / 0.60 / 0.30 / 0.21
// (renderer 0.8.6; 0.8.5's, with the hierarchical warp, were within 0.03 of these).
// Over seeds 3 to 6 at 1024 training spp and threshold 12000 (renderer 0.8.5), the four guides' mean is 0.042 from the truth
// and two guides 0.051 from each other: about 0.035 is the D-trees' resolution (a coarse quadrant across an
// emitter's edge spreads its energy over bins the emitter misses), the rest noise. A guide keyed to the wrong
// direction or leaf would miss the emitters (distance near 1). Asserted: below 0.08 after 1024 training spp
// and below half of the first distance, for 12000 and 1000; and with 20, a leaf's few records give a guide
// at least twice as far (the noisy-guide failure the experiments' spatial_threshold must avoid).
TEST(Guided, TheLearntGuideConvergesToTheIncidentRadianceBinByBin) {
  constexpr int kRes = 32;
  const Scene scene = lamps_over_a_floor(kRes);
  std::map<double, std::vector<double>> distance;
  for (const double threshold : {12000.0, 1000.0, 20.0}) {
    for (const std::uint32_t spp : {64u, 256u, 1024u, 4096u}) {
      // The fraction fixed at 0.5: what is measured is the tree.
      auto algorithm =
          Algorithms::make("guided", json{{"spatial_threshold", threshold}, {"learn_brdf_probability", false}}, "test");
      Film film = make_film(scene);
      RenderSettings st;
      st.spp = spp;
      st.seed = 3;
      std::unique_ptr<RenderPass> pass;
      st.last_pass = &pass;
      const RenderStats stats = render(scene, *algorithm, st, film);
      const auto* guide = dynamic_cast<const guiding::GuidePass*>(pass.get());
      ASSERT_NE(guide, nullptr);
      const std::uint32_t leaf = guide->tree().leaf_of(Vec3::Zero());
      const auto truth = incident_radiance_bins(scene, kRes, &guide->tree(), leaf, 8);
      distance[threshold].push_back(total_variation(guide_bins(guide->tree().leaf(leaf).sampling), truth));
      std::cout << "spatial_threshold " << threshold << ", " << guide->tree().leaves() << " leaves, after "
                << stats.iterations[stats.iterations.size() - 2].spp << " training spp: total variation "
                << distance[threshold].back() << "\n";
    }
  }
  for (const double threshold : {12000.0, 1000.0}) {
    EXPECT_LT(distance[threshold].back(), 0.08) << threshold;
    EXPECT_LT(distance[threshold].back(), 0.5 * distance[threshold].front()) << threshold;
  }
  EXPECT_GT(distance[20.0].back(), 2.0 * distance[1000.0].back());
}

// One small lamp, 0.5 m on a side (0.04 sr from below it), 2.5 m above the floor.
Scene small_lamp_over_a_floor(int res) {
  return floor_under(
      res, {{"lamp", 20.0f, {{-0.25, -0.25, 2.5}, {-0.25, 0.25, 2.5}, {0.25, 0.25, 2.5}, {0.25, -0.25, 2.5}}}},
      "small-lamp-over-a-floor");
}

// The guide learns where the light is: direct light alone (max_depth 1) from small_lamp_over_a_floor's lamp,
// estimated by B alone (no luminaire sample, next_event false, a = 0.5), has a per-sample mean squared error
// against v1.1's (next-event estimation, 4096 spp, another seed) at least 10 times below BRDF sampling's (v0.75
// at the same depth; per sample: the MSE times the samples the image averages, the last iteration's for
// guided), at 32 x 32 and 4096 spp, with spatial_threshold 100 and both of Müller 2019's filters. Measured
// (seeds 7 and 8): 19.4 and 19.3. With fewer records per leaf the guide has holes: quadrants that drew no
// record in an iteration get density 0 in the next, and a BRDF-drawn ray that finds the lamp there weighs
// 1 / a times its BRDF weight. Without the filters the ratio was 2.1 (and about 4 in isolation at 4096 spp,
// spatial_threshold 1000); at 1024 spp 7.7 and 5.8. The test this replaces (cornell-small-light at 24 x 24,
// 256 spp, the film's variance estimates) passed at 1104 times because its guide had lost the light: its
// image mean was 0.00047 against the reference's 0.0286, a variance estimate that saw no hit.
TEST(Guided, ItsBRayAloneFindsASmallLightTenTimesBetterThanTheBrdf) {
  const Scene scene = small_lamp_over_a_floor(32);
  const json depth = {{"max_depth", 1}};
  constexpr std::uint32_t kSpp = 4096;
  const auto ref = test::render_scene(scene, "v1.1", depth, kSpp, 99, 0, "independent", true);
  const auto brdf = test::render_scene(scene, "v0.75", depth, kSpp, 7, 0, "independent", true);
  json params = depth;
  params.update(json{{"next_event", false},
                     {"brdf_probability", 0.5},
                     {"combine", "last"},
                     {"spatial_threshold", 100},
                     {"learn_brdf_probability", false},
                     {"spatial_filter", "stochastic_box"},
                     {"directional_filter", "box"}});
  const auto guided = test::render_scene(scene, "guided", params, kSpp, 7, 0, "independent", true);
  double eb = 0.0, eg = 0.0;
  for (std::size_t p = 0; p < brdf.film.pixel_count(); ++p) {
    eb += (brdf.film.mean(p) - ref.film.mean(p)).square().mean();
    eg += (guided.film.mean(p) - ref.film.mean(p)).square().mean();
  }
  const double ratio = eb * kSpp / (eg * guided.stats.iterations.back().spp);
  std::cout << "direct light by B alone: per-sample MSE, BRDF over guided = " << ratio << "\n";
  EXPECT_GT(ratio, 10.0);
  // The same light: the same image within the noise.
  const auto a = test::image_mean(guided.film), b = test::image_mean(ref.film);
  EXPECT_LT(std::abs(a.mean - b.mean), 4.0 * std::hypot(a.standard_error, b.standard_error));
}

}  // namespace pathlab
