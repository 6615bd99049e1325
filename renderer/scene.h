// The scene: plain shape, material and light descriptions (SceneDesc, what the loader produces and tests
// build directly), and the Scene built from them (Embree acceleration, light table, light selection).
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "accel.h"
#include "camera.h"
#include "material.h"
#include "sampling.h"

namespace pathlab {

struct ShapeDesc {
  enum class Kind { Triangles, Sphere };
  Kind kind = Kind::Triangles;
  std::string name;
  std::uint32_t material = 0;
  Color emission = Color::Zero();  // uniform, one-sided (the side the geometric normal points to)
  std::vector<Vec3> positions;     // triangles: counter-clockwise seen from the front
  std::vector<std::uint32_t> indices;
  // A "quad": positions p0 p1 p2 p3 in order, as the triangles p0 p1 p2 and p0 p2 p3. An emitting quad that
  // is a parallelogram is one luminaire, sampled as one shape.
  bool quad = false;
  Vec3 center = Vec3::Zero();  // sphere; its normal points outwards
  float radius = 0.0f;
};

// The pixels actually rendered: [x0, x1) x [y0, y1) of the width x height image (a crop window).
struct PixelBounds {
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  int width() const { return x1 - x0; }
  int height() const { return y1 - y0; }
};

struct SceneDesc {
  Camera camera;
  int width = 256, height = 256;
  // Crop window as fractions of the image (pbrt's cropwindow): x from crop[0] to crop[1], y (downwards)
  // from crop[2] to crop[3]. The camera still frames the whole image.
  std::array<float, 4> crop = {0.0f, 1.0f, 0.0f, 1.0f};
  std::vector<Material> materials;
  std::vector<ShapeDesc> shapes;
  Color background = Color::Zero();
  std::optional<Color> analytic_radiance;  // the exact pixel value everywhere, where the scene has one
  std::string purpose;
};

struct SurfaceHit {
  Vec3 p;
  Vec3 ng;  // unit geometric normal, as modelled (not flipped toward the ray)
  float t;
  std::uint32_t shape;
  std::uint32_t prim;
};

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
// angle. Spheres always sample their cone, the background its sphere of directions.
enum class LightSampling { Area, SolidAngle };

// A light source: one emitting triangle (its vertex a, edges e1, e2 and unit normal copied here, so a
// sample touches one record), one emitting parallelogram (corner a, edges e1 to its second corner and e2
// to its fourth; `rectangle` when they are orthogonal), one emitting sphere, or the background.
struct Light {
  enum class Kind { Triangle, Quad, Sphere, Background };
  Kind kind;
  std::uint32_t shape = 0, prim = 0;
  float area = 0.0f, inv_area = 0.0f;  // inv_area: triangles and quads (0 for a zero-area one, never chosen)
  Vec3 a = Vec3::Zero(), e1 = Vec3::Zero(), e2 = Vec3::Zero(), n = Vec3::Zero();
  Color Le = Color::Zero();
  bool rectangle = false;
  RectangleFrame frame = {};  // a rectangle's frame, for sampling it in solid angle
};

// What shading a triangle hit needs, gathered in one record: the vertices (for the barycentric hit
// point) and the unit geometric normal of the counter-clockwise winding (valid unless degenerate).
struct TriangleRecord {
  Vec3 a, b, c, n;
  bool has_normal;
};

class Scene {
 public:
  explicit Scene(SceneDesc desc);

  const SceneDesc& desc() const { return m_desc; }
  const Camera& camera() const { return m_desc.camera; }
  PixelBounds pixel_bounds() const;
  const Material& material(const SurfaceHit& h) const { return m_desc.materials[m_desc.shapes[h.shape].material]; }
  const Color& background() const { return m_desc.background; }
  bool has_lights() const { return !m_lights.empty(); }
  const std::vector<Light>& lights() const { return m_lights; }
  const DiscreteDistribution& light_selection() const { return m_light_selection; }
  float radius() const { return m_radius; }  // of a sphere around the geometry's bounds
  const Vec3& center() const { return m_center; }
  // The light entry of an emitter hit, and that of the background (nullopt: none).
  std::optional<std::uint32_t> light_index(const SurfaceHit& h) const {
    const std::uint32_t first = m_first_light[h.shape];
    if (first == kNoLight) return std::nullopt;
    return m_light_per_prim[h.shape] ? first + h.prim : first;
  }
  std::optional<std::uint32_t> background_light() const {
    return m_background_light == kNoLight ? std::nullopt : std::optional<std::uint32_t>(m_background_light);
  }

