// Quad luminaires as one emitter, spherical-rectangle sampling and discrete choices that reuse their sample.
//   - sample_spherical_rectangle: its solid angle equals the two spherical triangles' (exact formula), its
//     points lie on the rectangle, and its directions are uniform in solid angle (chi-square);
//   - a parallelogram quad light, rectangle or not, sampled by area and by solid angle, near (solid angle
//     used) and far (3e-5 sr: area sampling's fallback): chi-square of sample_light against light_pdf, and
//     the density of each sampled direction equal to light_pdf where it hits the light, and by auto at three
//     distances (area, solid angle, area: its band t < W < pi pmf);
//   - a quad is one light entry (both triangles map to it, power Le area pi); a quad that is not a
//     parallelogram stays two triangle lights;
//   - the bound that lets solid angle fall back to area without the map never skips a usable solid angle;
//   - DiscreteDistribution::sample hands on a stratified u as a stratified u within each entry.
// Chi-square tests at alpha = 0.01, Sidak-corrected over the 11 of this file; fixed seeds.
#include <gtest/gtest.h>

#include <algorithm>
#include <iostream>
#include <utility>

#include "rng.h"
#include "sampling.h"
#include "test_util.h"

namespace pathlab {

namespace {
const double kAlpha = test::sidak(0.01, 11);

// A quad light facing -z at height z: corner c, edges e1 and e2 (counter-clockwise seen from below).
ShapeDesc quad_light(const Vec3& c, const Vec3& e1, const Vec3& e2) {
  ShapeDesc s;
  s.name = "light";
  s.positions = {c, c + e2, c + e1 + e2, c + e1};  // p0 p1 p2 p3: normal (e2 x e1) points to -z for e1 = x, e2 = y
  s.indices = {0, 1, 2, 0, 2, 3};
  s.quad = true;
  s.emission = Color::Ones();
  return s;
}

Scene scene_of(const ShapeDesc& light) {
  SceneDesc d;
  d.materials = {Material::diffuse(Color::Zero())};
  d.shapes = {light};
  return Scene(d);
}

// A 2 x 2 rectangle and a parallelogram of the same area (its second edge sheared by 0.8), at height z.
ShapeDesc rectangle(float z) { return quad_light(Vec3(-1, -1, z), Vec3(2, 0, 0), Vec3(0, 2, 0)); }
ShapeDesc parallelogram(float z) { return quad_light(Vec3(-1.4f, -1, z), Vec3(2, 0, 0), Vec3(0.8f, 2, 0)); }

double theta_max_of(const ShapeDesc& s, const Vec3& ref, const Vec3& axis) {
  double t = 0.0;
  for (const Vec3& p : s.positions) t = std::max(t, std::acos(std::min(1.0, axis.dot((p - ref).normalized()) * 1.0)));
  return std::min(M_PI, t * 1.02);
}
}  // namespace

TEST(SphericalRectangle, SolidAngleAndPointsAndUniformDirections) {
  const Vec3d o(0.3, -0.2, 0.0), s(-1, -1, 0.7), ex(2, 0, 0), ey(0, 2, 0);
  const RectangleFrame f = rectangle_frame(s, ex, ey);
  const SphericalRectangle r = spherical_rectangle(o, f);
  auto dir = [&](const Vec3d& p) { return (p - o).normalized(); };
  const double two_triangles = spherical_triangle_area(dir(s), dir(s + ex), dir(s + ex + ey)) +
                               spherical_triangle_area(dir(s), dir(s + ex + ey), dir(s + ey));
  EXPECT_NEAR(r.area, two_triangles, 1e-9 * two_triangles);
  Rng rng(71, 0, 0);
  for (int i = 0; i < 10000; ++i) {
    const RectangleDirection d = sample_spherical_rectangle(r, f, rng.next_2d());
    ASSERT_NEAR(d.w.norm(), 1.0, 1e-12);
    const Vec3d p = o + d.dist * d.w - s;
    ASSERT_NEAR(p.z(), 0.0, 1e-9);
    ASSERT_GE(p.x(), -1e-9);
    ASSERT_LE(p.x(), 2.0 + 1e-9);
    ASSERT_GE(p.y(), -1e-9);
    ASSERT_LE(p.y(), 2.0 + 1e-9);
  }
  // Uniform in solid angle: density 1 / Omega inside the rectangle's directions, 0 outside.
  const Vec3 axis = (Vec3(0, 0, 0.7f) - o.cast<float>()).normalized();
  auto pdf = [&](const Vec3& w) {
    const Vec3d wd = w.cast<double>();
    if (!(wd.z() > 0.0)) return 0.0;
    const Vec3d p = o + wd * ((s.z() - o.z()) / wd.z()) - s;
    return p.x() >= 0 && p.x() <= 2 && p.y() >= 0 && p.y() <= 2 ? 1.0 / r.area : 0.0;
  };
  ShapeDesc corners;
  corners.positions = {s.cast<float>(), (s + ex).cast<float>(), (s + ex + ey).cast<float>(), (s + ey).cast<float>()};
  const auto chi = test::chi_square_directions(
      [&]() -> std::optional<Vec3> { return sample_spherical_rectangle(r, f, rng.next_2d()).w.cast<float>(); }, pdf,
      axis, theta_max_of(corners, o.cast<float>(), axis), 200000, 16, 24);
  EXPECT_GT(chi.p_value, kAlpha) << "chi2 " << chi.chi2 << " dof " << chi.dof;
}

// The solid angle where it is hardest: seen from far away (1e-6 sr, below the samplers' 3e-4 sr fallback),
// from just above the plane inside the rectangle's outline (near 2 pi) and outside it (near 0), and at the
// scale of millimetres and of kilometres. Against the two spherical triangles' atan2 formula, relative 1e-9.
TEST(SphericalRectangle, SolidAngleAtTheExtremes) {
  struct Case {
    Vec3d o, s, ex, ey;
  };
  const Case cases[] = {
      {{0.3, -0.2, 0.0}, {-1, -1, 2000.0}, {2, 0, 0}, {0, 2, 0}},
      {{0.3, -0.2, 0.0}, {-1, -1, 1e-4}, {2, 0, 0}, {0, 2, 0}},
      {{5.0, 7.0, 0.0}, {-1, -1, 1e-3}, {2, 0, 0}, {0, 2, 0}},
      {{278, 0.01, 279}, {213, 548.8, 227}, {130, 0, 0}, {0, 0, 105}},
      {{1e3, 2e3, -5e3}, {-1e5, -1e5, 3e4}, {3e5, 0, 0}, {0, 2e5, 0}},
  };
  for (const Case& c : cases) {
    const SphericalRectangle r = spherical_rectangle(c.o, rectangle_frame(c.s, c.ex, c.ey));
    auto dir = [&](const Vec3d& p) { return (p - c.o).normalized(); };
    const double two_triangles = spherical_triangle_area(dir(c.s), dir(c.s + c.ex), dir(c.s + c.ex + c.ey)) +
                                 spherical_triangle_area(dir(c.s), dir(c.s + c.ex + c.ey), dir(c.s + c.ey));
    EXPECT_NEAR(r.area, two_triangles, 1e-9 * two_triangles) << c.s.transpose();
  }
}

struct QuadCase {
  std::string name;
  bool rect;
  float z;
  LightSampling strategy;
};
void PrintTo(const QuadCase& c, std::ostream* os) { *os << c.name; }

class QuadLuminaireTest : public ::testing::TestWithParam<QuadCase> {};

TEST_P(QuadLuminaireTest, SampledDirectionsFollowLightPdfAndDensitiesAgree) {
  const QuadCase& c = GetParam();
  const ShapeDesc shape = c.rect ? rectangle(c.z) : parallelogram(c.z);
  const Scene scene = scene_of(shape);
  ASSERT_EQ(scene.lights().size(), 1u);
  EXPECT_EQ(scene.lights()[0].kind, Light::Kind::Quad);
  EXPECT_EQ(scene.lights()[0].rectangle, c.rect);
  const Vec3 ref(0.3f, -0.2f, 0.0f);
  const Vec3 axis = (Vec3(0, 0, c.z) - ref).normalized();
  Rng rng(72 + static_cast<std::uint64_t>(c.z), c.rect ? 1 : 0, static_cast<std::uint64_t>(c.strategy));
  auto hit_pdf = [&](const Vec3& w) {
    const auto h = scene.intersect(Ray{ref, w, kInf});
    return h ? static_cast<double>(scene.light_pdf(ref, *h, c.strategy)) : 0.0;
  };
  const auto chi = test::chi_square_directions(
      [&]() -> std::optional<Vec3> {
        const auto ls = scene.sample_light(ref, rng.next_2d(), c.strategy);
        if (!ls) return std::nullopt;
        return ls->wi;
      },
      hit_pdf, axis, theta_max_of(shape, ref, axis), 200000, 16, 24);
  EXPECT_GT(chi.p_value, kAlpha) << "chi2 " << chi.chi2 << " dof " << chi.dof;
  for (int i = 0; i < 20000; ++i) {
    const auto ls = scene.sample_light(ref, rng.next_2d(), c.strategy);
    ASSERT_TRUE(ls);
    const auto h = scene.intersect(Ray{ref, ls->wi, kInf});
    ASSERT_TRUE(h);
    ASSERT_EQ(scene.light_index(*h), std::optional<std::uint32_t>(0u)) << "both triangles are the one light";
    ASSERT_NEAR(scene.light_pdf(ref, *h, c.strategy), ls->pdf, 2e-3f * ls->pdf);
    ASSERT_NEAR(ls->dist, h->t, 1e-3f * h->t);
  }
}

INSTANTIATE_TEST_SUITE_P(
    Quads, QuadLuminaireTest,
    ::testing::Values(QuadCase{"RectangleNearSolidAngle", true, 0.7f, LightSampling::SolidAngle},
                      QuadCase{"ParallelogramNearSolidAngle", false, 0.7f, LightSampling::SolidAngle},
                      QuadCase{"RectangleNearArea", true, 0.7f, LightSampling::Area},
                      QuadCase{"ParallelogramNearArea", false, 0.7f, LightSampling::Area},
                      QuadCase{"RectangleFarSolidAngle", true, 300.0f, LightSampling::SolidAngle},
                      QuadCase{"ParallelogramFarSolidAngle", false, 300.0f, LightSampling::SolidAngle},
                      // auto (its default threshold, at most 1 sr) takes area at 0.7 (W = 5.7 sr, above pi),
                      // solid angle at 1.5 (W = 1.6 sr) and area far away
                      QuadCase{"RectangleNearAuto", true, 0.7f, LightSampling::Auto},
                      QuadCase{"RectangleMidAuto", true, 1.5f, LightSampling::Auto},
                      QuadCase{"ParallelogramMidAuto", false, 1.5f, LightSampling::Auto},
                      QuadCase{"RectangleFarAuto", true, 300.0f, LightSampling::Auto}),
    [](const auto& info) { return info.param.name; });

// auto is solid angle where the light's estimated solid angle W = A |cos| / d^2 (from its centroid) lies in
// (t, pi pmf), and area elsewhere: its densities are those of the one or the other, point by point. The 2 x 2
// rectangle seen from ref at height z: W = 5.7 sr at 0.7, 1.6 sr at 1.5, 0.0044 sr at 30. With t = 0.5 (and its
// power's pmf of 1) auto takes area, solid angle and area; beside a second light of the same power (pmf 1/2,
// so an upper bound of pi / 2 = 1.57 sr) it takes area at 1.5 too, and solid angle again with t = 0.01 at 3
// (W = 0.43 sr).
TEST(QuadLuminaire, AutoIsSolidAngleWithinItsBandAndAreaOutside) {
  const Vec3 ref(0.3f, -0.2f, 0.0f);
  LightStrategy automatic(LightSampling::Auto);
  automatic.auto_threshold = 0.5f;
  auto expect_auto_is = [&](const Scene& scene, float z, LightStrategy strategy, LightSampling same) {
    const auto h = scene.intersect(Ray{ref, (Vec3(0, 0, z) - ref).normalized(), kInf});
    ASSERT_TRUE(h) << "z = " << z;
    EXPECT_EQ(scene.light_pdf(ref, *h, strategy), scene.light_pdf(ref, *h, same)) << "z = " << z;
    EXPECT_NE(scene.light_pdf(ref, *h, LightSampling::SolidAngle), scene.light_pdf(ref, *h, LightSampling::Area));
  };
  for (const auto& [z, same] : {std::pair{0.7f, LightSampling::Area}, std::pair{1.5f, LightSampling::SolidAngle},
                                std::pair{30.0f, LightSampling::Area}})
    expect_auto_is(scene_of(rectangle(z)), z, automatic, same);
  // A second light of the same power, far to the side, halves the first one's pmf.
  auto with_twin = [](float z) {
    SceneDesc d;
    d.materials = {Material::diffuse(Color::Zero())};
    d.shapes = {rectangle(z), quad_light(Vec3(99, -1, z), Vec3(2, 0, 0), Vec3(0, 2, 0))};
    return Scene(d);
  };
  expect_auto_is(with_twin(1.5f), 1.5f, automatic, LightSampling::Area);
  LightStrategy low = automatic;
  low.auto_threshold = 0.01f;
  expect_auto_is(with_twin(3.0f), 3.0f, low, LightSampling::SolidAngle);
}

// Solid angle sampling skips the spherical area where a bound without the map shows it below the 3e-4 sr
// fallback (LightSet::surely_too_small: A / d^2, d the distance to the light's bounding ball). The bound never
// skips a light whose exact solid angle (the spherical triangles' formula) reaches the fallback: over 20000
// random triangles and parallelograms (edges 0.01 to 1) seen from random points 0.1 to 1000 away in every
// direction, front and back. And it is not vacuous: it decides more than 90% of the cases whose exact solid
// angle is below a third of the fallback (measured: 11441 of 11801).
TEST(QuadLuminaire, TheFallbackBoundNeverSkipsAUsableSolidAngle) {
  Rng rng(41, 0, 0);
  int decided_far = 0, far_below = 0;
  for (int i = 0; i < 20000; ++i) {
    const float size = std::pow(10.0f, -2.0f + 2.0f * rng.next_1d());
    const Vec3 e1 = size * sample_uniform_sphere(rng.next_2d()), e2 = size * sample_uniform_sphere(rng.next_2d());
    const bool quad = i % 2 == 0;
    ShapeDesc s = quad_light(Vec3::Zero(), e1, e2);
    if (!quad) {
      s.quad = false;
      s.positions.pop_back();
      s.indices = {0, 1, 2};
    }
    const LightSet lights({s}, Color::Zero(), 1.0f);
    if (lights.lights().empty() || !(lights.lights()[0].area > 0.0f)) continue;
    const Vec3 ref = std::pow(10.0f, -1.0f + 4.0f * rng.next_1d()) * sample_uniform_sphere(rng.next_2d());
    // The exact solid angle: the triangles (0, 1, 2) and (0, 2, 3) of the light's vertices, seen from ref.
    double omega = 0.0;
    const auto unit = [&](const Vec3& v) { return (v - ref).cast<double>().normalized().eval(); };
    for (std::size_t t = 0; t + 2 < s.positions.size(); ++t)
      omega += spherical_triangle_area(unit(s.positions[0]), unit(s.positions[t + 1]), unit(s.positions[t + 2]));
    const bool decided = LightSet::surely_too_small(lights.lights()[0], ref);
    if (decided) {
      ASSERT_LT(omega, LightSet::kMinSphericalArea) << "light " << i << " from " << ref.transpose();
    }
    if (omega < LightSet::kMinSphericalArea / 3.0) {
      ++far_below;
      if (decided) ++decided_far;
    }
  }
  std::cout << "the bound decided " << decided_far << " of " << far_below << " lights below a third of the fallback\n";
  EXPECT_GT(decided_far, 0.9 * far_below);
}

TEST(QuadLuminaire, OneLightOfTheQuadsPowerAndTwoForAQuadThatIsNoParallelogram) {
  const Scene quad = scene_of(rectangle(1.0f));
  ASSERT_EQ(quad.lights().size(), 1u);
  EXPECT_FLOAT_EQ(quad.lights()[0].area, 4.0f);
  // Not a parallelogram (one corner moved): two triangle lights, chosen in proportion to their areas.
  ShapeDesc kite = rectangle(1.0f);
  kite.positions[2] += Vec3(0.5f, 0.5f, 0.0f);
  const Scene two = scene_of(kite);
  ASSERT_EQ(two.lights().size(), 2u);
  EXPECT_EQ(two.lights()[0].kind, Light::Kind::Triangle);
  const float a0 = two.lights()[0].area, a1 = two.lights()[1].area;
  EXPECT_NEAR(two.light_power_selection().pmf(0), a0 / (a0 + a1), 1e-6f);
}

TEST(DiscreteChoice, AStratifiedSampleStaysStratifiedWithinEachChoice) {
  // N stratified values through a 0.3 / 0.7 choice: each entry's rescaled values are again one per stratum
  // of width 1 / (N p), so their gaps never exceed that width (by rounding only).
  const std::vector<double> w = {0.3, 0.7};
  const DiscreteDistribution d(w);
  constexpr int N = 4096;
  std::vector<float> by_entry[2];
  for (int i = 0; i < N; ++i) {
    float u = (static_cast<float>(i) + 0.5f) / N;
    const std::size_t k = d.sample(u);
    by_entry[k].push_back(u);
  }
  for (int k = 0; k < 2; ++k) {
    std::vector<float>& v = by_entry[k];
    std::sort(v.begin(), v.end());
    const double width = 1.0 / (N * w[k]);
    EXPECT_NEAR(static_cast<double>(v.size()), N * w[k], 1.0);
    EXPECT_LE(v.front(), width + 1e-5);
    EXPECT_GE(v.back(), 1.0 - width - 1e-5);
    for (std::size_t i = 1; i < v.size(); ++i) ASSERT_LE(v[i] - v[i - 1], width * (1 + 1e-3)) << k << " " << i;
  }
}

}  // namespace pathlab
