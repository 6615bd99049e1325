// Fixed-size Eigen aliases and the few constants and helpers the renderer needs.
// Geometry is single precision (it is what Embree consumes); pixel accumulation is double (film.h).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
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

// Double-precision atan2 and sincos within about an ulp of libm's, at a fraction of glibc's cost, for the
// spherical-rectangle sampler. atan: Cephes' atan (Moshier, Cephes Math Library: the argument reduced to
// [0, 0.66] by tan(pi/4) and tan(3 pi/8), then x + x z P(z) / Q(z) with z = x^2, P of degree 4 and Q of
// degree 5, and the lost bits of pi/2 and pi/4 added back). sin and cos: the argument reduced by multiples
// of pi/2 (Cody and Waite: pi/2 in a 33-bit head, so that j * head is exact, and its tail), then Cephes'
// degree-6 polynomials in z on [-pi/4, pi/4]. For |t| below 2^20 pi/2; tested against libm in
// tests/renderer/sampling_test.cpp.
inline constexpr double kHalfPiTail = 6.123233995736766e-17;  // pi/2 - double(pi/2)
inline double atan_nonnegative(double x) {
  double y = 0.0, tail = 0.0;
  if (x > 2.414213562373095) {  // tan(3 pi/8)
    y = M_PI_2;
    tail = kHalfPiTail;
    x = -1.0 / x;
  } else if (x > 0.66) {
    y = M_PI_4;
    tail = 0.5 * kHalfPiTail;
    x = (x - 1.0) / (x + 1.0);
  }
  const double z = x * x;
  const double p =
      (((-8.750608600031904122785e-1 * z - 1.615753718733365076637e1) * z - 7.500855792314704667340e1) * z -
       1.228866684490136173410e2) *
          z -
      6.485021904942025371773e1;
  const double q =
      ((((z + 2.485846490142306297962e1) * z + 1.650270098316988542046e2) * z + 4.328810604912902668951e2) * z +
       4.853903996359136964868e2) *
          z +
      1.945506571482613964425e2;
  return y + ((x * z * p / q + x) + tail);
}
inline double fast_atan2(double y, double x) {
  const double ax = std::abs(x), ay = std::abs(y);
  if (!(ax > 0.0) && !(ay > 0.0)) return 0.0;
  double t = atan_nonnegative(ay / ax);
  if (x < 0.0) t = (M_PI - t) + 2.0 * kHalfPiTail;
  return y < 0.0 ? -t : t;
}
inline void fast_sincos(double t, double& s, double& c) {
  constexpr double head = std::bit_cast<double>(0x3FF921FB54400000ull);  // pi/2 to 33 bits
  constexpr double tail = (M_PI_2 - head) + kHalfPiTail;
  const double j = std::nearbyint(t * (2.0 / M_PI));
  const double r = (t - j * head) - j * tail;
  const double z = r * r;
  const double sr =
      r + r * z *
              (((((1.58962301576546568060e-10 * z - 2.50507477628578072866e-8) * z + 2.75573136213857245213e-6) * z -
                 1.98412698295895385996e-4) *
                    z +
                8.33333333332211858878e-3) *
                   z -
               1.66666666666666307295e-1);
  const double cr =
      1.0 - 0.5 * z +
      z * z *
          (((((-1.13585365213876817300e-11 * z + 2.08757008419747316778e-9) * z - 2.75573141792967388112e-7) * z +
             2.48015872888517045348e-5) *
                z -
            1.38888888888730564116e-3) *
               z +
           4.16666666666665929218e-2);
  switch (static_cast<int>(static_cast<std::int64_t>(j) & 3)) {
    case 0:
      s = sr;
      c = cr;
      break;
    case 1:
      s = cr;
      c = -sr;
      break;
    case 2:
      s = -sr;
      c = -cr;
      break;
    default:
      s = -cr;
      c = sr;
      break;
  }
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
