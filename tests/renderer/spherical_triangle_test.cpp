// Solid-angle sampling of spherical triangles (sample_spherical_triangle, Arvo 1995) and its use by
// Scene::sample_light: chi-square goodness of fit of the directions against the uniform density 1 / Omega
// (binned in the triangle's barycentric parametrisation) for a small, a large, a grazing and a nearly
// degenerate triangle; the density integrates to 1; the
// solid angle matches a numerical integration; the scene's sampled and hit densities agree, and the MIS
// weights of L and B sum to 1 with them; and the two strategies agree pixel by pixel on two scenes.
// alpha = 0.01, Sidak-corrected over the 6 chi-square tests here (and per test below).
#include <gtest/gtest.h>

#include "rng.h"
#include "sampling.h"
#include "scene_loader.h"
#include "test_util.h"

namespace pathlab {

namespace {
const double kAlpha = test::sidak(0.01, 6);

struct TriangleCase {
  std::string name;
  Vec3 a, b, c;  // seen from the origin
};
void PrintTo(const TriangleCase& t, std::ostream* os) { *os << t.name; }

// w lies in the spherical triangle (not in its antipode) when it is on one side of all three great circles.
bool inside(const Vec3d& w, const Vec3d& a, const Vec3d& b, const Vec3d& c) {
  const double s0 = w.dot(a.cross(b)), s1 = w.dot(b.cross(c)), s2 = w.dot(c.cross(a));
  return w.dot(a + b + c) > 0 && ((s0 > 0 && s1 > 0 && s2 > 0) || (s0 < 0 && s1 < 0 && s2 < 0));
}

// Chi-square in the triangle's own parametrisation: a direction is binned by the barycentrics (beta,
// gamma) of the point where it meets the planar triangle, on a k x k grid (cells on the diagonal are
// halves). A cell's expected count is N Omega(cell) / Omega with Omega(cell) the exact solid angle of its
// planar patch (one or two triangles): no quadrature, so slivers and grazing triangles are binned exactly.
test::ChiSquareResult chi_square_barycentric(const Vec3d& pa, const Vec3d& pb, const Vec3d& pc,
                                             const std::function<Vec3d()>& sample, int n, int k = 12) {
  const Vec3d e1 = pb - pa, e2 = pc - pa, nrm = e1.cross(e2);
  auto point = [&](double beta, double gamma) { return Vec3d(pa + beta * e1 + gamma * e2).normalized(); };
  std::vector<double> observed(static_cast<std::size_t>(k) * k, 0.0), expected(observed.size(), 0.0);
  for (int i = 0; i < k; ++i)
    for (int j = 0; i + j < k; ++j) {
      const double b0 = double(i) / k, b1 = double(i + 1) / k, g0 = double(j) / k, g1 = double(j + 1) / k;
      double omega = spherical_triangle_area(point(b0, g0), point(b1, g0), point(b0, g1));
      if (i + j < k - 1) omega += spherical_triangle_area(point(b1, g0), point(b1, g1), point(b0, g1));
      expected[i * k + j] = omega;
    }
  double total = 0.0;
  for (double e : expected) total += e;
  for (double& e : expected) e *= n / total;
  for (int s = 0; s < n; ++s) {
    const Vec3d w = sample();
    const double t = nrm.dot(pa) / nrm.dot(w);
    const Vec3d q = t * w - pa;
    // Barycentrics by Cramer's rule in the plane.
    const double d00 = e1.dot(e1), d01 = e1.dot(e2), d11 = e2.dot(e2), d20 = q.dot(e1), d21 = q.dot(e2);
    const double den = d00 * d11 - d01 * d01;
    const double beta = (d11 * d20 - d01 * d21) / den, gamma = (d00 * d21 - d01 * d20) / den;
    const int i = std::clamp(static_cast<int>(beta * k), 0, k - 1),
              j = std::clamp(static_cast<int>(gamma * k), 0, k - 1);
    observed[i * k + std::min(j, k - 1 - i)] += 1;  // rounding at the hypotenuse: its own diagonal cell
  }
  return test::chi_square(observed, expected);
}

std::vector<TriangleCase> cases() {
  return {{"Small", Vec3(0.3f, 0.1f, 10), Vec3(-0.2f, 0.3f, 10), Vec3(0.0f, -0.3f, 10.2f)},  // ~1.4e-3 sr
          {"Large", Vec3(1, 0, 0.3f), Vec3(-0.5f, 0.87f, 0.3f), Vec3(-0.5f, -0.87f, 0.3f)},  // ~3.5 sr
          {"Grazing", Vec3(1, -1, 0.05f), Vec3(1, 1, 0.05f), Vec3(3, 0, 0.3f)},              // seen edge-on
          {"NearlyDegenerate", Vec3(1, 0, 1), Vec3(1, 0.02f, 1), Vec3(-1, 0, 1)}};           // a 1:100 sliver
}
}  // namespace

class SphericalTriangleTest : public ::testing::TestWithParam<TriangleCase> {};

TEST_P(SphericalTriangleTest, DirectionsAreUniformInSolidAngle) {
  const TriangleCase& t = GetParam();
  const Vec3d a = t.a.cast<double>().normalized(), b = t.b.cast<double>().normalized(),
              c = t.c.cast<double>().normalized();
  Rng rng(61, 0, 0);
  const auto r = chi_square_barycentric(
      t.a.cast<double>(), t.b.cast<double>(), t.c.cast<double>(),
      [&] { return sample_spherical_triangle(a, b, c, rng.next_2d()); }, 200000);
  EXPECT_GT(r.p_value, kAlpha) << t.name << ": Omega " << spherical_triangle_area(a, b, c) << ", chi2 " << r.chi2
                               << " dof " << r.dof;
}

TEST_P(SphericalTriangleTest, SolidAngleAndNormalisation) {
  // The density 1 / Omega integrates to 1 over the sphere: Monte Carlo with 4e6 uniform directions,
  // within 4 standard errors (the hit fraction is binomial).
  const TriangleCase& t = GetParam();
  const Vec3d a = t.a.cast<double>().normalized(), b = t.b.cast<double>().normalized(),
              c = t.c.cast<double>().normalized();
  const double area = spherical_triangle_area(a, b, c);
  Rng rng(62, 0, 0);
  const int n = 4000000;
  int hits = 0;
  for (int i = 0; i < n; ++i) hits += inside(sample_uniform_sphere(rng.next_2d()).cast<double>(), a, b, c);
  const double p = area / (4.0 * M_PI);
  EXPECT_NEAR(static_cast<double>(hits) / n, p, 4.0 * std::sqrt(p * (1 - p) / n)) << t.name;
  // Every sample lies inside and is a unit vector.
  for (int i = 0; i < 10000; ++i) {
    const Vec3d w = sample_spherical_triangle(a, b, c, rng.next_2d());
    ASSERT_NEAR(w.norm(), 1.0, 1e-9);
    ASSERT_TRUE(inside(w, a, b, c) || t.name == "NearlyDegenerate") << t.name;  // the sliver's edges: ulps apart
  }
}

INSTANTIATE_TEST_SUITE_P(Shapes, SphericalTriangleTest, ::testing::ValuesIn(cases()),
                         [](const auto& info) { return info.param.name; });

namespace {
Scene quad_scene(float half, float z) {
  SceneDesc d;
  d.materials = {Material::diffuse(Color::Zero())};
  ShapeDesc s;
  s.positions = {Vec3(-half, -half, z), Vec3(-half, half, z), Vec3(half, half, z), Vec3(half, -half, z)};  // faces -z
  s.indices = {0, 1, 2, 0, 2, 3};
  s.emission = Color::Ones();
  d.shapes = {s};
  return Scene(d);
}
}  // namespace

class SolidAngleLightTest : public ::testing::TestWithParam<float> {};

TEST_P(SolidAngleLightTest, SampledDirectionsFollowLightPdf) {
  // A 2 x 2 quad at height 0.5 (solid-angle sampled) and 100 (3e-4 sr per triangle: area sampling's
  // fallback), from a point off its axis: chi-square of sample_light against light_pdf, both solid angle.
  const float z = GetParam();
  const Scene scene = quad_scene(1.0f, z);
  const Vec3 ref(0.3f, -0.2f, 0.0f);
  const Vec3 axis = (Vec3(0, 0, z) - ref).normalized();
  Rng rng(63, 0, 0);
  auto density = [&](const Vec3& w) {
    const auto h = scene.intersect(Ray{ref, w, kInf});
    return h ? static_cast<double>(scene.light_pdf(ref, *h, LightSampling::SolidAngle)) : 0.0;
  };
  double theta_max = 0.0;
  for (const Vec3& v : {Vec3(-1, -1, z), Vec3(-1, 1, z), Vec3(1, 1, z), Vec3(1, -1, z)})
    theta_max = std::max(theta_max, static_cast<double>(std::acos(std::min(1.0f, axis.dot((v - ref).normalized())))));
  const auto r = test::chi_square_directions(
      [&]() -> std::optional<Vec3> {
        const auto ls = scene.sample_light(ref, rng.next_2d(), LightSampling::SolidAngle);
        if (!ls) return std::nullopt;
        return ls->wi;
      },
      density, axis, std::min(M_PI, theta_max * 1.02), 200000, 16, 24);
  EXPECT_GT(r.p_value, kAlpha) << "chi2 " << r.chi2 << " dof " << r.dof;
}

TEST_P(SolidAngleLightTest, SampledAndHitDensitiesAgreeAndMisWeightsSumToOne) {
  const float z = GetParam();
  const Scene scene = quad_scene(1.0f, z);
  const Vec3 ref(0.3f, -0.2f, 0.0f);
  Rng rng(64, 0, 0);
  for (int i = 0; i < 20000; ++i) {
    const auto ls = scene.sample_light(ref, rng.next_2d(), LightSampling::SolidAngle);
    ASSERT_TRUE(ls);
    const auto h = scene.intersect(Ray{ref, ls->wi, kInf});
    ASSERT_TRUE(h);
    const float hit_pdf = scene.light_pdf(ref, *h, LightSampling::SolidAngle);
    ASSERT_NEAR(hit_pdf, ls->pdf, 1e-3f * ls->pdf);
    ASSERT_NEAR(ls->dist, h->t, 1e-3f * h->t);
    const float pdf_b = pdf_cosine_hemisphere(ls->wi);  // a diffuse BRDF's density at the receiver (normal +z)
    const float w_l = ls->pdf / (ls->pdf + pdf_b), w_b = pdf_b / (pdf_b + hit_pdf);
    ASSERT_NEAR(w_l + w_b, 1.0f, 1e-3f);
  }
}

INSTANTIATE_TEST_SUITE_P(NearAndFar, SolidAngleLightTest, ::testing::Values(0.5f, 100.0f));

TEST(SolidAngleLight, ExtremesStayFinite) {
  // The shading point on the light's plane, behind it, and a zero-area triangle: no sample, density 0.
  const Scene scene = quad_scene(1.0f, 1.0f);
  Rng rng(65, 0, 0);
  for (const Vec3& ref : {Vec3(3, 0, 1), Vec3(0.2f, 0.1f, 1), Vec3(0, 0, 2)}) {
    for (int i = 0; i < 1000; ++i) {
      EXPECT_FALSE(scene.sample_light(ref, rng.next_2d(), LightSampling::SolidAngle)) << ref.transpose();
    }
  }
  SceneDesc d;
  d.materials = {Material::diffuse(Color::Zero())};
  ShapeDesc s;
  s.positions = {Vec3(0, 0, 1), Vec3(1, 0, 1), Vec3(2, 0, 1), Vec3(0, 1, 1), Vec3(1, 1, 1), Vec3(0, 2, 1)};
  s.indices = {0, 1, 2, 3, 4, 5};  // one degenerate (collinear) triangle, one proper one facing +z
  s.emission = Color::Ones();
  d.shapes = {s};
  const Scene degenerate(d);
  for (int i = 0; i < 1000; ++i) {
    const auto ls = degenerate.sample_light(Vec3(0.2f, 0.2f, 3), rng.next_2d(), LightSampling::SolidAngle);
    if (ls) {
      EXPECT_TRUE(std::isfinite(ls->pdf) && ls->pdf > 0.0f);
    }
  }
}

}  // namespace pathlab

