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
using Color = Eigen::Array3f;    // linear RGB radiance or reflectance
using Color3d = Eigen::Array3d;  // accumulation

inline constexpr float kPi = 3.14159265358979323846f;
inline constexpr float kInvPi = 1.0f / kPi;
inline constexpr float kTwoPi = 2.0f * kPi;
inline constexpr float kInf = std::numeric_limits<float>::infinity();

inline float luminance(const Color& c) { return 0.2126f * c[0] + 0.7152f * c[1] + 0.0722f * c[2]; }
inline bool is_black(const Color& c) { return c[0] == 0.0f && c[1] == 0.0f && c[2] == 0.0f; }
inline bool is_finite(const Color& c) { return std::isfinite(c[0]) && std::isfinite(c[1]) && std::isfinite(c[2]); }
inline float safe_sqrt(float x) { return std::sqrt(std::max(0.0f, x)); }
// v / |v| with one division (Eigen's normalized() divides each coordinate); within an ulp of it.
// For a nonzero finite v only: the caller knows the length is positive.
inline Vec3 unit(const Vec3& v) { return v * (1.0f / std::sqrt(v.squaredNorm())); }

// sin and cos of t in [-pi/4, pi/4] by the minimax polynomials of Cephes' sinf and cosf (S. L. Moshier,
// Cephes Math Library, 1984-2000: degree 7 and 8 on this interval), without the libm call's range
// reduction. Tested against double-precision libm in tests/renderer/sampling_test.cpp.
inline void sincos_quarter_pi(float t, float& s, float& c) {
  const float z = t * t;
  s = t + t * z * ((-1.9515295891e-4f * z + 8.3321608736e-3f) * z - 1.6666654611e-1f);
  c = 1.0f - 0.5f * z + z * z * ((2.443315711809948e-5f * z - 1.388731625493765e-3f) * z + 4.166664568298827e-2f);
}

inline Vec3 reflect(const Vec3& w, const Vec3& n) { return 2.0f * w.dot(n) * n - w; }

// The normal n turned to the side of w: the shading normal of a two-sided surface seen from w.
inline Vec3 face_toward(const Vec3& n, const Vec3& w) { return n.dot(w) >= 0.0f ? n : Vec3(-n); }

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
