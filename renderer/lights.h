// The luminaires of a scene: the light table built from its emitting shapes and its background, the
// choice of a light (uniform, by power, or by importance through a light BVH), and luminaire sampling from
// a reference point with the density of a sampled or hit direction.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <optional>
#include <vector>

#include "light_bvh.h"
#include "math.h"
#include "sampling.h"

namespace pathlab {

struct ShapeDesc;

struct LightSample {
  Vec3 wi;                  // unit direction from the reference point to the light
  float dist;               // distance to the sampled point (infinity for the background)
  Color Le;                 // emitted radiance toward the reference point
  float pdf;                // solid-angle density, light selection included
  Vec3 p, n;                // the sampled point and its normal (unused for the background)
  std::uint32_t light = 0;  // the light entry sampled
};

// How a triangle or quad light is sampled from a reference point: uniformly in its area (the density
// converted to solid angle by dist^2 / cos, unbounded near the light), or uniformly in the solid angle it
// subtends (bounded): a triangle by Arvo's construction (1995), a rectangle by Urena, Fajardo and King's
// (2013), any other parallelogram as its two spherical triangles, one chosen in proportion to its solid
// angle. Spheres always sample their cone, the background its sphere of directions. Auto chooses per
// reference point and light, from the light's estimated solid angle W = A |cos theta_l| / d^2 (A its area, d
// the distance to its centroid, theta_l the angle there between its normal and the direction to the point:
// cheap, before any map) and the probability pmf that the light was chosen with: solid angle where
//   t < W < pi pmf,
// t the strategy's threshold, and area elsewhere. Below t the light is small or far, its area density nearly
// uniform in solid angle, and the map costs more than it saves. Above pi pmf the luminaire sample's mean
// density in solid angle, pmf / W, is below 1 / pi, the peak density of a Lambertian BRDF sample: the BRDF
// ray, MIS-weighted against the luminaire sample, then carries the light's estimate where area sampling's
// density falls short (near the light, or when the light is one of many chosen alike), and the map again
// does not pay (in the furnace every wall emits and pmf = 1/12). The choice depends on the point, the light
// and its pmf alone, so the sample and pdf() make the same one.
enum class LightSampling { Area, SolidAngle, Auto };
// The names light_sampling takes, in the enum's order.
inline constexpr std::array<const char*, 3> kLightSamplingNames = {"area", "solid_angle", "auto"};
inline const char* to_string(LightSampling s) { return kLightSamplingNames[static_cast<std::size_t>(s)]; }

// How a luminaire sample chooses its light: with equal probability among the lights that emit (uniform), in
// proportion to power (power), or by importance from the reference point through a light BVH (bvh,
// light_bvh.h; the background, which has no position, is chosen with its share of the power, as by power,
// and the bounded lights through the tree otherwise). Every choice reuses its sample (see sample()).
enum class LightSelection { Uniform, Power, Bvh };
// The names light_selection takes, in the enum's order.
inline constexpr std::array<const char*, 3> kLightSelectionNames = {"uniform", "power", "bvh"};
inline const char* to_string(LightSelection s) { return kLightSelectionNames[static_cast<std::size_t>(s)]; }

// A luminaire sampling strategy: how the light is chosen and how it is then sampled.
struct LightStrategy {
  LightSampling sampling = LightSampling::Area;
  LightSelection selection = LightSelection::Power;
  // Auto's threshold t in steradians (the parameter solid_angle_threshold; its default from the pilot
  // results/lights-auto-band-pilot).
  float auto_threshold = kDefaultAutoThreshold;
  static constexpr float kDefaultAutoThreshold = 1.0f;
  LightStrategy(LightSampling s = LightSampling::Area, LightSelection c = LightSelection::Power)  // NOLINT: implicit
      : sampling(s), selection(c) {}
};

// A light source: one emitting triangle (its vertex a, edges e1, e2 and unit normal copied here, so a
// sample touches one record), one emitting parallelogram (corner a, edges e1 to its second corner and e2
// to its fourth; `rectangle` when they are orthogonal), one emitting sphere (centre a, radius), or the
// background.
struct Light {
  enum class Kind { Triangle, Quad, Sphere, Background };
  Kind kind;
  std::uint32_t shape = 0, prim = 0;
  float area = 0.0f, inv_area = 0.0f;  // inv_area: triangles and quads (0 for a zero-area one, never chosen)
  Vec3 a = Vec3::Zero(), e1 = Vec3::Zero(), e2 = Vec3::Zero(), n = Vec3::Zero();
  Vec3 centroid = Vec3::Zero();  // a triangle's or parallelogram's (auto's estimate of its solid angle)
  float reach = 0.0f;            // its vertices' largest distance from the centroid, rounded up
  Color Le = Color::Zero();
  float radius = 0.0f;  // a sphere's
  bool rectangle = false;
  RectangleFrame frame = {};  // a rectangle's frame, for sampling it in solid angle
};

// A point and direction of emission drawn from the lights, for a path that starts on them (bdpt's light
// subpaths; LightSet::sample_emission): the light, the probability of choosing it (by power) and
//   - on a triangle, quad or sphere, a point p uniform in area with its normal n (prim: which of a quad's two
//     triangles), pdf its density in area (pmf / area), and a direction w cosine-distributed about n;
//   - for the background, a direction -w toward the scene, w uniform on the sphere (pdf: its density,
//     pmf / 4 pi), from a point p uniform on the disk of the scene's radius R about centre + R w, facing it.
struct EmittedRay {
  std::uint32_t light = 0;
  float pmf = 0.0f, pdf = 0.0f;
  Vec3 p = Vec3::Zero(), n = Vec3::Zero(), w = Vec3::Zero();
  std::uint32_t prim = 0;
};

class LightSet {
 public:
  LightSet() = default;
  // One light per emitting sphere or parallelogram quad, one per triangle of any other emitting shape,
  // and the background's when it emits; `scene_radius` bounds the geometry (the background's power).
  // With no power at all, there are no lights.
  LightSet(const std::vector<ShapeDesc>& shapes, const Color& background, float scene_radius);