  std::optional<SurfaceHit> intersect(const Ray& ray, bool coherent = false) const;
  // Up to Accel::kPacketSize coherent rays (camera rays of one pixel) in one Embree packet; the same
  // hits as intersect(rays[i], true).
  void intersect_packet(const Ray* rays, int n, std::optional<SurfaceHit>* hits) const;
  // A segment between two points, for every ray that must stop short of a known point: shadow rays to
  // luminaire samples, and connections between subpath vertices. Both ends are offset, each along its
  // own unit normal (zero for a point on no surface, such as a pinhole) by offset_scale, to the side the
  // other end lies on; the direction and length then come from the offset ends, and tmax stops a
  // relative kShadowEpsilon short of the far one. The offset ends lie strictly on the facing sides of
  // both tangent planes, so the segment crosses neither: neither end's own surface (a plane, or a convex
  // sphere seen from outside) can occlude it, at any angle. Rounding in forming the ends is a few ulps of
  // the coordinates, far below the 2^-15 relative offset.
  Ray spawn_ray_to(const Vec3& p0, const Vec3& n0, const Vec3& p1, const Vec3& n1) const {
    const Vec3 o = offset_toward(p0, n0, p1), e = offset_toward(p1, n1, p0);
    const Vec3 d = e - o;
    const float len = d.norm();
    if (!(len > 0.0f)) return Ray{o, Vec3::UnitZ(), 0.0f};
    return Ray{o, d / len, len * (1.0f - kShadowEpsilon)};
  }
  // The shadow ray from a surface point to a light sample (spawn_ray_to); toward the background, an
  // infinite ray along the sample's direction.
  Ray shadow_ray(const SurfaceHit& from, const LightSample& ls) const {
    if (std::isinf(ls.dist)) return spawn_ray(from, ls.wi);
    return spawn_ray_to(from.p, from.ng, ls.p, ls.n);
  }
  // True when anything lies on the ray's segment (0, tmax).
  bool occluded(const Ray& ray) const { return ray.tmax > 0.0f && m_accel.occluded(ray.o, ray.d, ray.tmax); }
  const Accel& accel() const { return m_accel; }
  // A ray leaving a surface point, its origin offset to the side of ng that d points to.
  Ray spawn_ray(const SurfaceHit& from, const Vec3& d) const {
    const float eps = offset_scale(from.p);
    return Ray{from.p + (d.dot(from.ng) >= 0.0f ? eps : -eps) * from.ng, d, kInf};
  }

  // Emitted radiance leaving a hit point toward direction wo (pointing away from the surface).
  Color emitted(const SurfaceHit& h, const Vec3& wo) const {
    return h.ng.dot(wo) > 0.0f ? m_desc.shapes[h.shape].emission : Color::Zero();
  }
  bool is_emitter(const SurfaceHit& h) const { return m_first_light[h.shape] != kNoLight; }

  // Luminaire sampling from a reference point, light chosen in proportion to power; nullopt when the
  // sampled point cannot emit toward ref (its back side, or ref inside a sphere light). The choice reuses
  // its sample: u.x picks the light from the power CDF and, rescaled to its interval, is the first value
  // of the light's own 2D sample, so a stratified u stays stratified within each light.
  std::optional<LightSample> sample_light(const Vec3& ref, const Vec2& u,
                                          LightSampling strategy = LightSampling::Area) const;
  // The density sample_light has, with the same strategy, for the direction from ref to the emitter point
  // at `h`.
  float light_pdf(const Vec3& ref, const SurfaceHit& h, LightSampling strategy = LightSampling::Area) const;
  // Solid-angle sampling falls back to area sampling for a triangle that subtends less than this (where
  // Arvo's construction loses precision) or more (nearly a hemisphere), as pbrt-v4 does with the same
  // bounds; the density is then exactly the area strategy's, for sampled and hit directions alike.
  static constexpr double kMinSphericalArea = 3e-4, kMaxSphericalArea = 6.22;
  static bool solid_angle_usable(double omega) {
    return omega >= kMinSphericalArea && omega <= kMaxSphericalArea && std::isfinite(omega);
  }
  // The density sample_light has for a background direction (0 without a background light).
  float background_pdf() const;

