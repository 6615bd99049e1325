// The BRDFs: sampling matches pdf (chi-square, alpha = 0.01 Sidak-corrected over this file), the pdf
// integrates to at most 1, reciprocity, energy conservation and the white furnace of the glossy lobe.
#include "material.h"

#include <gtest/gtest.h>

#include "rng.h"
#include "sampling.h"
#include "test_util.h"

namespace pathlab {

namespace {
const double kAlpha = test::sidak(0.01, 14);
Vec3 incident(double theta) {
  return Vec3(static_cast<float>(std::sin(theta)), 0.0f, static_cast<float>(std::cos(theta)));
}
}  // namespace

struct LobeCase {
  double exponent;
  double theta_o;  // incidence, radians from the normal
  float kd;
};

void PrintTo(const LobeCase& c, std::ostream* os) {
  *os << "n=" << c.exponent << " theta=" << c.theta_o << " kd=" << c.kd;
}

class GlossyLobeTest : public ::testing::TestWithParam<LobeCase> {};

TEST_P(GlossyLobeTest, SampleMatchesPdf) {
  const auto c = GetParam();
  const Material m = Material::glossy(Color::Constant(c.kd), Color::Constant(1.0f - c.kd), c.exponent);
  const Vec3 wo = incident(c.theta_o);
  Rng rng(11, static_cast<std::uint64_t>(c.exponent), static_cast<std::uint64_t>(c.theta_o * 1000));
  auto sample = [&]() -> std::optional<Vec3> {
    const Vec2 u = rng.next_2d();
    const auto s = bsdf_sample(m, wo, u);
    if (!s) return std::nullopt;
    return s->wi;
  };
  auto pdf = [&](const Vec3& wi) { return static_cast<double>(bsdf_pdf(m, wo, wi)); };
  const Vec3 mirror(-wo.x(), -wo.y(), wo.z());
  // A diffuse part spreads samples over the hemisphere: then test on the whole sphere.
  const double theta_max = c.kd > 0.0f ? M_PI : std::min(M_PI, 5.0 / std::sqrt(c.exponent + 1.0));
  const auto r = test::chi_square_directions(sample, pdf, mirror, theta_max, 200000);
  EXPECT_GT(r.p_value, kAlpha) << "chi2 " << r.chi2 << " dof " << r.dof;
}

TEST_P(GlossyLobeTest, EnergyConservationAndWeights) {
  // Directional albedo = E[f cos / pdf] <= 1, and each weight equals f cos / pdf recomputed.
  const auto c = GetParam();
  const Material m = Material::glossy(Color::Constant(c.kd), Color::Constant(1.0f - c.kd), c.exponent);
  const Vec3 wo = incident(c.theta_o);
  Rng rng(12, 0, 0);
  const int n = 100000;
  double sum = 0.0, sum_sq = 0.0;
  for (int i = 0; i < n; ++i) {
    const Vec2 u = rng.next_2d();
    const auto s = bsdf_sample(m, wo, u);
    if (!s) continue;
    const double w = s->weight[0];
    const double expect = bsdf_eval(m, wo, s->wi)[0] * s->wi.z() / bsdf_pdf(m, wo, s->wi);
    ASSERT_NEAR(w, expect, 1e-4 * std::max(1.0, expect));
    sum += w;
    sum_sq += w * w;
  }
  const double mean = sum / n, se = std::sqrt(std::max(0.0, sum_sq / n - mean * mean) / n);
  EXPECT_LE(mean, 1.0 + 4.0 * se + 1e-6);
}

INSTANTIATE_TEST_SUITE_P(ExponentsAndIncidence, GlossyLobeTest,
                         ::testing::Values(LobeCase{1, 0.3, 0.0f}, LobeCase{10, 0.0, 0.0f}, LobeCase{10, 1.2, 0.3f},
                                           LobeCase{1e3, 0.7, 0.0f}, LobeCase{1e3, 1.5, 0.0f}, LobeCase{1e5, 0.4, 0.0f},
                                           LobeCase{1e5, 1.5707, 0.0f}),
                         [](const auto& info) {
                           return "n" + std::to_string(static_cast<long>(info.param.exponent)) + "_theta" +
                                  std::to_string(static_cast<int>(info.param.theta_o * 1000)) + "mrad_kd" +
                                  std::to_string(static_cast<int>(info.param.kd * 10));
                         });

TEST(Glossy, WhiteFurnaceAtNormalIncidence) {
  // At normal incidence the normalised lobe integrates exactly: int (n+2)/(2 pi) cos^(n+1) d omega = 1.
  for (double n : {1.0, 10.0, 1e3, 1e5}) {
    const Material m = Material::glossy(Color::Zero(), Color::Ones(), n);
    Rng rng(13, 0, 0);
    const int samples = 100000;
    double sum = 0.0, sum_sq = 0.0;
    for (int i = 0; i < samples; ++i) {
      const Vec2 u = rng.next_2d();
      const auto s = bsdf_sample(m, Vec3::UnitZ(), u);
      const double w = s ? s->weight[0] : 0.0;
      sum += w;
      sum_sq += w * w;
    }
    const double mean = sum / samples, se = std::sqrt(std::max(0.0, sum_sq / samples - mean * mean) / samples);
    EXPECT_NEAR(mean, 1.0, 4.0 * se + 1e-5) << "n " << n;
  }
}

TEST(Brdf, Reciprocity) {
  Rng rng(14, 0, 0);
  const Material mats[] = {Material::diffuse(Color(0.7f, 0.5f, 0.2f)),
                           Material::glossy(Color::Constant(0.2f), Color::Constant(0.7f), 30.0),
                           Material::glossy(Color::Zero(), Color::Ones(), 1e4)};
  for (const auto& m : mats)
    for (int i = 0; i < 1000; ++i) {
      const Vec3 a = sample_cosine_hemisphere(rng.next_2d()), b = sample_cosine_hemisphere(rng.next_2d());
      const Color fab = bsdf_eval(m, a, b), fba = bsdf_eval(m, b, a);
      for (int k = 0; k < 3; ++k) ASSERT_NEAR(fab[k], fba[k], 1e-5f * std::max(1.0f, fab[k]));
    }
}

TEST(Brdf, DiffuseAlbedoIsExact) {
  const Material m = Material::diffuse(Color(0.725f, 0.71f, 0.68f));
  Rng rng(15, 0, 0);
  const auto s = bsdf_sample(m, incident(0.5), rng.next_2d());
  ASSERT_TRUE(s);
  EXPECT_FLOAT_EQ(s->weight[0], 0.725f);  // f cos / pdf = albedo exactly
}

TEST(Brdf, MirrorIsADelta) {
  const Material m = Material::mirror(Color::Constant(0.9f));
  const Vec3 wo = incident(0.6);
  const auto s = bsdf_sample(m, wo, Vec2(0.3f, 0.3f));
  ASSERT_TRUE(s);
  EXPECT_TRUE(s->delta);
  EXPECT_NEAR(s->wi.x(), -wo.x(), 1e-7f);
  EXPECT_NEAR(s->wi.z(), wo.z(), 1e-7f);
  EXPECT_FLOAT_EQ(s->weight[0], 0.9f);
  EXPECT_EQ(bsdf_pdf(m, wo, s->wi), 0.0f);
  EXPECT_TRUE(is_black(bsdf_eval(m, wo, s->wi)));
}

}  // namespace pathlab
