// Light selection (LightSet::select, selection_pmf): for uniform, power and bvh, chi-square of the chosen
// lights against the stated probabilities from several points of cornell-many-lights and of a scene with a
// sphere light and a background; the stated probabilities sum to 1 and are select()'s exactly; the
// rescaled sample is uniform (the choice takes no dimension of its own); a light the BVH never chooses from
// a point cannot light it. Then renders: every version that samples luminaires, with each strategy, gives
// the furnace's analytic value, and agrees with the others on cornell-many-lights.
// alpha = 0.01, Sidak-corrected over the chi-square and z tests of this file; fixed seeds.
#include <gtest/gtest.h>

#include "rng.h"
#include "scene_loader.h"
#include "test_util.h"

namespace pathlab {

namespace {
constexpr int kChiSquareTests = 3 * 6 + 3;       // strategies x points, and the three rescaling tests
constexpr int kRenderTests = 4 * 2 + 4 * 2 * 2;  // furnace: versions x strategies; agreement: versions x 2 x 2
const double kAlpha = test::sidak(0.01, kChiSquareTests + kRenderTests);

const std::vector<LightSelection> kSelections = {LightSelection::Uniform, LightSelection::Power, LightSelection::Bvh};
std::string name_of(LightSelection s) { return to_string(s); }

const Scene& many_lights() {
  static const Scene scene(load_scene_desc(test::kSourceDir + "/configs/scenes/cornell-many-lights.json"));
  return scene;
}

// Two quads facing down and one facing up, a sphere light and a uniform background.
const Scene& mixed_lights() {
  static const Scene scene = [] {
    SceneDesc d;
    d.materials = {Material::diffuse(Color::Constant(0.5f))};
    auto quad = [](const Vec3& c, float h, bool up, const Color& Le) {
      ShapeDesc s;
      s.quad = true;
      const float z = c.z();
      // Corners p0 p1 p2 p3 with (p1 - p0) x (p3 - p0) along -z (down) or +z (up).
      s.positions = {Vec3(c.x() - h, c.y() - h, z), Vec3(c.x() - h, c.y() + h, z), Vec3(c.x() + h, c.y() + h, z),
                     Vec3(c.x() + h, c.y() - h, z)};
      if (up) std::swap(s.positions[1], s.positions[3]);
      s.indices = {0, 1, 2, 0, 2, 3};
      s.emission = Le;
      return s;
    };
    d.shapes = {quad(Vec3(0, 0, 4), 1.0f, false, Color::Constant(2.0f)),
                quad(Vec3(3, 1, 3), 0.5f, false, Color::Constant(20.0f)),
                quad(Vec3(-2, 2, -1), 0.5f, true, Color::Constant(5.0f))};
    ShapeDesc sphere;
    sphere.kind = ShapeDesc::Kind::Sphere;
    sphere.center = Vec3(-3, -2, 1);
    sphere.radius = 0.4f;
    sphere.emission = Color::Constant(3.0f);
    d.shapes.push_back(sphere);
    d.background = Color::Constant(0.01f);
    return Scene(d);
  }();
  return scene;
}

struct Point {
  Vec3 p, n;
};
// Points of the box with their surfaces' normals into the box, and one in the air (no normal).
const std::vector<Point> kBoxPoints = {{Vec3(278, 0.1f, 280), Vec3(0, 1, 0)},     // the floor's centre
                                       {Vec3(30, 300, 100), Vec3(1, 0, 0)},       // near the right wall
                                       {Vec3(278, 548.7f, 280), Vec3(0, -1, 0)},  // the ceiling, above its lights
                                       {Vec3(186, 165.1f, 168), Vec3(0, 1, 0)},   // the short block's top
                                       {Vec3(500, 500, 540), Vec3(-1, 0, -1) / std::sqrt(2.0f)},  // a corner
                                       {Vec3(278, 274, 280), Vec3::Zero()}};

// Chi-square of n selections from (p, n) against n selection_pmf, each draw's pmf equal to selection_pmf.
void expect_selection_follows_pmf(const Scene& scene, LightSelection s, const Point& x, std::uint64_t seed) {
  const LightSet& lights = scene.light_set();
  const std::size_t count = lights.lights().size();
  std::vector<double> observed(count + 1, 0.0), expected(count + 1, 0.0);
  Rng rng(seed, 0, 0);
  const int n = 100000;
  for (int i = 0; i < n; ++i) {
    float u = rng.next_1d();
    const auto c = lights.select(s, x.p, x.n, u);
    if (!c) {
      observed[count] += 1;
      continue;
    }
    observed[c->light] += 1;
    ASSERT_EQ(c->pmf, lights.selection_pmf(c->light, s, x.p, x.n)) << name_of(s) << " light " << c->light;
  }
  double total = 0.0;
  for (std::uint32_t li = 0; li < count; ++li) {
    const double pmf = lights.selection_pmf(li, s, x.p, x.n);
    expected[li] = n * pmf;
    total += pmf;
  }
  expected[count] = n * std::max(0.0, 1.0 - total);
  const auto r = test::chi_square(observed, expected);
  EXPECT_GT(r.p_value, kAlpha) << name_of(s) << " at " << x.p.transpose() << ": chi2 " << r.chi2 << " dof " << r.dof;
}
}  // namespace

class LightSelectionTest : public ::testing::TestWithParam<LightSelection> {};

TEST_P(LightSelectionTest, ChosenLightsFollowTheStatedProbabilities) {
  std::uint64_t seed = 900 + static_cast<std::uint64_t>(GetParam()) * 100;
  for (const Point& x : kBoxPoints) expect_selection_follows_pmf(many_lights(), GetParam(), x, ++seed);
}

TEST_P(LightSelectionTest, ChosenLightsFollowTheStatedProbabilitiesWithASphereAndABackground) {
  // From below every quad (seeing the two facing down), and from above the one facing up.
  expect_selection_follows_pmf(mixed_lights(), GetParam(), {Vec3(0.5f, 0.2f, 0), Vec3(0, 0, 1)}, 71);
}

// uniform and power: the probabilities sum to 1. bvh: to 1 less the chance that the descent reaches a node
// whose children both have importance 0 (no light there reaches the point, so none is chosen: the conservative
// bounds of a node can admit the point where none of its children's do); chosen or not is what
// ChosenLightsFollowTheStatedProbabilities tests, and here the share of samples so lost at points on the box's
// surfaces, facing into it.
TEST_P(LightSelectionTest, ProbabilitiesSumToOne) {
  const Scene& scene = many_lights();
  const LightSet& lights = scene.light_set();
  Rng rng(17, 0, 0);
  double lost = 0.0;
  int points = 0;
  while (points < 2000) {
    // A point where a ray from the box's centre meets a surface.
    const Vec3 d = sample_uniform_sphere(rng.next_2d());
    const auto h = scene.intersect(Ray{Vec3(278, 274, 280), d, kInf});
    if (!h) continue;
    ++points;
    const Vec3 n = face_toward(h->ng, -d);
    double total = 0.0;
    for (std::uint32_t li = 0; li < lights.lights().size(); ++li)
      total += lights.selection_pmf(li, GetParam(), h->p, n);
    if (GetParam() != LightSelection::Bvh) {
      ASSERT_NEAR(total, 1.0, 1e-5) << name_of(GetParam()) << " at " << h->p.transpose();
      continue;
    }
    ASSERT_LE(total, 1.0 + 1e-5) << h->p.transpose();
    lost += 1.0 - total;
  }
  if (GetParam() == LightSelection::Bvh) {
    std::cout << "bvh: mean share of samples choosing no light " << lost / points << "\n";
    EXPECT_LT(lost / points, 0.005);  // 0.0009 at these 2000 points
  }
}

TEST_P(LightSelectionTest, TheRescaledSampleIsUniform) {
  const LightSet& lights = many_lights().light_set();
  const Point& x = kBoxPoints[0];
  std::vector<double> observed(32, 0.0), expected(32, 0.0);
  Rng rng(23 + static_cast<std::uint64_t>(GetParam()), 0, 0);
  int drawn = 0;
  for (int i = 0; i < 100000; ++i) {
    float u = rng.next_1d();
    if (!lights.select(GetParam(), x.p, x.n, u)) continue;
    ASSERT_GE(u, 0.0f);
    ASSERT_LT(u, 1.0f);
    observed[std::min(31, static_cast<int>(32 * u))] += 1;
    ++drawn;
  }
  for (double& e : expected) e = drawn / 32.0;
  const auto r = test::chi_square(observed, expected);
  EXPECT_GT(r.p_value, kAlpha) << name_of(GetParam()) << ": chi2 " << r.chi2;
}

INSTANTIATE_TEST_SUITE_P(Strategies, LightSelectionTest, ::testing::ValuesIn(kSelections),
                         [](const auto& info) { return name_of(info.param); });

// Where the BVH gives a light probability 0, no point of it lights the receiving side: each is behind the
// point (its back side toward it) or below the point's horizon. Over random points and normals in the scene's
// box, on the 64- and 1024-light boxes and the 1024-light corridor.
TEST(LightBvh, ALightNeverChosenCannotLightThePoint) {
  for (const auto& [name, points] : {std::pair{"cornell-many-lights", 3000}, std::pair{"cornell-many-lights-1024", 200},
                                     std::pair{"corridor-lights", 200}}) {
    const Scene scene(load_scene_desc(test::kSourceDir + "/configs/scenes/" + name + ".json"));
    const LightSet& lights = scene.light_set();
    const Vec3 lo = scene.bounds_lower(), extent = scene.bounds_upper() - lo;
    Rng rng(29, 0, 0);
    int zero = 0;
    for (int i = 0; i < points; ++i) {
      const Vec3 p = lo + Vec3(rng.next_1d(), rng.next_1d(), rng.next_1d()).cwiseProduct(extent);
      const Vec3 n = sample_uniform_sphere(rng.next_2d());
      for (std::uint32_t li = 0; li < lights.lights().size(); ++li) {
        if (lights.selection_pmf(li, LightSelection::Bvh, p, n) > 0.0f) continue;
        ++zero;
        const Light& l = lights.lights()[li];
        for (int k = 0; k < 16; ++k) {
          const Vec3 y = l.a + rng.next_1d() * l.e1 + rng.next_1d() * l.e2;
          const bool emits_toward_p = l.n.dot(p - y) > 0.0f, above_horizon = n.dot(y - p) > 0.0f;
          ASSERT_FALSE(emits_toward_p && above_horizon) << name << ": light " << li << " at " << p.transpose();
        }
      }
    }
    EXPECT_GT(zero, 1000) << name;  // the test tests something: many (point, light) pairs are culled
  }
}

// The merged cone holds both cones: every direction within theta_o of either axis is within the merged
// theta_o of its axis (a random direction of each cone checked against the merged one).
TEST(LightBvh, MergedConesHoldBoth) {
  Rng rng(31, 0, 0);
  for (int i = 0; i < 20000; ++i) {
    auto random_bounds = [&] {
      const double theta = M_PI * std::pow(rng.next_1d(), 2.0);
      LightBounds b =
          LightBounds::planar(Vec3d::Zero(), Vec3d::Ones(), sample_uniform_sphere(rng.next_2d()).cast<double>(), 1.0);
      b.set_cone(b.w, theta, 0.5 * M_PI);
      return b;
    };
    const LightBounds a = random_bounds(), b = random_bounds(), m = merge(a, b);
    for (const LightBounds* c : {&a, &b}) {
      // A direction at angle t <= theta_o from c's axis.
      const Frame f(c->w.cast<float>());
      const double t = c->theta_o * rng.next_1d(), phi = 2.0 * M_PI * rng.next_1d();
      const Vec3d d =
          f.to_world(Vec3(std::sin(t) * std::cos(phi), std::sin(t) * std::sin(phi), std::cos(t))).cast<double>();
      const double angle = std::acos(std::clamp(d.normalized().dot(m.w), -1.0, 1.0));
      ASSERT_LE(angle, m.theta_o + 1e-5) << "cones " << a.theta_o << " " << b.theta_o << " merged " << m.theta_o;
    }
  }
}

// The wide tree of 64 lights is about as deep as a balanced one of width 4 (3 levels), and its nodes hold the 64
// lights and each other, 2 to 4 children each: at least 21 nodes (4 x nodes >= nodes - 1 + 64), at most 63.
// Every light is chosen from somewhere (its probability from a point above the box's floor is positive).
TEST(LightBvh, HasOneLeafPerLight) {
  const Scene& scene = many_lights();
  const LightBvh& bvh = scene.light_set().bvh();
  EXPECT_GE(bvh.node_count(), 21u);
  EXPECT_LE(bvh.node_count(), 63u);
  EXPECT_LE(bvh.depth(), 6);
  const Vec3 centre = 0.5f * (scene.bounds_lower() + scene.bounds_upper());
  for (std::uint32_t li = 0; li < scene.light_set().lights().size(); ++li)
    EXPECT_GT(bvh.pmf(centre, Vec3::Zero(), li), 0.0) << "light " << li;
}

namespace {
const std::vector<std::string> kLuminaireVersions = {"v1.0", "v1.0m", "v1.1", "bdpt"};
}  // namespace

// The furnace: 12 emitting triangles of one power, so uniform and power choose alike and bvh by position; every
// version's image mean is Le / (1 - a) to within its standard error.
TEST(LightSelectionRender, FurnaceGivesLeOverOneMinusA) {
  const Scene scene(test::furnace_desc(0.5f, 1.0f, 8));
  for (const std::string& v : kLuminaireVersions)
    for (const char* s : {"uniform", "bvh"}) {
      const auto r = test::render_scene(scene, v, json{{"light_selection", s}}, 256, 5);
      const auto m = test::image_mean(r.film);
      const double z = (m.mean - 2.0) / m.standard_error;
      EXPECT_GT(test::normal_two_sided(z), kAlpha) << v << " " << s << ": " << m.mean << " +- " << m.standard_error;
    }
}

// cornell-many-lights at 16 x 16 (8 x 8 under the sanitizers), camera rays through pixel centres (bdpt's light tracing off, so pixels are
// independent): each version's image with uniform and with bvh against its image with power, by the image mean
// and pixel by pixel (z-tests, the pixel test at alpha over its pixels).
TEST(LightSelectionRender, StrategiesAgreeOnCornellManyLights) {
  SceneDesc d = load_scene_desc(test::kSourceDir + "/configs/scenes/cornell-many-lights.json");
  const int res = test::kSanitized ? 8 : 16;
  d.width = d.height = res;
  const Scene scene(d);
  for (const std::string& v : kLuminaireVersions) {
    const auto power =
        test::render_scene(scene, v, json{{"light_selection", "power"}}, 512, 11, 0, "independent", true);
    const auto pm = test::image_mean(power.film);
    for (const char* s : {"uniform", "bvh"}) {
      const auto r = test::render_scene(scene, v, json{{"light_selection", s}}, 512, 12, 0, "independent", true);
      const auto m = test::image_mean(r.film);
      const double z = (m.mean - pm.mean) / std::hypot(m.standard_error, pm.standard_error);
      EXPECT_GT(test::normal_two_sided(z), kAlpha) << v << " " << s << ": " << m.mean << " against " << pm.mean;
      const auto px = test::pixel_z_test(r.film, power.film, 1.0 - std::pow(1.0 - kAlpha, 1.0 / (res * res)));
      EXPECT_EQ(px.failed, 0) << v << " " << s << ": " << px.report;
    }
  }
}

}  // namespace pathlab
