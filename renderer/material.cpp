#include "material.h"

#include "sampling.h"

namespace pathlab {

Material Material::diffuse(const Color& albedo) {
  Material m;
  m.kind = MaterialKind::Diffuse;
  m.kd = albedo;
  return m;
}

Material Material::glossy(const Color& kd, const Color& ks, double exponent) {
  Material m;
  m.kind = MaterialKind::Glossy;
  m.kd = kd;
  m.ks = ks;
  m.exponent = exponent;
  // Sample each lobe in proportion to its albedo, so the weight f cos / pdf stays near the albedo.
  const float wd = kd.mean(), ws = ks.mean();
  m.p_lobe = ws + wd > 0.0f ? ws / (ws + wd) : 1.0f;
  return m;
}

Material Material::mirror(const Color& reflectance) {
  Material m;
  m.kind = MaterialKind::Mirror;
  m.kd = Color::Zero();
  m.ks = reflectance;
  return m;
}

namespace {
// 1 - cos(alpha) between wi and the mirror direction r of wo, as half the squared chord |wi - r|^2 in
// double: for n = 1e5 the lobe is 3e-3 rad wide, where 1 - dot(wi, r) in float would lose the lobe.
double one_minus_cos_to_mirror(const Vec3& wo, const Vec3& wi) {
  const double dx = static_cast<double>(wi.x()) + wo.x(), dy = static_cast<double>(wi.y()) + wo.y(),
               dz = static_cast<double>(wi.z()) - wo.z();
  return 0.5 * (dx * dx + dy * dy + dz * dz);
}
// cos^n(alpha) from 1 - cos(alpha), zero beyond 90 degrees.
double power_cosine(double omc, double n) {
  if (omc >= 1.0) return 0.0;
  return n == 0.0 ? 1.0 : std::exp(n * std::log1p(-omc));
}
}  // namespace

Color bsdf_eval(const Material& m, const Vec3& wo, const Vec3& wi) {
  if (wo.z() <= 0.0f || wi.z() <= 0.0f) return Color::Zero();
  switch (m.kind) {
    case MaterialKind::Diffuse:
      return m.kd * kInvPi;
    case MaterialKind::Glossy: {
      const double lobe = (m.exponent + 2.0) / (2.0 * M_PI) * power_cosine(one_minus_cos_to_mirror(wo, wi), m.exponent);
      return m.kd * kInvPi + m.ks * static_cast<float>(lobe);
    }
    case MaterialKind::Mirror:
      return Color::Zero();
  }
  return Color::Zero();
}

float bsdf_pdf(const Material& m, const Vec3& wo, const Vec3& wi) {
  if (wo.z() <= 0.0f || wi.z() <= 0.0f) return 0.0f;
  switch (m.kind) {
    case MaterialKind::Diffuse:
      return pdf_cosine_hemisphere(wi);
    case MaterialKind::Glossy: {
      const double lobe = (m.exponent + 1.0) / (2.0 * M_PI) * power_cosine(one_minus_cos_to_mirror(wo, wi), m.exponent);
      return static_cast<float>((1.0 - m.p_lobe) * wi.z() * M_1_PI + m.p_lobe * lobe);
    }
    case MaterialKind::Mirror:
      return 0.0f;
  }
  return 0.0f;
}

std::optional<BsdfSample> bsdf_sample(const Material& m, const Vec3& wo, const Vec2& u) {
  if (wo.z() <= 0.0f) return std::nullopt;
  switch (m.kind) {
    case MaterialKind::Diffuse: {
      const Vec3 wi = sample_cosine_hemisphere(u);
      if (wi.z() <= 0.0f) return std::nullopt;
      return BsdfSample{wi, m.kd, pdf_cosine_hemisphere(wi), false};  // (albedo/pi) cos / (cos/pi)
    }
    case MaterialKind::Glossy: {
      Vec3 wi;
      constexpr float kBelowOne = 0.99999994f;
      if (u.x() < m.p_lobe) {
        const Vec3 r(-wo.x(), -wo.y(), wo.z());
        wi = Frame(r).to_world(sample_power_cosine(Vec2(std::min(u.x() / m.p_lobe, kBelowOne), u.y()), m.exponent));
      } else {
        const float ur = std::min((u.x() - m.p_lobe) / (1.0f - m.p_lobe), kBelowOne);
        wi = sample_cosine_hemisphere(Vec2(ur, u.y()));
      }
      if (wi.z() <= 0.0f) return std::nullopt;  // the lobe leaks below the surface near grazing
      wi.normalize();
      const float pdf = bsdf_pdf(m, wo, wi);
      if (!(pdf > 0.0f)) return std::nullopt;
      return BsdfSample{wi, bsdf_eval(m, wo, wi) * (wi.z() / pdf), pdf, false};
    }
    case MaterialKind::Mirror:
      return BsdfSample{Vec3(-wo.x(), -wo.y(), wo.z()), m.ks, 0.0f, true};
  }
  return std::nullopt;
}

}  // namespace pathlab
