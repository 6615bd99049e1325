// Luminaire sampling (Scene::sample_light) against its density (Scene::light_pdf): chi-square goodness of fit
// of the sampled directions for a quad (area measure converted to solid angle) and a sphere (the cone of
// directions it subtends), each near and far; and light selection in proportion to power.
// alpha = 0.01, Sidak-corrected over the 5 tests of this file; fixed seeds.
#include <gtest/gtest.h>

#include "rng.h"
#include "test_util.h"

namespace pathlab {

namespace {
const double kAlpha = test::sidak(0.01, 5);

ShapeDesc quad_light(float half, float z, const Color& Le) {
  ShapeDesc s;
  s.positions = {Vec3(-half, -half, z), Vec3(-half, half, z), Vec3(half, half, z), Vec3(half, -half, z)};  // faces -z
  s.indices = {0, 1, 2, 0, 2, 3};
  s.emission = Le;
  return s;
}

// The density of a direction under sample_light: the emitter it hits and light_pdf there.
double direction_pdf(const Scene& scene, const Vec3& ref, const Vec3& w) {
  const auto h = scene.intersect(Ray{ref, w, kInf});
  return h ? scene.light_pdf(ref, *h) : 0.0;
}

void chi_square_light(const Scene& scene, const Vec3& ref, const Vec3& axis, double theta_max, std::uint64_t seed) {
  Rng rng(seed, 0, 0);
  auto sample = [&]() -> std::optional<Vec3> {
    const auto ls = scene.sample_light(ref, rng.next_2d());
    if (!ls) return std::nullopt;
    return ls->wi;
  };
  const auto r = test::chi_square_directions(
      sample, [&](const Vec3& w) { return direction_pdf(scene, ref, w); }, axis, theta_max, 200000, 16, 24);
  EXPECT_GT(r.p_value, kAlpha) << "chi2 " << r.chi2 << " dof " << r.dof;
}
}  // namespace

class QuadLightTest : public ::testing::TestWithParam<float> {};
TEST_P(QuadLightTest, DirectionsFollowTheSolidAnglePdf) {
  const float distance = GetParam();  // from the reference point to the quad's plane; the quad is 2 x 2
  SceneDesc d;
  d.materials = {Material::diffuse(Color::Zero())};
  d.shapes = {quad_light(1.0f, distance, Color::Ones())};
  const Scene scene(d);
  const Vec3 ref(0.3f, -0.2f, 0.0f);
  // The cone around the axis toward the centre that holds the whole quad.
  const Vec3 axis = (Vec3(0, 0, distance) - ref).normalized();
  double theta_max = 0.0;
  for (const Vec3& c : d.shapes[0].positions)
    theta_max = std::max(theta_max, std::acos(std::min(1.0f, axis.dot((c - ref).normalized()))) * 1.0);
  chi_square_light(scene, ref, axis, std::min(M_PI, theta_max * 1.02), 31 + static_cast<std::uint64_t>(distance));
}
INSTANTIATE_TEST_SUITE_P(NearAndFar, QuadLightTest, ::testing::Values(0.5f, 100.0f));

class SphereLightTest : public ::testing::TestWithParam<float> {};
TEST_P(SphereLightTest, DirectionsAreUniformInTheSubtendedCone) {
  const float distance = GetParam();  // centre distance in radii
  SceneDesc d;
  d.materials = {Material::diffuse(Color::Zero())};
  ShapeDesc s;
  s.kind = ShapeDesc::Kind::Sphere;
  s.center = Vec3(0, 0, distance);
  s.radius = 1.0f;
  s.emission = Color::Ones();
  d.shapes = {s};
  const Scene scene(d);
  const double theta_max = std::asin(1.0 / distance);
  chi_square_light(scene, Vec3::Zero(), Vec3::UnitZ(), theta_max, 41 + static_cast<std::uint64_t>(distance));
}
INSTANTIATE_TEST_SUITE_P(NearAndFar, SphereLightTest, ::testing::Values(1.5f, 1000.0f));

TEST(LightSelection, ProportionalToPower) {
  // Three emitters, power = mean(Le) x area x pi: a 2 x 2 quad of Le 1 (4 pi), a 1 x 1 quad of Le 8 (8 pi)
  // and a sphere of radius 0.5 and Le 2 (2 x 4 pi 0.25 x pi = 2 pi^2).
  SceneDesc d;
  d.materials = {Material::diffuse(Color::Zero())};
  ShapeDesc a = quad_light(1.0f, 10.0f, Color::Ones());
  ShapeDesc b = quad_light(0.5f, 20.0f, Color::Constant(8.0f));
  for (auto& p : b.positions) p.x() += 5.0f;
  ShapeDesc c;
  c.kind = ShapeDesc::Kind::Sphere;
  c.center = Vec3(-5, 0, 10);
  c.radius = 0.5f;
  c.emission = Color::Constant(2.0f);
  d.shapes = {a, b, c};
  const Scene scene(d);
  const std::vector<double> power = {4.0 * M_PI, 8.0 * M_PI, 2.0 * M_PI * M_PI};
  const double total = power[0] + power[1] + power[2];
  std::vector<double> observed(3, 0.0), expected(3, 0.0);
  Rng rng(51, 0, 0);
  const int n = 200000;
  for (int i = 0; i < n; ++i) {
    float u = rng.next_1d();
    const std::size_t li = scene.light_power_selection().sample(u);
    observed[scene.lights()[li].shape] += 1;
  }
  for (int k = 0; k < 3; ++k) expected[k] = power[k] / total * n;
  const auto r = test::chi_square(observed, expected);
  EXPECT_GT(r.p_value, kAlpha) << "chi2 " << r.chi2;
  // And the pmf each light reports sums, per shape, to its share of the power.
  std::vector<double> pmf(3, 0.0);
  for (std::size_t li = 0; li < scene.lights().size(); ++li)
    pmf[scene.lights()[li].shape] += scene.light_power_selection().pmf(li);
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(pmf[k], power[k] / total, 1e-6);
}

}  // namespace pathlab
