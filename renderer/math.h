// Fixed-size Eigen aliases and the few constants and helpers the renderer needs.
// Geometry is single precision (it is what Embree consumes); pixel accumulation is double (film.h).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <limits>

namespace pathlab {

using Vec2 = Eigen::Vector2f;
using Vec3 = Eigen::Vector3f;
using Vec3d = Eigen::Vector3d;
using Color = Eigen::Array3f;   // linear RGB radiance or reflectance
using Color3d = Eigen::Array3d; // accumulation

inline constexpr float kPi = 3.14159265358979323846f;
inline constexpr float kInvPi = 1.0f / kPi;
inline constexpr float kTwoPi = 2.0f * kPi;
inline constexpr float kInf = std::numeric_limits<float>::infinity();

inline float luminance(const Color& c) { return 0.2126f * c[0] + 0.7152f * c[1] + 0.0722f * c[2]; }
inline bool is_black(const Color& c) { return c[0] == 0.0f && c[1] == 0.0f && c[2] == 0.0f; }
inline bool is_finite(const Color& c) { return std::isfinite(c[0]) && std::isfinite(c[1]) && std::isfinite(c[2]); }
inline float safe_sqrt(float x) { return std::sqrt(std::max(0.0f, x)); }

// sin and cos of t in [-pi/4, pi/4], by their Taylor polynomials to t^11 and t^12 (the omitted terms are
// below 2e-9 there, under half an ulp of the result), without the range reduction of the libm call.
// Tested against std::sin and std::cos in tests/renderer/sampling_test.cpp (worst error 6.6e-8).
inline void sincos_quarter_pi(float t, float& s, float& c) {
  const float t2 = t * t;
  s = t * (1.0f + t2 * (-1.0f / 6 + t2 * (1.0f / 120 + t2 * (-1.0f / 5040 + t2 * (1.0f / 362880 + t2 * (-1.0f / 39916800))))));
  c = 1.0f + t2 * (-0.5f + t2 * (1.0f / 24 + t2 * (-1.0f / 720 + t2 * (1.0f / 40320 + t2 * (-1.0f / 3628800 + t2 * (1.0f / 479001600))))));
}

inline Vec3 reflect(const Vec3& w, const Vec3& n) { return 2.0f * w.dot(n) * n - w; }

// An orthonormal basis around a unit normal (Duff et al. 2017, "Building an orthonormal basis, revisited").
struct Frame {
  Vec3 s, t, n;
  explicit Frame(const Vec3& normal) : n(normal) {
    const float sign = std::copysign(1.0f, n.z());
    const float a = -1.0f / (sign + n.z());
    const float b = n.x() * n.y() * a;
    s = Vec3(1.0f + sign * n.x() * n.x() * a, sign * b, -sign * n.x());
    t = Vec3(b, sign + n.y() * n.y() * a, -n.y());
  }
  Vec3 to_local(const Vec3& v) const { return Vec3(v.dot(s), v.dot(t), v.dot(n)); }
  Vec3 to_world(const Vec3& v) const {
    Vec3 w = s * v.x();
    w += t * v.y();
    w += n * v.z();
    return w;
  }
};

struct Ray {
  Vec3 o;
  Vec3 d;  // unit length
  float tmax = kInf;
};

}  // namespace pathlab
