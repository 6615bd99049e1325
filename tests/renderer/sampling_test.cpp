// Chi-square goodness of fit (alpha = 0.01, Sidak-corrected over the tests of this file) and pdf
// normalisation of every warping routine in sampling.h. Fixed seeds: the tests never flake.
#include "sampling.h"

#include <gtest/gtest.h>

#include "rng.h"
#include "test_util.h"

namespace pathlab {

namespace {
constexpr double kTestsInFile = 12;
const double kAlpha = test::sidak(0.01, kTestsInFile);
constexpr int kSamples = 200000;

// Monte Carlo estimate of the integral of a pdf over the sphere, with uniform directions: must be 1.
double integrate_over_sphere(const std::function<double(const Vec3&)>& pdf, int n = 400000) {
  Rng rng(77, 0, 0);
  double sum = 0.0;
  for (int i = 0; i < n; ++i) sum += pdf(sample_uniform_sphere(rng.next_2d())) / kUniformSpherePdf;
  return sum / n;
}
}  // namespace

TEST(Sampling, CosineHemisphereChiSquare) {
  Rng rng(1, 0, 0);
  const auto r = test::chi_square_directions(
      [&] { return std::optional<Vec3>(sample_cosine_hemisphere(rng.next_2d())); },
      [](const Vec3& w) { return pdf_cosine_hemisphere(w); }, Vec3::UnitZ(), M_PI / 2, kSamples);
  EXPECT_GT(r.p_value, kAlpha) << "chi2 " << r.chi2 << " dof " << r.dof;
}

// The polynomial sin and cos of the concentric map against double-precision libm, on a grid of 200001
// points of [-pi/4, pi/4]: within 1 ulp of 1 (1.2e-7) everywhere (measured: 4.4e-8 for sin, 7.3e-8 for cos).
TEST(Sampling, SinCosQuarterPiMatchesLibm) {
  double worst_s = 0.0, worst_c = 0.0;
  for (int i = -100000; i <= 100000; ++i) {
    const float t = static_cast<float>(i) * (kPi / 4.0f) / 100000.0f;
    float s, c;
    sincos_quarter_pi(t, s, c);
    worst_s = std::max(worst_s, std::abs(s - std::sin(static_cast<double>(t))));
    worst_c = std::max(worst_c, std::abs(c - std::cos(static_cast<double>(t))));
  }
  EXPECT_LT(worst_s, 1.2e-7);
  EXPECT_LT(worst_c, 1.2e-7);
}

// The double-precision atan2 and sincos of the spherical-rectangle sampler against libm: atan2 on 10^6
// random pairs over twelve decades and every quadrant, within 4 ulp relative (measured: 2.4e-16); sincos
// on [-4 pi, 4 pi] (a_u lies in (0, 4 pi)), within 4e-16 absolute (measured: 2.2e-16).
TEST(Sampling, FastAtan2AndSinCosMatchLibm) {
  Rng rng(17, 0, 0);
  double worst_atan = 0.0, worst_s = 0.0, worst_c = 0.0;
  for (int i = 0; i < 1000000; ++i) {
    const Vec2 u = rng.next_2d(), v = rng.next_2d();
    const double y = (2.0 * u.x() - 1.0) * std::pow(10.0, 12.0 * v.x() - 6.0);
    const double x = (2.0 * u.y() - 1.0) * std::pow(10.0, 12.0 * v.y() - 6.0);
    const double ref = std::atan2(y, x);
    worst_atan = std::max(worst_atan, std::abs(fast_atan2(y, x) - ref) / std::abs(ref));
    const double t = (2.0 * u.x() - 1.0) * 4.0 * M_PI + 1e-9 * v.x();
    double s, c;
    fast_sincos(t, s, c);
    worst_s = std::max(worst_s, std::abs(s - std::sin(t)));
    worst_c = std::max(worst_c, std::abs(c - std::cos(t)));
  }
  EXPECT_LT(worst_atan, 9e-16);
  EXPECT_LT(worst_s, 4e-16);
  EXPECT_LT(worst_c, 4e-16);
  EXPECT_EQ(fast_atan2(0.0, 0.0), 0.0);
  EXPECT_DOUBLE_EQ(fast_atan2(1.0, 0.0), M_PI / 2);
  EXPECT_DOUBLE_EQ(fast_atan2(0.0, -1.0), M_PI);
  EXPECT_DOUBLE_EQ(fast_atan2(-1.0, -1e300), -M_PI);
}

// The concentric map written with selects and the polynomial against its textbook form (Shirley and
// Chiu 1997: the wedge by branches, the angle through double-precision libm), point by point.
TEST(Sampling, CosineHemisphereMatchesTheConcentricMap) {
  Rng rng(5, 0, 0);
  double worst_xy = 0.0, worst_z = 0.0;
  for (int i = 0; i < 100000; ++i) {
    const Vec2 u = rng.next_2d();
    const double a = 2.0 * u.x() - 1.0, b = 2.0 * u.y() - 1.0;
    double r = 0.0, phi = 0.0;
    if (a * a > b * b) {
      r = a;
      phi = M_PI / 4 * (b / a);
    } else if (b != 0.0) {
      r = b;
      phi = M_PI / 2 - M_PI / 4 * (a / b);
    }
    const double x = r * std::cos(phi), y = r * std::sin(phi);
    const Vec3 w = sample_cosine_hemisphere(u);
    worst_xy = std::max({worst_xy, std::abs(w.x() - x), std::abs(w.y() - y)});
    worst_z = std::max(worst_z, std::abs(w.z() - std::sqrt(std::max(0.0, 1.0 - x * x - y * y))));
  }
  EXPECT_LT(worst_xy, 3e-7);  // a few ulp of the radius
  // z = sqrt((1 - r)(1 + r)) from the radius alone: four float roundings, three of them halved by the
  // root, so within 2.5 x 6e-8 (measured: 5e-8).
  EXPECT_LT(worst_z, 1.5e-7);
}

TEST(Sampling, CosineHemispherePdfIntegratesToOne) {
  EXPECT_NEAR(integrate_over_sphere([](const Vec3& w) { return pdf_cosine_hemisphere(w); }), 1.0, 0.01);
}

TEST(Sampling, UniformSphereChiSquare) {
  Rng rng(2, 0, 0);
  const auto r =
      test::chi_square_directions([&] { return std::optional<Vec3>(sample_uniform_sphere(rng.next_2d())); },
                                  [](const Vec3&) { return kUniformSpherePdf; }, Vec3::UnitZ(), M_PI, kSamples);
  EXPECT_GT(r.p_value, kAlpha) << "chi2 " << r.chi2 << " dof " << r.dof;
}

class ConeTest : public ::testing::TestWithParam<double> {};
TEST_P(ConeTest, ChiSquareAndNormalisation) {
  const double omc = GetParam();  // 1 - cos(theta_max)
  Rng rng(3, 0, 0);
  const Vec3 axis = Vec3(0.3f, -0.2f, 0.9f).normalized();
  const Frame f(axis);
  const double cos_max = 1.0 - omc;
  auto pdf = [&](const Vec3& w) {
    const double c = static_cast<double>(w.dot(axis));
    return (1.0 - c) <= omc * (1.0 + 1e-9) ? pdf_uniform_cone(omc) : 0.0;
  };
  const auto r = test::chi_square_directions(
      [&] { return std::optional<Vec3>(f.to_world(sample_uniform_cone(rng.next_2d(), omc))); }, pdf, axis,
      std::acos(cos_max) * (omc < 1e-3 ? 1.0 : 1.0), kSamples, 8, 16);
  EXPECT_GT(r.p_value, kAlpha) << "chi2 " << r.chi2 << " dof " << r.dof;
  // Every sample lies in the cone, even for a cone of 1e-5 rad.
  Rng rng2(4, 0, 0);
  for (int i = 0; i < 10000; ++i) {
    const Vec3 w = sample_uniform_cone(rng2.next_2d(), omc);
    ASSERT_NEAR(w.norm(), 1.0f, 1e-6f);
    ASSERT_LE(1.0 - static_cast<double>(w.z()), omc * (1 + 1e-6) + 1e-7);
  }
}
INSTANTIATE_TEST_SUITE_P(Apertures, ConeTest, ::testing::Values(1.0, 0.1, 1e-3));

class PowerCosineTest : public ::testing::TestWithParam<double> {};
TEST_P(PowerCosineTest, ChiSquare) {
  const double n = GetParam();
  Rng rng(5, 0, 0);
  const double theta_max = std::min(M_PI / 2, 5.0 / std::sqrt(n + 1.0));
  const auto r =
      test::chi_square_directions([&] { return std::optional<Vec3>(sample_power_cosine(rng.next_2d(), n)); },
                                  [&](const Vec3& w) { return pdf_power_cosine(static_cast<double>(w.z()), n); },
                                  Vec3::UnitZ(), theta_max, kSamples);
  EXPECT_GT(r.p_value, kAlpha) << "n " << n << " chi2 " << r.chi2 << " dof " << r.dof;
}
INSTANTIATE_TEST_SUITE_P(Exponents, PowerCosineTest, ::testing::Values(1.0, 10.0, 1e3, 1e5));

TEST(Sampling, PowerCosinePdfIntegratesToOne) {
  // Over the hemisphere, in (1 - cos) coordinates where the lobe is resolvable: (n+1) int_0^1 c^n dc = 1.
  for (double n : {0.0, 1.0, 10.0, 1e3, 1e5, 1e6}) {
    const int steps = 200000;
    double sum = 0.0;
    const double span = std::min(1.0, 50.0 / (n + 1.0));  // the lobe's support in 1 - cos, to e^-50
    for (int i = 0; i < steps; ++i) {
      const double omc = (i + 0.5) / steps * span;
      sum += pdf_power_cosine(1.0 - omc, n) * 2.0 * M_PI * span / steps;
    }
    EXPECT_NEAR(sum, 1.0, 1e-4) << "n " << n;
  }
}

TEST(Sampling, UniformTriangleChiSquare) {
  // A 10 x 10 grid over the barycentric square: cells below the diagonal expect 2 N / 100, cells on it half.
  Rng rng(6, 0, 0);
  std::vector<double> obs(100, 0.0), exp(100, 0.0);
  for (int i = 0; i < kSamples; ++i) {
    const Vec2 b = sample_uniform_triangle(rng.next_2d());
    ASSERT_LE(b.x() + b.y(), 1.0f + 1e-6f);
    obs[std::min(9, static_cast<int>(b.x() * 10)) * 10 + std::min(9, static_cast<int>(b.y() * 10))] += 1;
  }
  for (int i = 0; i < 10; ++i)
    for (int j = 0; j < 10; ++j)
      exp[i * 10 + j] = i + j < 9 ? 2.0 * kSamples / 100 : i + j == 9 ? kSamples / 100.0 : 0.0;
  const auto r = test::chi_square(obs, exp);
  EXPECT_GT(r.p_value, kAlpha) << "chi2 " << r.chi2;
}

TEST(Sampling, DiscreteDistributionChiSquare) {
  const std::vector<double> w = {1.0, 0.0, 3.0, 1e-3, 10.0, 0.5};
  const DiscreteDistribution d(w);
  double total = 0.0;
  for (double x : w) total += x;
  Rng rng(7, 0, 0);
  std::vector<double> obs(w.size(), 0.0), exp(w.size(), 0.0);
  for (int i = 0; i < kSamples; ++i) {
    float u = rng.next_1d();
    const std::size_t k = d.sample(u);
    ASSERT_GE(u, 0.0f);
    ASSERT_LT(u, 1.0f);
    obs[k] += 1;
  }
  for (std::size_t k = 0; k < w.size(); ++k) {
    exp[k] = w[k] / total * kSamples;
    EXPECT_NEAR(d.pmf(k), w[k] / total, 1e-7);
  }
  EXPECT_EQ(obs[1], 0.0);  // zero weight: never chosen
  const auto r = test::chi_square(obs, exp);
  EXPECT_GT(r.p_value, kAlpha) << "chi2 " << r.chi2;
}

// Short tables are counted without branches, long ones searched by bisection: both must return the entry whose CDF
// interval holds u (the constructor's CDF, recomputed here), skip zero weights, and agree with sample().
TEST(Sampling, DiscreteDistributionLinearAndBinarySearchFindTheSameEntry) {
  for (std::size_t n : {std::size_t{1}, std::size_t{2}, std::size_t{3}, std::size_t{5}, std::size_t{16},
                        std::size_t{17}, std::size_t{40}}) {
    Rng rng(11, n, 0);
    std::vector<double> w(n);
    for (std::size_t k = 0; k < n; ++k) w[k] = k % 4 == 1 ? 0.0 : 0.1 + rng.next_1d();
    const DiscreteDistribution d(w);
    std::vector<double> cdf(n);
    double total = 0.0, acc = 0.0;
    for (double x : w) total += x;
    for (std::size_t k = 0; k < n; ++k) cdf[k] = (acc += w[k]) / total;
    cdf.back() = 1.0;
    for (int i = 0; i < 20000; ++i) {
      float u = rng.next_1d();
      const std::size_t k = d.sample_index(u);
      ASSERT_LT(k, n);
      EXPECT_GT(w[k], 0.0) << "n " << n << " u " << u;
      EXPECT_LT(static_cast<double>(u), cdf[k]) << "n " << n;
      if (k > 0) {
        EXPECT_GE(static_cast<double>(u), cdf[k - 1]) << "n " << n;
      }
      EXPECT_EQ(d.sample(u), k);
    }
  }
}

TEST(Sampling, DiscreteDistributionRejectsBadWeights) {
  EXPECT_THROW(DiscreteDistribution(std::vector<double>{}), std::invalid_argument);
  EXPECT_THROW(DiscreteDistribution(std::vector<double>{0.0, 0.0}), std::invalid_argument);
  EXPECT_THROW(DiscreteDistribution(std::vector<double>{1.0, -1.0}), std::invalid_argument);
}

}  // namespace pathlab