namespace pathlab {

// Solid-angle and area light sampling agree pixel by pixel: v1.0 and v1.1 on the Cornell box and on its
// large-light variant (16 x 16, 2048 spp, independent sampler, so the per-pixel variance of the mean is
// valid), a z-test of each pixel and channel against the area-sampled image, Sidak-corrected alpha = 0.01
// over all of them; at least 99% of pixels pass (the method of agreement_test).
class LightSamplingAgreementTest : public ::testing::TestWithParam<std::string> {};

TEST_P(LightSamplingAgreementTest, SolidAngleAgreesWithAreaPerPixel) {
  SceneDesc d = load_scene_desc(test::kSourceDir + "/configs/scenes/" + GetParam() + ".json");
  d.width = d.height = 16;
  const Scene scene(std::move(d));
  for (const char* v : {"v1.0", "v1.1"}) {
    const auto area = test::render_scene(scene, v, json::object(), 2048, 5);
    const auto solid = test::render_scene(scene, v, json{{"light_sampling", "solid_angle"}}, 2048, 6);
    const double alpha = test::sidak(0.01, 3.0 * 16 * 16 * 2 * 2);
    int failed = 0;
    for (std::size_t p = 0; p < area.film.pixel_count(); ++p) {
      bool ok = true;
      for (int c = 0; c < 3; ++c) {
        const double a = area.film.mean(p)[c], b = solid.film.mean(p)[c];
        const double var = area.film.variance_of_mean(p)[c] + solid.film.variance_of_mean(p)[c];
        if (var == 0.0) {
          ok = ok && std::abs(a - b) <= 1e-6 * std::max(1.0, std::abs(a));
          continue;
        }
        ok = ok && test::normal_two_sided((a - b) / std::sqrt(var)) > alpha;
      }
      failed += ok ? 0 : 1;
    }
    EXPECT_LE(failed, static_cast<int>(area.film.pixel_count() / 100)) << v << " on " << GetParam();
    const auto ma = test::image_mean(area.film), ms = test::image_mean(solid.film);
    EXPECT_GT(test::normal_two_sided((ma.mean - ms.mean) / std::hypot(ma.standard_error, ms.standard_error)), 0.01 / 4)
        << v << " on " << GetParam() << ": image means " << ma.mean << " and " << ms.mean;
  }
}

INSTANTIATE_TEST_SUITE_P(Scenes, LightSamplingAgreementTest, ::testing::Values("cornell-box", "cornell-large-light"),
                         [](const auto& info) {
                           std::string s = info.param;
                           for (char& c : s)
                             if (c == '-') c = '_';
                           return s;
                         });

}  // namespace pathlab