  // The origin offset used against self-intersection at p: a few thousand ulps of the coordinate,
  // with a floor scaled to the scene so points near the origin are safe too.
  float offset_scale(const Vec3& p) const { return 0x1p-15f * std::max(p.cwiseAbs().maxCoeff(), 1e-3f * m_radius); }
  // The relative shortening of a segment's tmax (spawn_ray_to), as pbrt-v4's ShadowEpsilon.
  static constexpr float kShadowEpsilon = 1e-4f;
  // p moved by offset_scale along +-n, to the side `toward` lies on (p itself when n is zero).
  Vec3 offset_toward(const Vec3& p, const Vec3& n, const Vec3& toward) const {
    const float eps = offset_scale(p);
    return p + ((toward - p).dot(n) >= 0.0f ? eps : -eps) * n;
  }

 private:
  static constexpr std::uint32_t kNoLight = 0xffffffffu;
  SurfaceHit surface_hit(const Ray& ray, const RayHit& rh) const;
  // The solid-angle density of triangle light `light` (chosen with probability pmf) at offset d from the
  // reference point; pdf = 0 when the light is not seen from its front.
  struct TriangleDensity {
    float pdf = 0.0f, dist = 0.0f, nd = 0.0f, m = 0.0f;  // nd = dist cos_theta_light, m = 1 / (dist nd)
  };
  static TriangleDensity triangle_density(const Light& light, float pmf, const Vec3& d);
  // The cone of directions a sphere subtends (one_minus_cos_max = 0 from inside it) and its density.
  struct SphereCone {
    double d2 = 0.0, r2 = 0.0, one_minus_cos_max = 0.0;  // squared distance to the centre, squared radius
    float pdf(float pmf) const;                          // uniform in the cone, light selection included
  };
  static SphereCone sphere_cone(const ShapeDesc& s, const Vec3d& dc);
  // The triangle as seen from ref: its unit vertex directions and solid angle; `usable` when ref sees its
  // front and the solid angle is within [kMinSphericalArea, kMaxSphericalArea].
  struct SphericalTriangle {
    Vec3d a, b, c;
    double area = 0.0;
    bool front = false, usable = false;
  };
  static SphericalTriangle spherical_triangle(const Light& light, const Vec3& ref);
  // The same for a parallelogram light that is not a rectangle (a rectangle is a SphericalRectangle of its
  // frame): the two spherical triangles a, a+e1, a+e1+e2 and a, a+e1+e2, a+e2 (first_share: the first's part).
  struct SphericalQuad {
    SphericalTriangle t0, t1;
    double area = 0.0, first_share = 0.0;
    bool front = false, usable = false;
  };
  static SphericalQuad spherical_quad(const Light& light, const Vec3& ref);
  SceneDesc m_desc;
  Accel m_accel;
  std::vector<std::uint32_t> m_geom_to_shape;
  std::vector<TriangleRecord> m_triangles;     // every shape's triangles, back to back
  std::vector<std::uint32_t> m_triangle_base;  // per shape: the index of its first triangle record
  std::vector<std::uint32_t> m_first_light;    // per shape: its first light entry, or kNoLight
  std::vector<std::uint8_t> m_light_per_prim;  // per shape: one light per triangle (else one for the shape)
  std::vector<Light> m_lights;
  DiscreteDistribution m_light_selection;
  std::uint32_t m_background_light = kNoLight;
  float m_radius = 1.0f;
  Vec3 m_center = Vec3::Zero();
};

}  // namespace pathlab
