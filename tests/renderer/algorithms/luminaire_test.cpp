// Direct lighting against exact answers, through every registered algorithm: a diffuse receiver (albedo a)
// on the plane y = 0 under one luminaire whose own material is black, so the outgoing radiance is exactly
// a / pi E with E the irradiance:
//   polygon (Lambert's formula; Arvo 1995, eq. 3.1-3.3): E = L / 2 |sum_i Theta_i (Gamma_i . n)|, Theta_i
//     the angle the edge (v_i, v_i+1) subtends at the receiver and Gamma_i the unit normal of the plane
//     through the receiver and that edge, valid for a polygon wholly above the receiver's horizon;
//   sphere of radius r whose centre is at distance d and angle theta from the normal, wholly above the
//     horizon: E = pi L (r / d)^2 cos theta.
// Each estimate passes a two-sided z-test against the exact value (independent samples of the
// `independent` sampler), Sidak-corrected alpha = 0.01 over every (case, configuration) pair: 21 cases x
// (6 algorithms + the 3 that sample luminaires again with solid-angle sampling), |z| < 3.9, where a bound
// of 3 standard errors would flag a correct pair in about every fourth run of this suite.
// The algorithms that sample luminaires also resolve 0.1% (3 standard errors <= 0.1% of the value), which is
// the size of the loss that shadow rays stopping on their own light caused at (0.8, 0, 0). And every
// luminaire sample from the receiver, whose segment is clear of other geometry, is unoccluded.
#include <gtest/gtest.h>

#include <cmath>
#include <sstream>

#include "rng.h"
#include "test_util.h"