  bool empty() const { return m_lights.empty(); }
  const std::vector<Light>& lights() const { return m_lights; }
  // The choice in proportion to power, which is also that of the light subpaths of bdpt (no reference point).
  const DiscreteDistribution& power_selection() const { return m_selection; }
  const LightBvh& bvh() const { return m_bvh; }
  // The bounds the tree was built over (power, box, cone), and the light entry of each.
  const std::vector<LightBounds>& bvh_bounds() const { return m_bvh_bounds; }
  const std::vector<std::uint32_t>& bvh_ids() const { return m_bvh_ids; }
  bool emits(std::uint32_t shape) const { return m_first_light[shape] != kNoLight; }
  // The light entry of primitive `prim` of an emitting shape (nullopt: the shape does not emit).
  std::optional<std::uint32_t> index(std::uint32_t shape, std::uint32_t prim) const {
    const std::uint32_t first = m_first_light[shape];
    if (first == kNoLight) return std::nullopt;
    return m_light_per_prim[shape] ? first + prim : first;
  }
  std::optional<std::uint32_t> background() const {
    return m_background == kNoLight ? std::nullopt : std::optional<std::uint32_t>(m_background);
  }

  // A luminaire sample from a reference point with receiving normal n (the shading normal on wo's side; 0
  // for none: only bvh uses it); nullopt when the sampled point cannot emit toward ref (its back side, or
  // ref inside a sphere light) or, for bvh, no light reaches ref. The choice reuses its sample: u.x picks
  // the light and, rescaled to its interval, is the first value of the light's own 2D sample, so a
  // stratified u stays stratified within each light.
  std::optional<LightSample> sample(const Vec3& ref, const Vec2& u, LightStrategy strategy,
                                    const Vec3& n = Vec3::Zero()) const;
  // The density sample() has, with the same strategy and normal, for the direction from ref to point p of
  // primitive `prim` of emitting shape `shape`.
  float pdf(const Vec3& ref, std::uint32_t shape, std::uint32_t prim, const Vec3& p, LightStrategy strategy,
            const Vec3& n = Vec3::Zero()) const;
  // An emitted ray (EmittedRay) from u_pos and u_dir: u_pos.x chooses the light by power and, rescaled to its
  // interval, is the first value of the point's 2D sample; `center` and `radius` bound the scene (the
  // background's disk). nullopt without lights, for a light of zero area, or for a direction that does not
  // leave the surface.
  std::optional<EmittedRay> sample_emission(Vec2 u_pos, const Vec2& u_dir, const Vec3& center, float radius) const;
  // The density sample() has for a background direction (0 without a background light).
  float background_pdf(LightSelection selection = LightSelection::Power) const;
  // The light a strategy chooses from ref (normal n) with u, and its probability (the first step of
  // sample()); u is rescaled to the chosen light's interval, a fresh uniform for reuse. nullopt: no light
  // reaches ref (bvh only).
  struct Chosen {
    std::uint32_t light;
    float pmf;
  };
  std::optional<Chosen> select(LightSelection selection, const Vec3& ref, const Vec3& n, float& u) const;
  // The probability that the strategy chooses light `light` from ref (normal n): select()'s, exactly.
  float selection_pmf(std::uint32_t light, LightSelection selection, const Vec3& ref,
                      const Vec3& n = Vec3::Zero()) const;

