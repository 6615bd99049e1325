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

RectangleFrame rectangle_frame(const Vec3d& s, const Vec3d& ex, const Vec3d& ey) {
  RectangleFrame f;
  f.s = s;
  f.len_x = ex.norm();
  f.len_y = ey.norm();
  f.x = ex / f.len_x;
  f.y = ey / f.len_y;
  f.z = f.x.cross(f.y);
  return f;
}

SphericalRectangle spherical_rectangle(const Vec3d& o, const RectangleFrame& f) {
  SphericalRectangle r;
  const Vec3d d = f.s - o;
  double z0 = d.dot(f.z);
  if (z0 > 0.0) {  // z points away from the rectangle's plane
    r.z_sign = -1.0;
    z0 = -z0;
  }
  if (!(z0 < 0.0)) return r;
  // In units of the largest extent, so that the products below neither overflow nor underflow.
  const double x0 = d.dot(f.x), y0 = d.dot(f.y), x1 = x0 + f.len_x, y1 = y0 + f.len_y;
  r.scale = std::max({std::abs(x0), std::abs(x1), std::abs(y0), std::abs(y1), -z0});
  const double inv = 1.0 / r.scale;
  r.x0 = x0 * inv;
  r.x1 = x1 * inv;
  r.y0 = y0 * inv;
  r.y1 = y1 * inv;
  r.h = -z0 * inv;
  const double h = r.h, h2 = h * h;
  auto rho = [&](double x, double y) { return std::sqrt(x * x + y * y + h2); };
  // (c + i h rho) of each corner; g0 + g1 and g2 + g3 as the arguments of the products ab and cd.
  const double a_re = r.x1 * r.y0, a_im = h * rho(r.x1, r.y0), b_re = -r.x1 * r.y1, b_im = h * rho(r.x1, r.y1);
  const double c_re = r.x0 * r.y1, c_im = h * rho(r.x0, r.y1), e_re = -r.x0 * r.y0, e_im = h * rho(r.x0, r.y0);
  const double ab_re = a_re * b_re - a_im * b_im, ab_im = a_re * b_im + a_im * b_re;
  r.cd_re = c_re * e_re - c_im * e_im;
  r.cd_im = c_re * e_im + c_im * e_re;
  // Omega = g0 + g1 + g2 + g3 - 2 pi in (0, 2 pi), the argument of ab cd taken in [0, 2 pi).
  double omega = fast_atan2(ab_re * r.cd_im + ab_im * r.cd_re, ab_re * r.cd_re - ab_im * r.cd_im);
  if (omega < 0.0) omega += 2.0 * M_PI;
  r.area = omega;
  return r;
}

RectangleDirection sample_spherical_rectangle(const SphericalRectangle& r, const RectangleFrame& f, const Vec2& u) {
  // Written for the latency of its square roots and divisions: those that do not depend on u (the edge
  // terms r0, r1, b0, b1 and |cd|) overlap the angle's sincos, and the direction is formed without
  // normalising the point.
  const double h = r.h, h2 = h * h;
  const double q0 = h2 + r.y0 * r.y0, q1 = h2 + r.y1 * r.y1, r0 = std::sqrt(q0), r1 = std::sqrt(q1);
  // The paper's b0 = n0.z, b1 = n2.z (the normals of the planes through o and the edges y = y0, y = y1).
  const double b0 = -r.y0 / r0, b1 = r.y1 / r1, h2_q0 = h2 / q0;
  // a_u = u.x Omega + k with k = 2 pi - (g2 + g3): e^(i k) is the conjugate of cd over its modulus
  // |cd| = (x0^2 + h^2) r0 r1.
  const double cd_inv = 1.0 / ((r.x0 * r.x0 + h2) * (r0 * r1));
  const double cos_k = r.cd_re * cd_inv, sin_k = -r.cd_im * cd_inv;
  double s_phi, c_phi;
  fast_sincos(static_cast<double>(u.x()) * r.area, s_phi, c_phi);
  const double cos_au = c_phi * cos_k - s_phi * sin_k, sin_au = s_phi * cos_k + c_phi * sin_k;
  // fu and xu = cu h / sqrt(1 - cu^2) with cu = sign(fu) / sqrt(fu^2 + b0^2), i.e. sign(fu) h /
  // sqrt(fu^2 + b0^2 - 1), where b0^2 - 1 = -h^2 / q0.
  const double fu = (cos_au * b0 - b1) / sin_au;
  const double den2 = fu * fu - h2_q0;
  double xu = den2 > 0.0 ? std::copysign(h / std::sqrt(den2), fu) : std::copysign(HUGE_VAL, fu);
  xu = xu == xu ? std::clamp(xu, r.x0, r.x1) : r.x0;
  // Along y at xu: the cosine-like height hv = y / |p| uniform between its ends h0, h1. With d = |(xu, -h)|,
  // |p| = d / sqrt(1 - hv^2), so the unit direction is (xu / |p|, hv, -h / |p|).
  const double dd2 = xu * xu + h2;
  const double d = std::sqrt(dd2), a0 = std::sqrt(dd2 + r.y0 * r.y0), a1 = std::sqrt(dd2 + r.y1 * r.y1);
  const double h0 = r.y0 / a0, h1 = r.y1 / a1, inv_d = 1.0 / d;
  const double hv = h0 + static_cast<double>(u.y()) * (h1 - h0);
  const double c = std::sqrt(std::max(0.0, 1.0 - hv * hv)), m = c * inv_d;
  RectangleDirection out;
  out.w = (xu * m) * f.x + hv * f.y - (r.z_sign * h * m) * f.z;
  out.dist = c > 0.0 ? r.scale * d / c : HUGE_VAL;
  return out;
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