namespace pathlab {

namespace {
constexpr float kAlbedo = 0.5f;
constexpr float kLe = 10.0f;

struct LuminaireCase {
  std::string name;
  Vec3 receiver;              // on the plane y = 0, normal +y
  std::vector<Vec3> polygon;  // counter-clockwise seen from the lit side; empty for a sphere
  Vec3 center = Vec3::Zero();
  float radius = 0.0f;
  bool quad = false;  // the polygon as a "quad" shape: one luminaire (a parallelogram), else its triangles
};

void PrintTo(const LuminaireCase& c, std::ostream* os) { *os << c.name; }

std::vector<Vec3> square(const Vec3& c, const Vec3& du, const Vec3& dv) {
  return {c - du - dv, c + du - dv, c + du + dv, c - du + dv};
}

// A face-down unit square at height 1, tilted lights, triangles, slivers and lights far to the side (down
// to 10 degrees of elevation), as triangles and as one quad luminaire (rectangles and parallelograms), and
// sphere lights seen from the side.
std::vector<LuminaireCase> cases() {
  const Vec3 x(0.5f, 0, 0), z(0, 0, 0.5f);
  std::vector<LuminaireCase> c;
  // square(c, du, dv) has the normal du x dv; (x, z) gives -y (face down).
  c.push_back({"SquareOverhead", Vec3(0, 0, 0), square(Vec3(0, 1, 0), x, z)});
  c.push_back({"SquareAt0_8", Vec3(0.8f, 0, 0), square(Vec3(0, 1, 0), x, z)});
  c.push_back({"SquareAt1_2", Vec3(1.2f, 0, 0), square(Vec3(0, 1, 0), x, z)});
  c.push_back({"SquareAt2", Vec3(2, 0, 0), square(Vec3(0, 1, 0), x, z)});
  // Elevation of the centre atan(1 / 5.6) = 10.1 degrees.
  c.push_back({"SquareFarSide10deg", Vec3(5.6f, 0, 0.3f), square(Vec3(0, 1, 0), x, z)});
  // Tilted 45 degrees toward the receiver at +x: normal (1, -1, 0) / sqrt 2.
  const Vec3 tilt = Vec3(0.5f, 0.5f, 0) * std::sqrt(0.5f);
  c.push_back({"SquareTilted45", Vec3(1.5f, 0, 0), square(Vec3(0, 1.5f, 0), tilt, z)});
  // Facing the receiver almost edge-on: normal 80 degrees from -y, toward +x.
  const float a = 80.0f * kPi / 180.0f;
  const Vec3 steep = Vec3(std::cos(a), std::sin(a), 0) * 0.5f;
  c.push_back({"SquareSteep80", Vec3(3, 0, 0), square(Vec3(0, 1, 0), steep, z)});
  c.push_back(
      {"TriangleOverhead", Vec3(0.2f, 0, -0.1f), {Vec3(-0.5f, 1, -0.5f), Vec3(0.5f, 1, -0.5f), Vec3(0, 1, 0.6f)}});
  c.push_back(
      {"TriangleFarSide", Vec3(4, 0, 1), {Vec3(-0.5f, 0.8f, -0.5f), Vec3(0.5f, 0.8f, -0.5f), Vec3(0, 0.8f, 0.6f)}});
  // Long slivers (40:1), one across the view and one along it.
  c.push_back({"SliverAcross",
               Vec3(2, 0, 0),
               {Vec3(-0.025f, 1, -1), Vec3(0.025f, 1, -1), Vec3(0.025f, 1, 1), Vec3(-0.025f, 1, 1)}});
  c.push_back({"SliverAlong",
               Vec3(2.5f, 0, 0),
               {Vec3(-1, 1, -0.025f), Vec3(1, 1, -0.025f), Vec3(1, 1, 0.025f), Vec3(-1, 1, 0.025f)}});
  // The same as quads, each one luminaire: rectangles (spherical-rectangle sampling) and parallelograms
  // (two spherical triangles, one chosen by its solid angle).
  for (LuminaireCase q : {c[0], c[2], c[4], c[5], c[10]}) {
    q.name = "Rectangle" + q.name;
    q.quad = true;
    c.push_back(q);
  }
  const Vec3 shear = z + 0.6f * x;  // a parallelogram with edges at 50 degrees
  c.push_back({"ParallelogramOverhead", Vec3(0.1f, 0, 0), square(Vec3(0, 1, 0), x, shear), Vec3::Zero(), 0.0f, true});
  c.push_back({"ParallelogramAt1_5", Vec3(1.5f, 0, 0.4f), square(Vec3(0, 1, 0), x, shear), Vec3::Zero(), 0.0f, true});
  c.push_back({"ParallelogramSteep80", Vec3(3, 0, 0), square(Vec3(0, 1, 0), steep, shear), Vec3::Zero(), 0.0f, true});
  // Spheres: distance 3 at 70 and 80 degrees from the normal (elevations 20 and 10 degrees).
  for (const float deg : {70.0f, 80.0f}) {
    const float th = deg * kPi / 180.0f;
    LuminaireCase s{deg == 70.0f ? "SphereSide70deg" : "SphereSide80deg", Vec3(0.3f, 0, 0.2f), {}};
    s.center = s.receiver + 3.0f * Vec3(std::sin(th), std::cos(th), 0);
    s.radius = deg == 70.0f ? 0.3f : 0.2f;
    c.push_back(s);
  }
  return c;
}

// Lambert's formula for the polygon and the sphere's formula, in double.
double exact_irradiance(const LuminaireCase& c) {
  const Vec3d x = c.receiver.cast<double>(), n(0, 1, 0);
  if (c.polygon.empty()) {
    const Vec3d dc = c.center.cast<double>() - x;
    const double d = dc.norm();
    return M_PI * kLe * (c.radius / d) * (c.radius / d) * dc.normalized().dot(n);
  }
  double sum = 0.0;
  for (std::size_t i = 0; i < c.polygon.size(); ++i) {
    const Vec3d u0 = (c.polygon[i].cast<double>() - x).normalized();
    const Vec3d u1 = (c.polygon[(i + 1) % c.polygon.size()].cast<double>() - x).normalized();
    sum += std::acos(std::clamp(u0.dot(u1), -1.0, 1.0)) * u0.cross(u1).normalized().dot(n);
  }
  return 0.5 * kLe * std::abs(sum);
}

Scene make_scene(const LuminaireCase& c) {
  SceneDesc d;
  d.materials = {Material::diffuse(Color::Constant(kAlbedo)), Material::diffuse(Color::Zero())};
  ShapeDesc floor;
  floor.name = "receiver";
  floor.positions = {Vec3(-50, 0, -50), Vec3(-50, 0, 50), Vec3(50, 0, 50), Vec3(50, 0, -50)};  // normal +y
  floor.indices = {0, 1, 2, 0, 2, 3};
  ShapeDesc light;
  light.name = "light";
  light.material = 1;
  light.emission = Color::Constant(kLe);
  if (c.polygon.empty()) {
    light.kind = ShapeDesc::Kind::Sphere;
    light.center = c.center;
    light.radius = c.radius;
  } else {
    light.positions = c.polygon;
    for (std::uint32_t i = 1; i + 1 < c.polygon.size(); ++i) light.indices.insert(light.indices.end(), {0, i, i + 1});
    light.quad = c.quad;
  }
  d.shapes = {floor, light};
  return Scene(std::move(d));
}

// The outgoing radiance at the receiver, seen from straight above, as the mean of independent samples.
struct Estimate {
  double mean, standard_error;
  std::uint64_t shadow_rays;
};
Estimate estimate(const Scene& scene, const Algorithm& algorithm, const Vec3& receiver, std::uint64_t seed) {
  const Ray camera{receiver + Vec3(0, 1e-2f, 0), Vec3(0, -1, 0), kInf};
  const auto sampler = create_sampler({"independent", json::object()}, {seed, 0, 1});
  PathCounters counters;
  double sum = 0.0, sum2 = 0.0;
  std::uint64_t n = 0;
  // Batches until 3 standard errors resolve 0.1%; algorithms without shadow rays are the control and stop
  // at 1e6 samples (a luminaire miss costs them nothing, and they are held to their own 3 standard errors).
  for (std::uint64_t budget = 8000000; n < budget;) {
    for (int i = 0; i < 250000; ++i, ++n) {
      sampler->start_pixel_sample(0, static_cast<std::uint32_t>(n));
      const double v = algorithm.radiance(camera, scene, *sampler, counters).mean();
      sum += v;
      sum2 += v * v;
    }
    if (counters.shadow_rays == 0) budget = 1000000;
    const double m = sum / n, se = std::sqrt(std::max(0.0, sum2 / n - m * m) / (n - 1));
    if (counters.shadow_rays > 0 && 3.0 * se <= 1e-3 * m) break;
  }
  const double m = sum / n;
  return {m, std::sqrt(std::max(0.0, sum2 / n - m * m) / (n - 1)), counters.shadow_rays};
}

json default_params(const std::string& name) {
  return test::test_params(name, 2);  // a biased algorithm's cap is required; 1 bounce is exact here
}

// Every registered algorithm with its defaults, and again with solid-angle light sampling where it takes
// the key. A function, not a constant: the registry fills during static initialisation of another library.
std::vector<std::pair<std::string, json>> configurations() {
  std::vector<std::pair<std::string, json>> out;
  for (const std::string& name : Algorithms::names()) {
    // One radiance() call per ray is the whole estimate only for algorithms without light tracing (whose
    // splats need the render loop's film; bdpt is tested in bdpt_test.cpp).
    if (Algorithms::info(name).traits.light_tracing) continue;
    out.push_back({name, default_params(name)});
    json solid = default_params(name);
    solid["light_sampling"] = "solid_angle";
    try {
      Algorithms::make(name, solid, "luminaire_test");
      out.push_back({name, solid});
    } catch (const ConfigError&) {
    }
  }
  return out;
}
double alpha() { return test::sidak(0.01, static_cast<double>(cases().size() * configurations().size())); }
}  // namespace

class LuminaireTest : public ::testing::TestWithParam<LuminaireCase> {};

TEST_P(LuminaireTest, EveryAlgorithmMatchesTheExactIrradiance) {
  const LuminaireCase& c = GetParam();
  const Scene scene = make_scene(c);
  const double exact = kAlbedo / M_PI * exact_irradiance(c);
  ASSERT_GT(exact, 0.0);
  std::uint64_t seed = 100;
  for (const auto& [algorithm, params] : configurations()) {
    const auto made = Algorithms::make(algorithm, params, "luminaire_test");
    const std::string name = algorithm + (params.contains("light_sampling") ? " (solid angle)" : "");
    const Estimate e = estimate(scene, *made, c.receiver, ++seed);
    const double z = (e.mean - exact) / e.standard_error;
    EXPECT_GT(test::normal_two_sided(z), alpha())
        << name << ": z = " << z << ", " << e.mean << " +/- " << e.standard_error << " against exact " << exact << " ("
        << 100.0 * (e.mean / exact - 1.0) << "%)";
    if (e.shadow_rays > 0) {
      EXPECT_LE(3.0 * e.standard_error, 1e-3 * exact) << name << " does not resolve 0.1%";
    }
  }
}

TEST_P(LuminaireTest, NoClearLightSampleIsOccluded) {
  const LuminaireCase& c = GetParam();
  const Scene scene = make_scene(c);
  const auto hit = scene.intersect(Ray{c.receiver + Vec3(0, 1e-2f, 0), Vec3(0, -1, 0), kInf});
  ASSERT_TRUE(hit);
  Rng rng(7, 0, 0);
  int samples = 0, occluded = 0;
  for (int i = 0; i < 100000; ++i) {
    const auto ls = scene.sample_light(hit->p, rng.next_2d());
    if (!ls) continue;
    ++samples;
    if (scene.occluded(scene.shadow_ray(*hit, *ls))) ++occluded;
  }
  EXPECT_GT(samples, 99000);
  EXPECT_EQ(occluded, 0) << "of " << samples << " light samples";
}

INSTANTIATE_TEST_SUITE_P(Analytic, LuminaireTest, ::testing::ValuesIn(cases()),
                         [](const auto& info) { return info.param.name; });

}  // namespace pathlab
