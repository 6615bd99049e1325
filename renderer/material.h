// The three reflectance models the scenes need, as one closed set (an enum switch, no virtual calls):
//   diffuse  f = albedo / pi
//   glossy   f = kd / pi + ks (n + 2) / (2 pi) cos^n(alpha), alpha the angle between wi and the mirror
//            direction of wo: the normalised modified Phong model (Lafortune & Willems 1994), energy
//            conserving for kd + ks <= 1; sampled exactly by a mixture of the cosine and cos^n lobes
//   mirror   an ideal specular reflector of reflectance R (a delta distribution)
// Directions are in the local shading frame (z = normal, on the side of wo); both point away from the surface.
#pragma once

#include <optional>

#include "math.h"

namespace pathlab {

enum class MaterialKind { Diffuse, Glossy, Mirror };

struct Material {
  MaterialKind kind = MaterialKind::Diffuse;
  Color kd = Color::Constant(0.5f);  // diffuse albedo (diffuse, glossy)
  Color ks = Color::Zero();          // specular albedo (glossy), reflectance (mirror)
  double exponent = 1.0;             // Phong exponent n (glossy)
  float p_lobe = 0.0f;               // probability of sampling the glossy lobe rather than the cosine lobe

  static Material diffuse(const Color& albedo);
  static Material glossy(const Color& kd, const Color& ks, double exponent);
  static Material mirror(const Color& reflectance);

  bool is_delta() const { return kind == MaterialKind::Mirror; }
  // A bound on the directional albedo, used by albedo-driven Russian roulette.
  Color albedo() const { return kind == MaterialKind::Mirror ? ks : kd + ks; }
};

struct BsdfSample {
  Vec3 wi;       // local frame
  Color weight;  // f cos / pdf (for a delta lobe: R)
  float pdf;     // solid-angle density; 0 marks a delta lobe
  bool delta;
};

// f(wo, wi) without the cosine; zero for the delta lobe or when either direction is below the surface.
Color bsdf_eval(const Material& m, const Vec3& wo, const Vec3& wi);
// The solid-angle density with which bsdf_sample draws wi; zero for the delta lobe.
float bsdf_pdf(const Material& m, const Vec3& wo, const Vec3& wi);
// Draws wi from the BRDF's own distribution; nullopt when the sampled direction is below the surface. A
// glossy BRDF's lobe is chosen with u.x (specular below p_lobe), which, rescaled to the chosen lobe's
// interval, is then the first value of that lobe's direction sample: the choice takes no dimension.
std::optional<BsdfSample> bsdf_sample(const Material& m, const Vec3& wo, const Vec2& u);

}  // namespace pathlab
