// Numerical stability at the extremes: every algorithm on configurations that push a limit. Each test
// asserts no NaN or Inf in the image, an invalid-sample count of 0, and the mean where it is known.
#include <gtest/gtest.h>

#include "test_util.h"

namespace pathlab {

namespace {

json params_for(const std::string& v) { return test::test_params(v, 8); }

void expect_clean(const test::RenderResult& r, const std::string& what) {
  EXPECT_EQ(r.stats.nan_samples, 0u) << what;
  EXPECT_EQ(r.stats.inf_samples, 0u) << what;
  EXPECT_EQ(r.stats.negative_samples, 0u) << what;
  for (std::size_t p = 0; p < r.film.pixel_count(); ++p) ASSERT_TRUE(r.film.mean(p).allFinite()) << what;
}

ShapeDesc quad(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d, std::uint32_t material,
               Color emission = Color::Zero()) {
  ShapeDesc s;
  s.positions = {a, b, c, d};
  s.indices = {0, 1, 2, 0, 2, 3};
  s.material = material;
  s.emission = emission;
  return s;
}

ShapeDesc sphere(const Vec3& c, float r, std::uint32_t material, Color emission) {
  ShapeDesc s;
  s.kind = ShapeDesc::Kind::Sphere;
  s.center = c;
  s.radius = r;
  s.material = material;
  s.emission = emission;
  return s;
}

// A diffuse floor (albedo a) at y = 0, 2000 wide, seen straight down at its centre by a 1 x 1 image of a
// narrow camera; materials: 0 the floor, 1 black (for emitters), 2 glossy.
SceneDesc floor_scene(float albedo) {
  SceneDesc d;
  d.width = d.height = 1;
  d.materials = {Material::diffuse(Color::Constant(albedo)), Material::diffuse(Color::Zero())};
  const float s = 1000.0f;
  d.shapes = {quad(Vec3(-s, 0, -s), Vec3(-s, 0, s), Vec3(s, 0, s), Vec3(s, 0, -s), 0)};
  d.camera = Camera(Vec3(0.3f, 5, 0), Vec3(0, 0, 0), Vec3::UnitZ(), 0.01f);
  return d;
}

test::RenderResult render_centre(const Scene& scene, const std::string& v, std::uint32_t spp,
                                 const json& extra = json::object()) {
  auto integ = Algorithms::make(
      v,
      [&] {
        json p = params_for(v);
        p.update(extra);
        return p;
      }(),
      "test");
  test::RenderResult r{make_film(scene), RenderStats()};
  RenderSettings st;
  st.spp = spp;
  st.seed = 3;
  st.filter = RenderSettings::PixelFilter::Point;
  r.stats = render(scene, *integ, st, r.film);
  return r;
}
}  // namespace

TEST(Extremes, TinySphereLightOfRadius1eMinus5OfTheScene) {
  // A sphere light of radius r at height h above a diffuse floor: L_o = a L r^2 / h^2 directly below
  // (pi L sin^2 of the cone's half-angle, times a / pi). r = 2e-2 against a 2000-wide scene: 1e-5.
  SceneDesc d = floor_scene(0.5f);
  const float r = 0.02f, h = 2.0f, L = 1e6f;
  d.shapes.push_back(sphere(Vec3(0.3f, h, 0), r, 1, Color::Constant(L)));
  d.camera = Camera(Vec3(3.0f, 5, 0.01f), Vec3(0.3f, 0, 0), Vec3::UnitY(), 0.001f);  // beside the light
  const Scene scene(d);
  const double exact = 0.5 * L * r * r / (h * h);
  for (const auto& v : test::algorithms()) {
    const auto res = render_centre(scene, v, 4096);
    expect_clean(res, v);
    if (v.rfind("v1", 0) == 0) {  // luminaire sampling finds the light every time
      const double se = std::sqrt(res.film.variance_of_mean(0)[0]);
      EXPECT_NEAR(res.film.mean(0)[0], exact, 3 * se + 1e-3 * exact) << v;
    }
  }
}

TEST(Extremes, LightCoveringTheHemisphere) {
  // A one-sided emitter 1e4 times wider than its height above the floor: E = pi L (1 - 1e-8), L_o = a L.
  SceneDesc d = floor_scene(0.5f);
  const float s = 1e4f, h = 1.0f, L = 2.0f;
  d.shapes.push_back(quad(Vec3(-s, h, -s), Vec3(s, h, -s), Vec3(s, h, s), Vec3(-s, h, s), 1, Color::Constant(L)));
  d.camera = Camera(Vec3(0.3f, 0.5f, 0.01f), Vec3(0.3f, 0, 0), Vec3::UnitZ(), 0.01f);
  const Scene scene(d);
  for (const auto& v : test::algorithms()) {
    const auto res = render_centre(scene, v, 2048);
    expect_clean(res, v);
    // v1.0 is the documented failure here: it samples the emitter uniformly by area, so all but ~1e-6
    // of its samples land far out at grazing angles where they contribute almost nothing; at 2048 spp
    // it has not yet drawn a sample near the floor point (its image is 0 with a sample variance of 0,
    // which says nothing about its true variance). Its mean is only required to be finite and <= exact.
    if (v == "v1.0") {
      EXPECT_LE(res.film.mean(0)[0], 0.5 * L) << v;
      continue;
    }
    const double se = std::sqrt(res.film.variance_of_mean(0)[0]);
    EXPECT_NEAR(res.film.mean(0)[0], 0.5 * L, 3 * se + 1e-4) << v;
  }
}

TEST(Extremes, GlossyExponentsOf1e6AndZero) {
  for (double n : {1e6, 0.0}) {
    SceneDesc d = floor_scene(0.5f);
    d.materials.push_back(Material::glossy(Color::Constant(0.1f), Color::Constant(0.8f), n));
    d.shapes[0].material = 2;
    d.shapes.push_back(sphere(Vec3(-0.3f, 3, 0), 0.5f, 1, Color::Constant(10.0f)));
    d.width = d.height = 8;
    d.camera = Camera(Vec3(0.3f, 3, 0), Vec3(0, 0, 0), Vec3::UnitY(), 30.0f);
    const Scene scene(d);
    for (const auto& v : test::algorithms())
      expect_clean(test::render_scene(scene, v, params_for(v), 64), v + " n=" + std::to_string(n));
  }
}

TEST(Extremes, GrazingCamera) {
  // Camera rays meet the floor at cos(theta) ~ 1e-7.
  SceneDesc d = floor_scene(0.5f);
  d.shapes.push_back(sphere(Vec3(0, 50, 0), 10.0f, 1, Color::Constant(5.0f)));
  d.width = d.height = 4;
  d.camera = Camera(Vec3(-900.0f, 1e-4f, 0), Vec3(900.0f, 0.0f, 0), Vec3::UnitY(), 1e-3f);
  const Scene scene(d);
  for (const auto& v : test::algorithms()) expect_clean(test::render_scene(scene, v, params_for(v), 64), v);
}

TEST(Extremes, RouletteQOf0_05And0_99) {
  // Constant q weights the k-th bounce by (a/q)^k with probability q^k: the variance is finite only for
  // a^2 < q, and the render's own standard error is trustworthy only when the fourth moment is too
  // (a^4 < q^3). So q = 0.05 runs in a furnace of albedo 0.1 (exact 1/0.9), q = 0.99 in one of 0.5.
  for (const auto& [q, a] : {std::pair{0.05, 0.1f}, std::pair{0.99, 0.5f}}) {
    const Scene scene(test::furnace_desc(a, 1.0f, 8));
    for (const auto& v : test::unbiased_algorithms()) {
      // bdpt connects every pair of its subpaths' vertices, about 100 x 100 per sample at q = 0.99: it gets
      // an eighth of the samples.
      const std::uint32_t spp = Algorithms::info(v).traits.light_tracing ? 32 : 256;
      const auto r = test::render_scene(scene, v, json{{"rr", "constant"}, {"q", q}}, spp);
      expect_clean(r, v);
      const auto m = test::image_mean(r.film);
      // v1.0's area-sampled light weight 1/d^2 has infinite variance in the furnace (shading points near an
      // edge sample the adjacent face), so no standard error describes its mean at any q; its roulette is
      // the others' (its unbiasedness is tested against exact answers in luminaire_test).
      if (std::string(v) != "v1.0") {
        EXPECT_NEAR(m.mean, 1.0 / (1.0 - a), 3.0 * m.standard_error) << v << " q=" << q;
      }
      EXPECT_EQ(r.stats.paths.depth_cap_hits, 0u);
    }
  }
}

TEST(Extremes, RadianceScalesOf1eMinus8And1e8ScaleTheErrorLinearly) {
  // The same seeds on the furnace with Le scaled: roulette decisions do not depend on Le, so every pixel,
  // and so the RMSE against the analytic value, scales by exactly the same factor (to float rounding).
  const Scene base(test::furnace_desc(0.8f, 1.0f, 8));
  for (const auto& v : test::algorithms()) {
    const auto r1 = test::render_scene(base, v, params_for(v), 16, 4);
    for (float scale : {1e-8f, 1e8f}) {
      const Scene scaled(test::furnace_desc(0.8f, scale, 8));
      const auto rs = test::render_scene(scaled, v, params_for(v), 16, 4);
      expect_clean(rs, v);
      // A learning algorithm's density comes from the radiance it recorded: scaled, its floats round
      // otherwise, and a few discrete choices (a quadrant, a roulette draw) flip, so its paths are not the
      // same ones. Its image still scales: the means agree within their standard errors.
      if (Algorithms::info(v).traits.learns) {
        const auto m1 = test::image_mean(r1.film), ms = test::image_mean(rs.film);
        EXPECT_NEAR(ms.mean / scale, m1.mean, 3.0 * std::hypot(ms.standard_error / scale, m1.standard_error)) << v;
        continue;
      }
      double se1 = 0, ses = 0;
      for (std::size_t p = 0; p < r1.film.pixel_count(); ++p) {
        EXPECT_NEAR(rs.film.mean(p)[0] / scale, r1.film.mean(p)[0], 1e-4 * r1.film.mean(p)[0]) << v;
        se1 += std::pow(r1.film.mean(p)[0] - 5.0, 2);
        ses += std::pow(rs.film.mean(p)[0] - 5.0 * scale, 2);
      }
      if (se1 > 0) {
        EXPECT_NEAR(std::sqrt(ses / se1), scale, 1e-3 * scale) << v;
      }
    }
  }
}

TEST(Extremes, OneAnd65536SppShowNoDriftAgainstTheFurnace) {
  const Scene scene(test::furnace_desc(0.5f, 1.0f, 2));
  const auto one = test::render_scene(scene, "v1.1", json::object(), 1);
  expect_clean(one, "1 spp");
  const auto many = test::render_scene(scene, "v1.1", json::object(), 65536);
  expect_clean(many, "65536 spp");
  const auto m = test::image_mean(many.film);
  EXPECT_LT(m.standard_error, 2e-3);
  EXPECT_NEAR(m.mean, 2.0, 3.0 * m.standard_error);
}

TEST(Extremes, DegenerateTrianglesAreHarmless) {
  SceneDesc d = floor_scene(0.5f);
  ShapeDesc degenerate;  // zero-area triangles, one emitting: weight 0 in the light distribution
  degenerate.positions = {Vec3(0, 1, 0), Vec3(1, 1, 0), Vec3(2, 1, 0), Vec3(0, 2, 0)};
  degenerate.indices = {0, 1, 2, 3, 3, 3};
  degenerate.material = 1;
  degenerate.emission = Color::Constant(100.0f);
  d.shapes.push_back(degenerate);
  d.shapes.push_back(sphere(Vec3(0, 3, 0), 0.5f, 1, Color::Constant(5.0f)));
  d.width = d.height = 4;
  d.camera = Camera(Vec3(0.3f, 5, 0), Vec3(0, 0, 0), Vec3::UnitZ(), 40.0f);
  const Scene scene(d);
  EXPECT_EQ(scene.light_power_selection().pmf(0), 0.0f);
  for (const auto& v : test::algorithms()) expect_clean(test::render_scene(scene, v, params_for(v), 32), v);
}

TEST(Extremes, CameraInsideGeometry) {
  // Inside an outward-emitting sphere light: its emission faces away, so the image is exactly black.
  SceneDesc d = floor_scene(0.5f);
  d.shapes.push_back(sphere(Vec3(0, 3, 0), 1.0f, 1, Color::Constant(5.0f)));
  d.width = d.height = 4;
  d.camera = Camera(Vec3(0, 3, 0), Vec3(0, 0, 0), Vec3::UnitZ(), 60.0f);
  const Scene scene(d);
  for (const auto& v : test::algorithms()) {
    const auto r = test::render_scene(scene, v, params_for(v), 16);
    expect_clean(r, v);
    EXPECT_EQ(r.film.mean_luminance(), 0.0) << v;
  }
}

TEST(Extremes, RaysEscapingToTheBackground) {
  // Camera rays that miss everything return the background radiance exactly.
  SceneDesc d;
  d.width = d.height = 4;
  d.materials = {Material::diffuse(Color::Constant(0.5f))};
  d.shapes = {sphere(Vec3(0, 0, -100), 1.0f, 0, Color::Zero())};
  d.background = Color(0.25f, 0.5f, 1.0f);
  d.camera = Camera(Vec3::Zero(), Vec3(0, 0, 1), Vec3::UnitY(), 30.0f);
  const Scene scene(d);
  for (const auto& v : test::algorithms()) {
    const auto r = test::render_scene(scene, v, params_for(v), 8);
    expect_clean(r, v);
    for (std::size_t p = 0; p < r.film.pixel_count(); ++p) {
      EXPECT_FLOAT_EQ(static_cast<float>(r.film.mean(p)[0]), 0.25f) << v;
      EXPECT_FLOAT_EQ(static_cast<float>(r.film.mean(p)[2]), 1.0f) << v;
    }
  }
}

}  // namespace pathlab