  // Solid-angle sampling falls back to area sampling for a triangle that subtends less than this (where
  // Arvo's construction loses precision) or more (nearly a hemisphere), as pbrt-v4 does with the same
  // bounds; the density is then exactly the area strategy's, for sampled and hit directions alike.
  static constexpr double kMinSphericalArea = 3e-4, kMaxSphericalArea = 6.22;
  // Whether a triangle or quad light surely subtends less than kMinSphericalArea from ref, by a bound without
  // the map (the fallback then needs no spherical area).
  static bool surely_too_small(const Light& light, const Vec3& ref);
  static bool solid_angle_usable(double omega) {
    return omega >= kMinSphericalArea && omega <= kMaxSphericalArea && std::isfinite(omega);
  }

 private:
  static constexpr std::uint32_t kNoLight = 0xffffffffu;
  // Whether ref lies on the emitting (front) side of a triangle or quad light's plane.
  static bool faces(const Light& light, const Vec3d& ref) {
    return light.n.cast<double>().dot(ref - light.a.cast<double>()) > 0.0;
  }
  // The solid-angle density of triangle light `light` (chosen with probability pmf) at offset d from the
  // reference point; pdf = 0 when the light is not seen from its front.
  struct TriangleDensity {
    float pdf = 0.0f, dist = 0.0f, nd = 0.0f, m = 0.0f;  // nd = dist cos_theta_light, m = 1 / (dist nd)
  };
  static TriangleDensity triangle_density(const Light& light, float pmf, const Vec3& d);
  // The cone of directions a sphere light subtends (one_minus_cos_max = 0 from inside it) and its density.
  struct SphereCone {
    double d2 = 0.0, r2 = 0.0, one_minus_cos_max = 0.0;  // squared distance to the centre, squared radius
    float pdf(float pmf) const;                          // uniform in the cone, light selection included
  };
  static SphereCone sphere_cone(const Light& sphere, const Vec3d& dc);
  // The triangle as seen from ref: its unit vertex directions and solid angle.
  struct SphericalTriangle {
    Vec3d a, b, c;
    double area = 0.0;
  };
  static SphericalTriangle spherical_triangle(const Light& light, const Vec3& ref);
  // The same for a parallelogram light that is not a rectangle (a rectangle is a SphericalRectangle of its
  // frame): the two spherical triangles a, a+e1, a+e1+e2 and a, a+e1+e2, a+e2 (first_share: the first's part).
  struct SphericalQuad {
    SphericalTriangle t0, t1;
    double area = 0.0, first_share = 0.0;
  };
  static SphericalQuad spherical_quad(const Light& light, const Vec3& ref);
  // A direction w uniform in solid angle omega (pdf = pmf / omega) and the point where it meets the
  // light's plane.
  static std::optional<LightSample> plane_sample(const Light& light, std::uint32_t id, float pmf, const Vec3& ref,
                                                 const Vec3d& w, double omega);
  // The solid-angle strategy for a triangle or quad light seen from its front; `usable` false when the
  // light subtends too little or too much (the area strategy then samples it).
  struct SolidAngleSample {
    bool usable = false;
    std::optional<LightSample> sample;
  };
  static SolidAngleSample sample_solid_angle(const Light& light, std::uint32_t id, float pmf, const Vec3& ref,
                                             const Vec2& u);
  static std::optional<LightSample> sample_area(const Light& light, std::uint32_t id, float pmf, const Vec3& ref,
                                                const Vec2& u);
  static std::optional<LightSample> sample_sphere(const Light& light, std::uint32_t id, float pmf, const Vec3& ref,
                                                  const Vec2& u);

  void build_bvh(const std::vector<double>& power);
  // The probability bvh selection gives the background: its share of the power (0 without one).
  double background_share() const { return m_background == kNoLight ? 0.0 : m_selection.pmf(m_background); }

  std::vector<Light> m_lights;
  DiscreteDistribution m_selection, m_uniform;
  LightBvh m_bvh;
  std::vector<LightBounds> m_bvh_bounds;
  std::vector<std::uint32_t> m_bvh_ids;
  std::vector<std::uint32_t> m_first_light;    // per shape: its first light entry, or kNoLight
  std::vector<std::uint8_t> m_light_per_prim;  // per shape: one light per triangle (else one for the shape)
  std::uint32_t m_background = kNoLight;
  Color m_background_Le = Color::Zero();
};

}  // namespace pathlab
