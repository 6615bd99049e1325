// The scene: plain shape, material and light descriptions (SceneDesc, what the loader produces and tests
// build directly), and the Scene built from them (Embree acceleration, and its lights: lights.h).
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "accel.h"
#include "camera.h"
#include "lights.h"
#include "material.h"
#include "sampling.h"
#include "shape.h"

namespace pathlab {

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
  const LightSet& light_set() const { return m_lights; }
  const std::vector<Light>& lights() const { return m_lights.lights(); }
  const DiscreteDistribution& light_power_selection() const { return m_lights.power_selection(); }
  float radius() const { return m_radius; }  // of a sphere around the geometry's bounds
  const Vec3& center() const { return m_center; }
  const Vec3& bounds_lower() const { return m_lower; }  // the geometry's bounding box
  const Vec3& bounds_upper() const { return m_upper; }
  // The light entry of an emitter hit, and that of the background (nullopt: none).
  std::optional<std::uint32_t> light_index(const SurfaceHit& h) const { return m_lights.index(h.shape, h.prim); }
  std::optional<std::uint32_t> background_light() const { return m_lights.background(); }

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
  bool is_emitter(const SurfaceHit& h) const { return m_lights.emits(h.shape); }

  // Luminaire sampling from a reference point with receiving normal n (LightSet::sample), and the density it
  // has for the direction from ref to the emitter point at `h` or to the background.
  std::optional<LightSample> sample_light(const Vec3& ref, const Vec2& u, LightStrategy strategy = {},
                                          const Vec3& n = Vec3::Zero()) const {
    return m_lights.sample(ref, u, strategy, n);
  }
  float light_pdf(const Vec3& ref, const SurfaceHit& h, LightStrategy strategy = {},
                  const Vec3& n = Vec3::Zero()) const {
    return m_lights.pdf(ref, h.shape, h.prim, h.p, strategy, n);
  }
  float background_pdf(LightSelection selection = LightSelection::Power) const {
    return m_lights.background_pdf(selection);
  }
  // A point and direction of emission from the lights (LightSet::sample_emission, about this scene's bounds).
  std::optional<EmittedRay> sample_emission(const Vec2& u_pos, const Vec2& u_dir) const {
    return m_lights.sample_emission(u_pos, u_dir, m_center, m_radius);
  }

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
  static constexpr std::uint32_t kNoShape = 0xffffffffu;
  SurfaceHit surface_hit(const Ray& ray, const RayHit& rh) const;
  SceneDesc m_desc;
  Accel m_accel;
  std::vector<std::uint32_t> m_geom_to_shape;
  std::vector<TriangleRecord> m_triangles;     // every shape's triangles, back to back
  std::vector<std::uint32_t> m_triangle_base;  // per shape: the index of its first triangle record
  LightSet m_lights;
  float m_radius = 1.0f;
  Vec3 m_center = Vec3::Zero();
  Vec3 m_lower = Vec3::Constant(-1.0f), m_upper = Vec3::Constant(1.0f);
};

}  // namespace pathlab
