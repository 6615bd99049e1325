// bdpt's photon map for the paths no connection samples (renderer/algorithms/bdpt/bdpt_photons.h): its grid
// finds exactly the photons a brute-force search finds, its density estimate is unbiased for a uniform
// photon density, it is empty (and the image unchanged) without mirrors, and on cornell-mirror the
// renders that use it agree per pixel with the unbiased bdpt reference, tested across independent renders
// (a render's samples share its map, so its own per-pixel variance is not that of its mean).
#include "algorithms/bdpt/bdpt_photons.h"

#include <gtest/gtest.h>

#include <fstream>
#include <iostream>

#include "render.h"
#include "rng.h"
#include "scene_loader.h"
#include "test_util.h"

namespace pathlab {

using namespace algorithms::bdpt;

namespace {

Photon random_photon(Rng& rng, bool tilted) {
  const Vec3 p(rng.next_1d(), rng.next_1d(), rng.next_1d());
  const Vec3 n = tilted ? Vec3(1, 0, 0) : Vec3(0, 0, rng.next_1d() < 0.5f ? 1.0f : -1.0f);
  return Photon{p, n, unit(Vec3(rng.next_1d() - 0.5f, rng.next_1d() - 0.5f, 1.0f)), Color::Constant(rng.next_1d())};
}

}  // namespace

// Random photons in the unit cube, a third of them on planes perpendicular to the query normal: the
// grid's sum equals the sum over all photons within r whose normal is within 60 degrees of the line of n.
TEST(BdptPhotons, GridFindsWhatBruteForceFinds) {
  Rng rng(3);
  std::vector<Photon> photons;
  for (int i = 0; i < 20000; ++i) photons.push_back(random_photon(rng, i % 3 == 0));
  for (const float r : {0.003f, 0.02f, 0.1f}) {
    const PhotonMap map(photons, 1000.0, r);
    for (int q = 0; q < 200; ++q) {
      const Vec3 x(rng.next_1d(), rng.next_1d(), rng.next_1d());
      const Vec3 n(0, 0, 1);
      auto f = [](const Vec3& wi) { return Color::Constant(1.0f + wi.x()); };
      Color brute = Color::Zero();
      for (const Photon& ph : photons)
        if ((ph.p - x).squaredNorm() <= r * r && std::abs(ph.n.dot(n)) >= 0.5f) brute += f(ph.wi) * ph.beta;
      brute /= static_cast<float>(1000.0 * kPi * r * r);
      const Color got = map.estimate(x, n, f);
      EXPECT_NEAR(got.x(), brute.x(), 1e-4f * std::max(1.0f, brute.x())) << "r " << r << " query " << q;
    }
  }
}

// M photons of throughput 1 uniform on the unit square (N = M paths): the estimate at a point inside has
// expectation f x (photons per area) / N = f, and a count of about M pi r^2 photons, so it is within 4 of
// its standard errors 1 / sqrt(M pi r^2) of 1.
TEST(BdptPhotons, DensityEstimateOfAUniformDensity) {
  Rng rng(5);
  constexpr int kM = 200000;
  std::vector<Photon> photons;
  for (int i = 0; i < kM; ++i)
    photons.push_back(Photon{Vec3(rng.next_1d(), rng.next_1d(), 0), Vec3(0, 0, 1), Vec3(0, 0, 1), Color::Ones()});
  const float r = 0.01f;
  const PhotonMap map(std::move(photons), kM, r);
  const double se = 1.0 / std::sqrt(kM * kPi * r * r);
  double sum = 0.0;
  constexpr int kQueries = 64;
  for (int q = 0; q < kQueries; ++q) {
    const Vec3 x(0.1f + 0.8f * (q % 8) / 7.0f, 0.1f + 0.8f * (q / 8) / 7.0f, 0);
    const double e = map.estimate(x, Vec3(0, 0, 1), [](const Vec3&) { return Color::Ones(); }).x();
    EXPECT_NEAR(e, 1.0, 4.0 * se) << "query " << q;
    sum += e;
  }
  // The disks of these queries do not overlap: their mean has standard error se / 8.
  EXPECT_NEAR(sum / kQueries, 1.0, 4.0 * se / std::sqrt(kQueries));
}

// Without a mirror no path is the map's: it stays empty, and the image is bit-identical to bdpt's without
// it (the photon paths draw from streams of their own), while their rays are counted.
TEST(BdptPhotons, NoMirrorNoPhotonsAndTheSameImage) {
  SceneDesc d = load_scene_desc(test::kSourceDir + "/configs/scenes/cornell-box.json");
  d.width = d.height = 8;
  const Scene scene(std::move(d));
  const auto plain = test::render_scene(scene, "bdpt", json::object(), 16, 3);
  const auto with = test::render_scene(scene, "bdpt", {{"sds_photons", 1.0}}, 16, 3);
  for (std::size_t p = 0; p < plain.film.pixel_count(); ++p)
    EXPECT_TRUE((plain.film.mean(p) == with.film.mean(p)).all()) << "pixel " << p;
  EXPECT_GT(with.stats.paths.light_rays, plain.stats.paths.light_rays + 8 * 8 * 16 / 2);
  PathCounters counters;
  const auto map = trace_photons(scene, algorithms::Roulette(), PassSetup{3, 0, 16, 64}, 1.0f, 0.01f, counters);
  EXPECT_EQ(map->size(), 0u);
  EXPECT_EQ(map->paths(), 64.0 * 16.0);
  EXPECT_FALSE(Algorithms::make("bdpt", {{"sds_photons", 1.0}}, "test")->independent_samples());
  EXPECT_TRUE(Algorithms::make("bdpt", json::object(), "test")->independent_samples());
}

namespace {

// Per pixel and channel, Welch's t of the mean of K renders of independent seeds (its variance from their
// spread) against an unbiased reference (its own per-pixel variance valid), Sidak-corrected alpha = 0.01
// over pixels and channels; and the same for the image mean. A render with the map shares it between its
// samples, so its own per-pixel variance is not that of its mean.
struct AcrossRenders {
  int failed = 0;
  double worst = 0.0, image_t = 0.0;
};
AcrossRenders test_across_renders(const Scene& scene, const json& params, int renders, std::uint32_t spp,
                                  const Film& ref) {
  const std::size_t n = ref.pixel_count();
  std::vector<Color3d> sum(n, Color3d::Zero()), sum_sq(n, Color3d::Zero());
  double image_sum = 0.0, image_sum_sq = 0.0;
  for (int k = 0; k < renders; ++k) {
    const auto r = test::render_scene(scene, "bdpt", params, spp, 40 + static_cast<std::uint64_t>(k));
    EXPECT_EQ(r.stats.invalid_samples() + r.stats.invalid_splats, 0u);
    double image = 0.0;
    for (std::size_t p = 0; p < n; ++p) {
      const Color3d m = r.film.mean(p);
      sum[p] += m;
      sum_sq[p] += m * m;
      image += m.mean() / static_cast<double>(n);
    }
    image_sum += image;
    image_sum_sq += image * image;
  }
  auto var_of_mean = [&](double s, double s2) {
    const double mean = s / renders;
    return std::max(0.0, (s2 / renders - mean * mean) / (renders - 1.0));
  };
  const double alpha = test::sidak(0.01, 3.0 * static_cast<double>(n));
  AcrossRenders out;
  double ref_image = 0.0, ref_image_var = 0.0;
  for (std::size_t p = 0; p < n; ++p) {
    bool pixel_failed = false;
    for (int c = 0; c < 3; ++c) {
      const double se = std::sqrt(var_of_mean(sum[p][c], sum_sq[p][c]) + ref.variance_of_mean(p)[c]);
      if (!(se > 0.0)) continue;
      const double t = std::abs(sum[p][c] / renders - ref.mean(p)[c]) / se;
      out.worst = std::max(out.worst, t);
      pixel_failed = pixel_failed || test::student_two_sided(t, renders - 1) < alpha;
    }
    out.failed += pixel_failed;
    ref_image += ref.mean(p).mean() / static_cast<double>(n);
    ref_image_var += ref.variance_of_mean(p).mean() / static_cast<double>(n * n);  // pixels independent
  }
  out.image_t = (image_sum / renders - ref_image) / std::sqrt(var_of_mean(image_sum, image_sum_sq) + ref_image_var);
  return out;
}

// A floor, a mirror wall and a small light that faces the mirror: the floor is lit only through the
// mirror (but for a strip behind the light), and the camera sees it directly and in the mirror: the
// mirror's pixels are light -> mirror -> floor -> mirror -> camera, the map's paths alone, a quarter of
// the image's light.
Scene mirrored_floor() {
  const json scene = {{"camera", {{"position", {0, 2, -1.5}}, {"look_at", {0, 0.3, 2}}, {"fov_y", 50}}},
                      {"film", {{"width", 16}, {"height", 16}}},
                      {"materials",
                       {{"white", {{"type", "diffuse"}, {"albedo", {0.7, 0.7, 0.7}}}},
                        {"black", {{"type", "diffuse"}, {"albedo", {0, 0, 0}}}},
                        {"mirror", {{"type", "mirror"}, {"reflectance", 0.9}}}}},
                      {"shapes",
                       {{{"type", "quad"},
                         {"name", "light"},
                         {"material", "black"},
                         {"emission", {10, 10, 10}},
                         {"vertices", {{-0.6, 2.0, 1.9}, {0.6, 2.0, 1.9}, {0.6, 2.8, 1.9}, {-0.6, 2.8, 1.9}}}},
                        {{"type", "quad"},
                         {"name", "floor"},
                         {"material", "white"},
                         {"vertices", {{-2, 0, -4}, {-2, 0, 2}, {2, 0, 2}, {2, 0, -4}}}},
                        {{"type", "quad"},
                         {"name", "mirror"},
                         {"material", "mirror"},
                         {"vertices", {{-2, 0, 2}, {-2, 3, 2}, {2, 3, 2}, {2, 0, 2}}}}}}};
  const auto dir = test::scratch_dir("bdpt_photons_scene");
  std::ofstream(dir / "mirrored-floor.json") << scene.dump();
  return Scene(load_scene_desc(dir / "mirrored-floor.json"));
}

}  // namespace

// The scene above, where the map carries the mirror's pixels: the renders with it agree with
// a bdpt reference of 4096 spp per pixel (at most 1% of pixels failing) and in the image mean
// (|t| < 4). Without the map's estimate (the s = 0 terms still dropped) the image mean is off by
// hundreds of standard errors.
TEST(BdptPhotons, MirroredFloorAgreesWithTheReferenceAcrossRenders) {
  const Scene scene = mirrored_floor();
  const auto ref = test::render_scene(scene, "bdpt", json::object(), 4096, 1000);
  const json params = {{"sds_photons", 0.25}, {"light_paths", 0.75}, {"inner_connections", 0.1}};
  const AcrossRenders a = test_across_renders(scene, params, 16, 128, ref.film);
  EXPECT_LE(a.failed, 256 / 100) << a.failed << " pixels failed; largest |t| " << a.worst;
  EXPECT_LT(std::abs(a.image_t), 4.0);
  PathCounters counters;
  const auto map = trace_photons(scene, algorithms::Roulette(), PassSetup{3, 0, 128, 256}, 0.25f, 0.01f, counters);
  EXPECT_GT(map->size(), 1000u);
  std::cout << "sds photons, mirrored floor: " << a.failed << " of 256 pixels failed, largest |t| " << a.worst
            << ", image mean t " << a.image_t << "; " << map->size() << " photons from " << map->paths() << " paths\n";
}

// The map is traced in blocks over the workers, each path from its own stream: the image is bit-identical
// for 1 and 2 threads.
TEST(BdptPhotons, ThreadCountDoesNotChangeTheImage) {
  SceneDesc d = load_scene_desc(test::kSourceDir + "/configs/scenes/cornell-mirror.json");
  d.width = d.height = 8;
  const Scene scene(std::move(d));
  const json params = {{"sds_photons", 4.0}};
  const auto one = test::render_scene(scene, "bdpt", params, 64, 5, 1);
  const auto two = test::render_scene(scene, "bdpt", params, 64, 5, 2);
  for (std::size_t p = 0; p < one.film.pixel_count(); ++p)
    EXPECT_TRUE((one.film.mean(p) == two.film.mean(p)).all()) << "pixel " << p;
}

// cornell-mirror, against a bdpt reference of 4096 spp, as above (the map carries 30-45% of two of its
// 16 x 16 pixels; the radius at 128 spp is 0.45% of the scene's, so its O(r^2) bias is far
// below the noise).
TEST(BdptPhotons, CornellMirrorAgreesWithTheReferenceAcrossRenders) {
  SceneDesc d = load_scene_desc(test::kSourceDir + "/configs/scenes/cornell-mirror.json");
  d.width = d.height = 16;
  const Scene scene(std::move(d));
  const auto ref = test::render_scene(scene, "bdpt", json::object(), 4096, 1000);
  const json params = {{"sds_photons", 0.25}, {"light_paths", 0.75}, {"inner_connections", 0.1}};
  const AcrossRenders a = test_across_renders(scene, params, 12, 128, ref.film);
  EXPECT_LE(a.failed, 256 / 100) << a.failed << " pixels failed; largest |t| " << a.worst;
  EXPECT_LT(std::abs(a.image_t), 4.0);
  std::cout << "sds photons, cornell-mirror: " << a.failed << " of 256 pixels failed, largest |t| " << a.worst
            << ", image mean t " << a.image_t << "\n";
}

}  // namespace pathlab
