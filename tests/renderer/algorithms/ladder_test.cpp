// Each algorithm is what it claims: the registry, MIS weights, ray accounting, roulette path lengths,
// and mirrors under light sampling.
#include <gtest/gtest.h>

#include "algorithms/common.h"
#include "rng.h"
#include "scene_loader.h"
#include "test_util.h"

namespace pathlab {

using algorithms::Heuristic;
using algorithms::mis_weight;

TEST(Registry, AlgorithmsListsEveryAlgorithm) {
  const auto names = Algorithms::names();
  std::string out;
  ASSERT_EQ(test::run_command(test::kBinary + " algorithms", &out), 0);
  EXPECT_EQ(std::count(out.begin(), out.end(), '\n'), static_cast<long>(names.size()));
  for (const auto& [name, info] : Algorithms::entries())
    EXPECT_NE(out.find(name + "  " + info.description + "\n"), std::string::npos) << out;
  // --json carries each algorithm's traits and effective defaults: every parameter, including those that
  // describe() leaves out at their defaults, and each of them is accepted back with the same meaning.
  ASSERT_EQ(test::run_command(test::kBinary + " algorithms --json 2>/dev/null", &out), 0);
  const json j = json::parse(out);
  ASSERT_EQ(j.size(), names.size());
  for (const json& v : j) {
    const auto& info = Algorithms::info(v["name"].get<std::string>());
    EXPECT_EQ(v["unbiased"].get<bool>(), info.traits.unbiased);
    EXPECT_EQ(v["samples_lights"].get<bool>(), info.traits.samples_lights);
    EXPECT_EQ(v["light_tracing"].get<bool>(), info.traits.light_tracing);
    const json probe = probe_params(info.traits);
    EXPECT_EQ(v["required"], probe) << info.name;
    const auto defaults = Algorithms::make(info.name, probe, "x");
    json expected = defaults->parameters();
    for (const RequiredParam& r : info.traits.required) expected[r.key] = "required";
    EXPECT_EQ(v["params"], expected) << info.name;
    json back = v["params"];
    back.update(probe);
    EXPECT_EQ(Algorithms::make(info.name, back, "x")->describe(), defaults->describe()) << info.name;
  }
  const json bdpt = Algorithms::make("bdpt", json::object(), "x")->parameters();
  EXPECT_EQ(bdpt["light_paths"], 1.0);
  EXPECT_EQ(bdpt["connection_rr"], 0.0);
  EXPECT_FALSE(Algorithms::make("bdpt", json::object(), "x")->describe().contains("light_paths"));
}

TEST(Registry, UnknownAlgorithmAndParameterAreConfigErrors) {
  try {
    Algorithms::make("v2", json::object(), "exp.json", "/algorithms/0");
    FAIL();
  } catch (const ConfigError& e) {
    std::string list;
    for (const auto& n : Algorithms::names()) list += (list.empty() ? "" : ", ") + n;
    EXPECT_EQ(std::string(e.what()),
              "exp.json: /algorithms/0/algorithm: unknown algorithm \"v2\" (registered: " + list + ")");
  }
  EXPECT_THROW(Algorithms::make("v1.1", json{{"heuristik", "power"}}, "x"), ConfigError);
  EXPECT_THROW(Algorithms::make("v1.1", json{{"q_max", 1.0}}, "x"), ConfigError);  // q bounded away from 1
  EXPECT_THROW(Algorithms::make("v0.5", json{{"rr", "constant"}, {"q", 1.0}}, "x"), ConfigError);
}

// A required parameter has no default: leaving any one of them out is a ConfigError naming its key. Only
// biased algorithms need one (what stops v0 is its bias).
TEST(Registry, RequiredParametersHaveNoDefault) {
  int required = 0;
  for (const auto& [name, info] : Algorithms::entries()) {
    EXPECT_EQ(info.traits.required.empty(), info.traits.unbiased) << name;
    for (const RequiredParam& r : info.traits.required) {
      ++required;
      json params = probe_params(info.traits);
      params.erase(r.key);
      try {
        Algorithms::make(name, params, "exp.json", "/algorithms/0");
        ADD_FAILURE() << name << " accepted a missing " << r.key;
      } catch (const ConfigError& e) {
        EXPECT_NE(std::string(e.what()).find("exp.json: /algorithms/0/params/" + std::string(r.key)), std::string::npos)
            << e.what();
      }
    }
  }
  EXPECT_GE(required, 1);  // v0's max_depth
}

TEST(Mis, WeightsOfBothStrategiesSumToOne) {
  // Densities from real configurations: a tiny and a huge light seen from random points, and BRDF
  // densities of lobes from diffuse to n = 1e5; plus extreme raw values.
  Rng rng(21, 0, 0);
  std::vector<std::pair<float, float>> pairs = {{1e-30f, 1e30f}, {0.0f, 3.0f}, {kInf, 1.0f}, {1e-38f, 1e-38f}};
  for (float radius : {1e-5f, 1e3f}) {
    SceneDesc d;
    d.materials = {Material::diffuse(Color::Constant(0.5f))};
    ShapeDesc s;
    s.kind = ShapeDesc::Kind::Sphere;
    s.center = Vec3(0, 0, 5000.0f);
    s.radius = radius;
    s.emission = Color::Ones();
    d.shapes = {s};
    const Scene scene(d);
    for (double n : {1.0, 100.0, 1e5}) {
      const Material m = Material::glossy(Color::Constant(0.1f), Color::Constant(0.9f), n);
      for (int i = 0; i < 200; ++i) {
        const Vec3 ref(rng.next_1d() * 10.0f, rng.next_1d() * 10.0f, 0.0f);
        const auto ls = scene.sample_light(ref, rng.next_2d());
        if (!ls) continue;
        const Vec3 wo = sample_cosine_hemisphere(rng.next_2d());
        pairs.push_back({ls->pdf, bsdf_pdf(m, wo, ls->wi.z() > 0 ? ls->wi : Vec3(-ls->wi))});
      }
    }
  }
  for (const auto& [pl, pb] : pairs)
    for (Heuristic h : {Heuristic::Balance, Heuristic::Power}) {
      const float sum = mis_weight(pl, pb, h) + mis_weight(pb, pl, h);
      if (pl == 0.0f && pb == 0.0f) continue;
      EXPECT_NEAR(sum, 1.0f, 1e-6f) << pl << " " << pb;
      EXPECT_GE(mis_weight(pl, pb, h), 0.0f);
    }
}

TEST(RayAccounting, RaysPerBounceOnTheCornellBox) {
  SceneDesc d = load_scene_desc(test::kSourceDir + "/configs/scenes/cornell-box.json");
  d.width = d.height = 32;
  const Scene scene(d);
  // Each bounce of v1.0m draws one luminaire sample (a shadow ray when it can contribute) and traces two
  // B rays; v1.1 and v1.0 one sample and one B ray. A path ended by roulette still traced its last B
  // ray (its hit is the one the roulette declined to shade), so the identity holds for every path.
  const std::pair<const char*, double> expect[] = {{"v1.0m", 3.0}, {"v1.1", 2.0}, {"v1.0", 2.0}};
  for (const auto& [name, per_bounce] : expect) {
    const auto r = test::render_scene(scene, name, json::object(), 64, 3);
    const auto& c = r.stats.paths;
    const double measured = static_cast<double>(c.light_samples + c.indirect_rays) / static_cast<double>(c.bounces);
    // A cosine sample exactly on the horizon is rejected (probability ~1e-7 per bounce): allow 1e-5.
    EXPECT_NEAR(measured, per_bounce, 1e-5) << name;
    EXPECT_LE(measured, per_bounce) << name;
    EXPECT_EQ(c.light_samples, c.bounces) << name;  // the Cornell box has no mirror
    EXPECT_LE(c.shadow_rays, c.light_samples) << name;
    EXPECT_GT(c.shadow_rays, c.light_samples / 2) << name;
    EXPECT_EQ(c.camera_rays, r.stats.samples) << name;
    EXPECT_GT(c.rr_terminations, 0u) << name;
  }
}

TEST(Roulette, ConstantQGivesGeometricPathLengths) {
  // In the closed furnace every ray hits, and v0.5 shades each vertex with probability q, so the number
  // of vertices K is geometric: P(K = k) = q^(k-1) (1 - q), mean 1 / (1 - q), variance q / (1 - q)^2.
  for (double q : {0.5, 0.8}) {
    const Scene scene(test::furnace_desc(0.5f, 1.0f, 16));
    const auto r = test::render_scene(scene, "v0.5", json{{"rr", "constant"}, {"q", q}}, 64, 9);
    const double n = static_cast<double>(r.stats.samples);
    const double mean = r.stats.mean_path_length();
    const double se = std::sqrt(q / ((1 - q) * (1 - q)) / n);
    EXPECT_NEAR(mean, 1.0 / (1.0 - q), 3.0 * se) << "q=" << q;
    std::vector<double> obs, exp;
    for (std::size_t k = 1; k + 1 < RenderStats::kHistogramBins; ++k) {
      obs.push_back(static_cast<double>(r.stats.path_length_histogram[k]));
      exp.push_back(n * std::pow(q, static_cast<double>(k) - 1) * (1 - q));
    }
    EXPECT_EQ(r.stats.path_length_histogram[0], 0u);
    const auto chi = test::chi_square(obs, exp);
    EXPECT_GT(chi.p_value, 0.01 / 2) << "q=" << q << " chi2=" << chi.chi2;
  }
}

namespace {
// A mirror at z = 0 that shows the camera a light quad: the centre pixel sees R Le through the mirror.
SceneDesc mirror_scene() {
  SceneDesc d;
  d.width = d.height = 9;
  d.materials = {Material::mirror(Color::Constant(0.8f)), Material::diffuse(Color::Zero())};
  ShapeDesc mirror;
  mirror.name = "mirror";
  mirror.positions = {Vec3(-10, -10, 0), Vec3(10, -10, 0), Vec3(10, 10, 0), Vec3(-10, 10, 0)};
  mirror.indices = {0, 1, 2, 0, 2, 3};
  ShapeDesc light;
  light.name = "light";
  light.material = 1;
  light.emission = Color::Constant(5.0f);
  // A 1 x 1 quad centred at (2, 0, 2) facing the origin (normal (-1, 0, -1) / sqrt 2).
  const Vec3 c(2, 0, 2), u = Vec3(1, 0, -1).normalized() * 0.5f, v(0, 0.5f, 0);
  light.positions = {c - u - v, c - u + v, c + u + v, c + u - v};
  light.indices = {0, 1, 2, 0, 2, 3};
  d.shapes = {mirror, light};
  d.camera = Camera(Vec3(-2, 0, 2), Vec3::Zero(), Vec3::UnitY(), 5.0f);
  return d;
}
}  // namespace

TEST(Mirror, LightSamplingAlgorithmsStillSeeTheLightInAMirror) {
  const Scene scene(mirror_scene());
  ASSERT_GT(scene.light_pdf(Vec3::Zero(), *scene.intersect(Ray{Vec3(0, 0, 1e-3f), Vec3(1, 0, 1).normalized(), kInf})),
            0.0f);
  const std::size_t centre = 4 * 9 + 4;
  // v1.x count the emission a mirror's B ray finds before any roulette: exact. v0.75's roulette at the
  // camera vertex makes its value 0 or R Le / q: its mean is within 4 standard errors of R Le.
  for (const char* name : {"v1.0", "v1.0m", "v1.1"}) {
    const auto r = test::render_scene(scene, name, json::object(), 16);
    EXPECT_NEAR(r.film.mean(centre)[0], 0.8 * 5.0, 1e-4) << name;
  }
  {
    const auto r = test::render_scene(scene, "v0.75", json::object(), 4096);
    EXPECT_NEAR(r.film.mean(centre)[0], 0.8 * 5.0, 4.0 * std::sqrt(r.film.variance_of_mean(centre)[0]));
  }
  // v0 and v0.5 draw directions uniformly in projected solid angle: a delta BRDF reflects nothing.
  for (const char* name : {"v0.5"}) {
    const auto r = test::render_scene(scene, name, json::object(), 16);
    EXPECT_EQ(r.film.mean(centre)[0], 0.0) << name;
  }
}

}  // namespace pathlab
