#include "sampling.h"

#include <stdexcept>

namespace pathlab {

Vec3 sample_uniform_sphere(const Vec2& u) {
  const float z = 1.0f - 2.0f * u.x();
  const float r = safe_sqrt(1.0f - z * z);
  const float phi = kTwoPi * u.y();
  return Vec3(r * std::cos(phi), r * std::sin(phi), z);
}

Vec3 sample_uniform_cone(const Vec2& u, double one_minus_cos_max) {
  // 1 - cos(theta) is uniform in [0, 1 - cos_max]; sin^2 = (1 - cos)(1 + cos) avoids cancellation.
  const double omc = static_cast<double>(u.x()) * one_minus_cos_max;
  const double cos_t = 1.0 - omc;
  const double sin_t = std::sqrt(std::max(0.0, omc * (2.0 - omc)));
  const double phi = 2.0 * M_PI * u.y();
  return Vec3(static_cast<float>(sin_t * std::cos(phi)), static_cast<float>(sin_t * std::sin(phi)),
              static_cast<float>(cos_t));
}

double spherical_triangle_area(const Vec3d& a, const Vec3d& b, const Vec3d& c) {
  const double num = std::abs(a.dot(b.cross(c)));
  const double den = 1.0 + a.dot(b) + b.dot(c) + c.dot(a);
  return std::abs(2.0 * std::atan2(num, den));
}

Vec3d sample_spherical_triangle(const Vec3d& a, const Vec3d& b, const Vec3d& c, const Vec2& u) {
  // Interior angles from the normals of the great circles through each pair of vertices.
  const Vec3d n_ab = a.cross(b).normalized(), n_bc = b.cross(c).normalized(), n_ca = c.cross(a).normalized();
  const double alpha = std::acos(std::clamp(-n_ab.dot(n_ca), -1.0, 1.0));
  const double beta = std::acos(std::clamp(-n_bc.dot(n_ab), -1.0, 1.0));
  const double gamma = std::acos(std::clamp(-n_ca.dot(n_bc), -1.0, 1.0));
  const double area = alpha + beta + gamma - M_PI;
  // The sub-triangle of area u.x Omega: its third vertex c_hat on the arc from a to c.
  const double a_hat = static_cast<double>(u.x()) * area;
  const double s = std::sin(a_hat - alpha), t = std::cos(a_hat - alpha);
  const double uu = t - std::cos(alpha);
  const double vv = s + std::sin(alpha) * a.dot(b);  // cos of the arc c between a and b
  const double den = (vv * s + uu * t) * std::sin(alpha);
  const double q = std::clamp(den != 0.0 ? ((vv * t - uu * s) * std::cos(alpha) - vv) / den : 1.0, -1.0, 1.0);
  const Vec3d c_perp = c - c.dot(a) * a;
  const double c_perp_len = c_perp.norm();
  const Vec3d c_hat =
      c_perp_len > 0.0 ? Vec3d(q * a + std::sqrt(std::max(0.0, 1.0 - q * q)) * (c_perp / c_perp_len)) : a;
  // Along the arc from b to c_hat: cos of the angle to b uniform in [cos(b, c_hat), 1].
  const double z = 1.0 - static_cast<double>(u.y()) * (1.0 - c_hat.dot(b));
  const Vec3d h_perp = c_hat - c_hat.dot(b) * b;
  const double h_perp_len = h_perp.norm();
  if (!(h_perp_len > 0.0)) return b;
  return (z * b + std::sqrt(std::max(0.0, 1.0 - z * z)) * (h_perp / h_perp_len)).normalized();
}

SphericalRectangle spherical_rectangle(const Vec3d& o, const Vec3d& s, const Vec3d& ex, const Vec3d& ey) {
  SphericalRectangle r;
  r.o = o;
  const double exl = ex.norm(), eyl = ey.norm();
  r.x = ex / exl;
  r.y = ey / eyl;
  r.z = r.x.cross(r.y);
  const Vec3d d = s - o;
  r.z0 = d.dot(r.z);
  if (r.z0 > 0.0) {  // z points away from the rectangle's plane
    r.z = -r.z;
    r.z0 = -r.z0;
  }
  if (!(r.z0 < 0.0)) return r;
  r.x0 = d.dot(r.x);
  r.y0 = d.dot(r.y);
  r.x1 = r.x0 + exl;
  r.y1 = r.y0 + eyl;
  // The normals of the planes through o and each edge, and the interior angles between them.
  const Vec3d v00(r.x0, r.y0, r.z0), v01(r.x0, r.y1, r.z0), v10(r.x1, r.y0, r.z0), v11(r.x1, r.y1, r.z0);
  const Vec3d n0 = v00.cross(v10).normalized(), n1 = v10.cross(v11).normalized();
  const Vec3d n2 = v11.cross(v01).normalized(), n3 = v01.cross(v00).normalized();
  const double g0 = std::acos(std::clamp(-n0.dot(n1), -1.0, 1.0)), g1 = std::acos(std::clamp(-n1.dot(n2), -1.0, 1.0));
  const double g2 = std::acos(std::clamp(-n2.dot(n3), -1.0, 1.0)), g3 = std::acos(std::clamp(-n3.dot(n0), -1.0, 1.0));
  r.b0 = n0.z();
  r.b1 = n2.z();
  r.k = 2.0 * M_PI - g2 - g3;
  r.area = std::max(0.0, g0 + g1 - r.k);
  return r;
}

Vec3d sample_spherical_rectangle(const SphericalRectangle& r, const Vec2& u) {
  // The sub-rectangle [x0, xu] of solid angle u.x Omega (the paper's au, fu, cu, xu).
  const double au = static_cast<double>(u.x()) * r.area + r.k;
  const double fu = (std::cos(au) * r.b0 - r.b1) / std::sin(au);
  double cu = 1.0 / std::sqrt(fu * fu + r.b0 * r.b0) * (fu > 0.0 ? 1.0 : -1.0);
  cu = std::clamp(cu, -1.0, 1.0);
  double xu = -(cu * r.z0) / std::sqrt(std::max(1e-300, 1.0 - cu * cu));
  xu = std::clamp(xu, r.x0, r.x1);
  // Along y at xu: the cosine-like height h uniform between its ends.
  const double dd = std::sqrt(xu * xu + r.z0 * r.z0);
  const double h0 = r.y0 / std::sqrt(dd * dd + r.y0 * r.y0), h1 = r.y1 / std::sqrt(dd * dd + r.y1 * r.y1);
  const double hv = h0 + static_cast<double>(u.y()) * (h1 - h0), hv2 = hv * hv;
  const double yv = hv2 < 1.0 - 1e-12 ? (hv * dd) / std::sqrt(1.0 - hv2) : r.y1;
  return r.o + xu * r.x + std::clamp(yv, r.y0, r.y1) * r.y + r.z0 * r.z;
}

Vec3 sample_power_cosine(const Vec2& u, double exponent) {
  // Inversion of the CDF of cos^n: cos(alpha) = xi^(1/(n+1)); 1 - cos via expm1 keeps sharp lobes exact.
  const double xi = std::max(static_cast<double>(u.x()), 1e-300);
  const double omc = -std::expm1(std::log(xi) / (exponent + 1.0));
  const double cos_a = 1.0 - omc;
  const double sin_a = std::sqrt(std::max(0.0, omc * (2.0 - omc)));
  const double phi = 2.0 * M_PI * u.y();
  return Vec3(static_cast<float>(sin_a * std::cos(phi)), static_cast<float>(sin_a * std::sin(phi)),
              static_cast<float>(cos_a));
}

double pdf_power_cosine(double cos_alpha, double exponent) {
  if (cos_alpha <= 0.0) return 0.0;
  return (exponent + 1.0) / (2.0 * M_PI) * std::pow(std::min(cos_alpha, 1.0), exponent);
}

DiscreteDistribution::DiscreteDistribution(std::span<const double> weights) {
  double total = 0.0;
  for (double w : weights) {
    if (!(w >= 0.0) || !std::isfinite(w))
      throw std::invalid_argument("discrete distribution: weight must be finite and >= 0");
    total += w;
  }
  if (weights.empty() || !(total > 0.0)) throw std::invalid_argument("discrete distribution: weights sum to zero");
  m_cdf.reserve(weights.size());
  m_pmf.reserve(weights.size());
  double acc = 0.0;
  for (double w : weights) {
    acc += w;
    m_cdf.push_back(acc / total);
    m_pmf.push_back(static_cast<float>(w / total));
  }
  m_cdf.back() = 1.0;
}

std::size_t DiscreteDistribution::sample_index(float u) const {
  const double uu = u;
  // The first entry whose CDF exceeds u (upper_bound): for the few lights of a typical scene, the count
  // of CDF values at or below u, without branches (a scan's exit branch is a coin toss for two equal
  // lights, mispredicted half the time); a binary search beyond.
  std::size_t i = 0;
  if (m_cdf.size() <= 16) {
    for (std::size_t k = 0; k + 1 < m_cdf.size(); ++k) i += static_cast<std::size_t>(!(uu < m_cdf[k]));
  } else {
    const auto it = std::upper_bound(m_cdf.begin(), m_cdf.end(), uu);
    i = std::min<std::size_t>(static_cast<std::size_t>(it - m_cdf.begin()), m_cdf.size() - 1);
  }
  // Skip zero-weight entries that upper_bound can land on only through rounding.
  while (m_pmf[i] == 0.0f && i + 1 < m_pmf.size()) ++i;
  return i;
}

std::size_t DiscreteDistribution::sample(float& u) const {
  const std::size_t i = sample_index(u);
  const double lo = i == 0 ? 0.0 : m_cdf[i - 1];
  u = rescale_choice_sample(u, lo, m_cdf[i] - lo);
  return i;
}

}  // namespace pathlab
