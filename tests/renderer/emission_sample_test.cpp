// LightSet::sample_emission, the start of bdpt's light subpaths: chi-square of the chosen lights against the
// power selection's probabilities (each draw's pmf that probability exactly); of a quad light's points against
// uniform in area over a 4 x 4 grid of the quad, and of a sphere light's normals' heights against uniform
// (uniform area on a sphere); of the directions about a quad's normal against cos / pi; and, for the
// background, of the directions against uniform on the sphere and of the origins' squared distance from the
// disk's centre, over the disk's radius squared, against uniform, each origin on the disk facing its direction.
// alpha = 0.01, Sidak-corrected over the 6 chi-square tests of this file; fixed seeds.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "rng.h"
#include "test_util.h"

namespace pathlab {

namespace {
const double kAlpha = test::sidak(0.01, 6);
constexpr int kSamples = 200000;

// Two quads facing down, a sphere light and a uniform background: every kind of light.
const Scene& lights_scene() {
  static const Scene scene = [] {
    SceneDesc d;
    d.materials = {Material::diffuse(Color::Constant(0.5f))};
    auto quad = [](const Vec3& c, float h, const Color& Le) {
      ShapeDesc s;
      s.quad = true;
      s.positions = {Vec3(c.x() - h, c.y() - h, c.z()), Vec3(c.x() - h, c.y() + h, c.z()),
                     Vec3(c.x() + h, c.y() + h, c.z()), Vec3(c.x() + h, c.y() - h, c.z())};
      s.indices = {0, 1, 2, 0, 2, 3};
      s.emission = Le;
      return s;
    };
    d.shapes = {quad(Vec3(0, 0, 4), 1.0f, Color::Constant(2.0f)), quad(Vec3(3, 1, 3), 0.5f, Color::Constant(20.0f))};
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

// The first light of the given kind.
std::uint32_t light_of_kind(const Scene& scene, Light::Kind kind) {
  for (std::uint32_t i = 0; i < scene.lights().size(); ++i)
    if (scene.lights()[i].kind == kind) return i;
  ADD_FAILURE() << "no light of that kind";
  return 0;
}

// Draws until `light` is chosen (the point and direction of one light are independent of the choice).
EmittedRay draw_from(const Scene& scene, std::uint32_t light, Rng& rng) {
  for (;;) {
    const Vec2 u_pos = rng.next_2d(), u_dir = rng.next_2d();
    if (const auto e = scene.sample_emission(u_pos, u_dir); e && e->light == light) return *e;
  }
}
}  // namespace

TEST(EmissionSample, ChoosesLightsByPowerWithTheirExactProbability) {
  const Scene& scene = lights_scene();
  const DiscreteDistribution& power = scene.light_power_selection();
  const std::size_t n = scene.lights().size();
  std::vector<double> observed(n, 0.0), expected(n, 0.0);
  Rng rng(3, 0, 0);
  for (int i = 0; i < kSamples; ++i) {
    const Vec2 u_pos = rng.next_2d(), u_dir = rng.next_2d();
    const auto e = scene.sample_emission(u_pos, u_dir);
    if (!e) continue;  // a direction below a surface: the light was still chosen
    ASSERT_EQ(e->pmf, power.pmf(e->light));
    observed[e->light] += 1.0;
  }
  // A sample is lost only when its cosine-distributed direction has z <= 0, which has probability 0 (but for
  // rounding), so the counts are those of kSamples choices.
  for (std::size_t i = 0; i < n; ++i) expected[i] = kSamples * power.pmf(i);
  const auto r = test::chi_square(observed, expected);
  EXPECT_GT(r.p_value, kAlpha) << "chi2 = " << r.chi2 << " on " << r.dof;
}

TEST(EmissionSample, AQuadsPointsAreUniformInAreaWithDensityPmfOverArea) {
  const Scene& scene = lights_scene();
  const std::uint32_t li = light_of_kind(scene, Light::Kind::Quad);
  const Light& light = scene.lights()[li];
  constexpr int kGrid = 4;
  std::vector<double> observed(kGrid * kGrid, 0.0), expected(kGrid * kGrid, kSamples / double(kGrid * kGrid));
  Rng rng(5, 0, 0);
  for (int i = 0; i < kSamples; ++i) {
    const EmittedRay e = draw_from(scene, li, rng);
    ASSERT_FLOAT_EQ(e.pdf, e.pmf / light.area);
    ASSERT_NEAR((e.p - light.a).dot(light.n), 0.0f, 1e-5f);
    const float bx = (e.p - light.a).dot(light.e1) / light.e1.squaredNorm();
    const float by = (e.p - light.a).dot(light.e2) / light.e2.squaredNorm();
    const int x = std::clamp(static_cast<int>(bx * kGrid), 0, kGrid - 1),
              y = std::clamp(static_cast<int>(by * kGrid), 0, kGrid - 1);
    observed[static_cast<std::size_t>(y * kGrid + x)] += 1.0;
  }
  const auto r = test::chi_square(observed, expected);
  EXPECT_GT(r.p_value, kAlpha) << "chi2 = " << r.chi2 << " on " << r.dof;
}

TEST(EmissionSample, ASpheresPointsAreUniformOnItsSurface) {
  const Scene& scene = lights_scene();
  const std::uint32_t li = light_of_kind(scene, Light::Kind::Sphere);
  const Light& light = scene.lights()[li];
  constexpr int kBins = 10;  // the normal's z, uniform in [-1, 1] for points uniform in area
  std::vector<double> observed(kBins, 0.0), expected(kBins, kSamples / double(kBins));
  Rng rng(7, 0, 0);
  for (int i = 0; i < kSamples; ++i) {
    const EmittedRay e = draw_from(scene, li, rng);
    ASSERT_NEAR((e.p - (light.a + light.radius * e.n)).norm(), 0.0f, 1e-5f);
    ASSERT_FLOAT_EQ(e.pdf, e.pmf / light.area);
    observed[static_cast<std::size_t>(std::clamp(static_cast<int>((e.n.z() + 1.0f) * 0.5f * kBins), 0, kBins - 1))] +=
        1.0;
  }
  const auto r = test::chi_square(observed, expected);
  EXPECT_GT(r.p_value, kAlpha) << "chi2 = " << r.chi2 << " on " << r.dof;
}

TEST(EmissionSample, DirectionsFromASurfaceAreCosineDistributedAboutItsNormal) {
  const Scene& scene = lights_scene();
  const std::uint32_t li = light_of_kind(scene, Light::Kind::Quad);
  const Vec3 n = scene.lights()[li].n;
  Rng rng(11, 0, 0);
  const auto r = test::chi_square_directions([&]() -> std::optional<Vec3> { return draw_from(scene, li, rng).w; },
                                             [&](const Vec3& w) { return std::max(0.0f, w.dot(n)) * kInvPi; }, n,
                                             0.5 * kPi, kSamples);
  EXPECT_GT(r.p_value, kAlpha) << "chi2 = " << r.chi2 << " on " << r.dof;
}

TEST(EmissionSample, TheBackgroundsDirectionsAreUniformFromTheDiskFacingThem) {
  const Scene& scene = lights_scene();
  const std::uint32_t li = light_of_kind(scene, Light::Kind::Background);
  const float R = scene.radius();
  constexpr int kBins = 10;  // (distance from the disk's centre / R)^2, uniform in [0, 1]
  std::vector<double> observed(kBins, 0.0), expected(kBins, kSamples / double(kBins));
  Rng rng(13, 0, 0);
  for (int i = 0; i < kSamples; ++i) {
    const EmittedRay e = draw_from(scene, li, rng);
    ASSERT_FLOAT_EQ(e.pdf, e.pmf / (4.0f * kPi));
    const Vec3 d = e.p - (scene.center() + R * e.w);
    ASSERT_NEAR(d.dot(e.w), 0.0f, 1e-4f * R);
    const float r2 = d.squaredNorm() / (R * R);
    ASSERT_LE(r2, 1.0f + 1e-4f);
    observed[static_cast<std::size_t>(std::clamp(static_cast<int>(r2 * kBins), 0, kBins - 1))] += 1.0;
  }
  const auto disk = test::chi_square(observed, expected);
  EXPECT_GT(disk.p_value, kAlpha) << "chi2 = " << disk.chi2 << " on " << disk.dof;
  Rng rng_dirs(17, 0, 0);
  const auto dirs =
      test::chi_square_directions([&]() -> std::optional<Vec3> { return draw_from(scene, li, rng_dirs).w; },
                                  [](const Vec3&) { return 1.0 / (4.0 * kPi); }, Vec3(0, 0, 1), kPi, kSamples);
  EXPECT_GT(dirs.p_value, kAlpha) << "chi2 = " << dirs.chi2 << " on " << dirs.dof;
}

}  // namespace pathlab
