// Warping of uniform samples to the distributions the estimators draw from, each with its density.
// Every routine here has a chi-square and a normalisation test in tests/renderer/sampling_test.cpp.
#pragma once

#include <algorithm>
#include <span>
#include <vector>

#include "math.h"

namespace pathlab {

// Cosine-weighted hemisphere around +z (uniform in projected solid angle): pdf = cos(theta) / pi.
inline Vec3 sample_cosine_hemisphere(const Vec2& u) {
  // Malley's method: uniform on the disk (Shirley-Chiu concentric map), projected up. Written with
  // selects rather than branches: which wedge u falls in is a coin flip the branch predictor loses.
  // The angle is phi = t in the horizontal wedges and pi/2 - t in the vertical ones, t = (pi/4) ratio in
  // [-pi/4, pi/4], so cos and sin of phi are those of t, swapped in the vertical wedges.
  const float a = 2.0f * u.x() - 1.0f, b = 2.0f * u.y() - 1.0f;
  const bool horizontal = a * a > b * b;
  const bool centre = a == 0.0f && b == 0.0f;
  const float r = centre ? 0.0f : horizontal ? a : b;
  const float t = centre ? 0.0f : (kPi / 4.0f) * (horizontal ? b / a : a / b);
  float sin_t, cos_t;
  sincos_quarter_pi(t, sin_t, cos_t);
  const float x = r * (horizontal ? cos_t : sin_t), y = r * (horizontal ? sin_t : cos_t);
  // x^2 + y^2 = r^2, so z needs neither x nor y: its square root runs beside the polynomials.
  return Vec3(x, y, safe_sqrt((1.0f - r) * (1.0f + r)));
}
inline float pdf_cosine_hemisphere(const Vec3& w) { return w.z() > 0.0f ? w.z() * kInvPi : 0.0f; }

// Uniform on the unit sphere: pdf = 1 / (4 pi).
Vec3 sample_uniform_sphere(const Vec2& u);
inline constexpr float kUniformSpherePdf = 1.0f / (4.0f * kPi);

// Uniform in the cone of directions within theta_max of +z: pdf = 1 / (2 pi (1 - cos_theta_max)).
// Uses 1 - cos in a cancellation-free form so cones of 1e-5 rad keep their precision.
Vec3 sample_uniform_cone(const Vec2& u, double one_minus_cos_max);
inline double pdf_uniform_cone(double one_minus_cos_max) { return 1.0 / (2.0 * M_PI * one_minus_cos_max); }

// The cos^n lobe around +z: pdf = (n + 1) / (2 pi) cos^n(alpha), computed in double for n up to 1e6.
Vec3 sample_power_cosine(const Vec2& u, double exponent);
double pdf_power_cosine(double cos_alpha, double exponent);

// Uniform on a triangle, as barycentrics (b1, b2) of the second and third vertices (Heitz 2019 is not
// needed at this scale; the square-root warp of Turk 1990 is exact).
inline Vec2 sample_uniform_triangle(const Vec2& u) {
  const float su = std::sqrt(u.x());
  return Vec2(su * (1.0f - u.y()), su * u.y());
}

// The solid angle of the spherical triangle with unit vertices a, b, c (Van Oosterom and Strackee 1983):
// tan(Omega / 2) = |a . (b x c)| / (1 + a.b + b.c + c.a), accurate for tiny and for large triangles.
double spherical_triangle_area(const Vec3d& a, const Vec3d& b, const Vec3d& c);

// A direction uniform in solid angle within the spherical triangle of unit vertices a, b, c (Arvo 1995,
// "Stratified sampling of spherical triangles"): u.x picks the sub-triangle A, B, C' of area u.x Omega
// (C' on the arc AC), u.y the point on the arc from B to C' whose distribution makes the density uniform.
// pdf = 1 / Omega. Computed in double; precise for Omega above about 1e-4 sr (callers fall back below).
Vec3d sample_spherical_triangle(const Vec3d& a, const Vec3d& b, const Vec3d& c, const Vec2& u);

// A rectangle's own frame, computed once (per light): its corner s, unit edge directions x and y, their
// lengths, and z = x cross y.
struct RectangleFrame {
  Vec3d s = Vec3d::Zero(), x = Vec3d::UnitX(), y = Vec3d::UnitY(), z = Vec3d::UnitZ();
  double len_x = 0.0, len_y = 0.0;
};
RectangleFrame rectangle_frame(const Vec3d& s, const Vec3d& ex, const Vec3d& ey);

// The rectangle as seen from o, for sampling it uniformly in solid angle (Urena, Fajardo and King 2013, "An
// Area-Preserving Parametrization for Spherical Rectangles"): in the rectangle's frame, with z turned away
// from o and lengths divided by `scale`, it spans [x0, x1] x [y0, y1] at depth -h (h > 0). Its interior
// angles g0..g3 (at the corners (x1, y0), (x1, y1), (x0, y1), (x0, y0)) are each atan2(h rho, c), rho the
// distance to the corner and c = x1 y0, -x1 y1, x0 y1, -x0 y0; the solid angle Omega = sum g - 2 pi is the
// argument of the product of the four (c + i h rho), and e^(-i (g2 + g3)) that of the last two (`cd`).
// `area` is Omega (0 when o lies in the plane or behind a degenerate one). Computed in double.
// `z_sign` is +1 when the frame's z already points away from o, -1 when it is turned.
struct SphericalRectangle {
  double scale = 1.0, x0 = 0, x1 = 0, y0 = 0, y1 = 0, h = 0, z_sign = 1.0;
  double cd_re = 1.0, cd_im = 0.0, area = 0.0;
};
SphericalRectangle spherical_rectangle(const Vec3d& o, const RectangleFrame& f);
// The direction from o, uniform in solid angle over the rectangle (pdf = 1 / Omega), and the distance to
// the rectangle along it: u.x picks the sub-rectangle [x0, x_u] of solid angle u.x Omega (its two angles at
// x_u sum to a_u = u.x Omega + 2 pi - g2 - g3), u.y the height whose projection is uniform there.
struct RectangleDirection {
  Vec3d w = Vec3d::UnitZ();
  double dist = 0.0;
};
RectangleDirection sample_spherical_rectangle(const SphericalRectangle& r, const RectangleFrame& f, const Vec2& u);

// A discrete choice's sample u rescaled to the chosen entry's interval [lo, lo + width) of [0, 1): uniform in
// [0, 1) again, so that it serves as the first value of the chosen entry's own sample (0 for an empty one).
inline float rescale_choice_sample(double u, double lo, double width) {
  return width > 0.0 ? static_cast<float>(std::min((u - lo) / width, 0.99999994)) : 0.0f;
}

// A discrete distribution over weights, sampled by inversion of its CDF.
class DiscreteDistribution {
 public:
  DiscreteDistribution() = default;
  explicit DiscreteDistribution(std::span<const double> weights);
  // Returns the index; rescales u to a fresh uniform in [0, 1) for reuse.
  std::size_t sample(float& u) const;
  // The same index, without the rescaling (for a u that is not reused).
  std::size_t sample_index(float u) const;
  float pmf(std::size_t i) const { return m_pmf[i]; }
  std::size_t size() const { return m_pmf.size(); }
  bool empty() const { return m_pmf.empty(); }

 private:
  std::vector<double> m_cdf;
  std::vector<float> m_pmf;
};

}  // namespace pathlab
