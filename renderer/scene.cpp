#include "scene.h"

#include <stdexcept>

namespace pathlab {

Scene::Scene(SceneDesc desc) : m_desc(std::move(desc)) {
  // Bounds of the geometry set the scale of self-intersection offsets and of the background's power.
  Eigen::AlignedBox3f box;
  for (const auto& s : m_desc.shapes) {
    if (s.material >= m_desc.materials.size()) throw std::invalid_argument("scene: material index out of range");
    if (s.kind == ShapeDesc::Kind::Sphere) {
      box.extend(s.center - Vec3::Constant(s.radius));
      box.extend(s.center + Vec3::Constant(s.radius));
    } else {
      for (const auto& p : s.positions) box.extend(p);
    }
  }
  if (!box.isEmpty()) {
    m_center = box.center();
    m_lower = box.min();
    m_upper = box.max();
    m_radius = std::max(0.5f * box.diagonal().norm(), 1e-6f);
  }

  for (std::uint32_t si = 0; si < m_desc.shapes.size(); ++si) {
    const ShapeDesc& s = m_desc.shapes[si];
    m_triangle_base.push_back(static_cast<std::uint32_t>(m_triangles.size()));
    if (s.kind == ShapeDesc::Kind::Triangles) {
      for (std::uint32_t prim = 0; prim < s.indices.size() / 3; ++prim) {
        TriangleRecord t{triangle_vertex(s, prim, 0), triangle_vertex(s, prim, 1), triangle_vertex(s, prim, 2),
                         Vec3::Zero(), false};
        const Vec3 n = (t.b - t.a).cross(t.c - t.a);
        const float len = n.norm();
        if (len > 0.0f) {
          t.n = n / len;
          t.has_normal = true;
        }
        m_triangles.push_back(t);
      }
    }
    const std::uint32_t geom = s.kind == ShapeDesc::Kind::Sphere ? m_accel.add_sphere(s.center, s.radius)
                                                                 : m_accel.add_triangles(s.positions, s.indices);
    if (m_geom_to_shape.size() <= geom) m_geom_to_shape.resize(geom + 1, kNoShape);
    m_geom_to_shape[geom] = si;
  }
  m_lights = LightSet(m_desc.shapes, m_desc.background, m_radius);
  m_accel.commit();
}

PixelBounds Scene::pixel_bounds() const {
  const auto& c = m_desc.crop;
  const int w = m_desc.width, h = m_desc.height;
  PixelBounds b{static_cast<int>(std::lround(c[0] * w)), static_cast<int>(std::lround(c[2] * h)),
                static_cast<int>(std::lround(c[1] * w)), static_cast<int>(std::lround(c[3] * h))};
  b.x1 = std::max(b.x1, b.x0 + 1);
  b.y1 = std::max(b.y1, b.y0 + 1);
  return b;
}

std::optional<SurfaceHit> Scene::intersect(const Ray& ray, bool coherent) const {
  const auto rh = m_accel.intersect(ray, coherent);
  if (!rh) return std::nullopt;
  return surface_hit(ray, *rh);
}

void Scene::intersect_packet(const Ray* rays, int n, std::optional<SurfaceHit>* hits) const {
  std::optional<RayHit> rh[Accel::kPacketSize];
  m_accel.intersect_packet(rays, n, rh);
  for (int i = 0; i < n; ++i) hits[i] = rh[i] ? std::optional<SurfaceHit>(surface_hit(rays[i], *rh[i])) : std::nullopt;
}

SurfaceHit Scene::surface_hit(const Ray& ray, const RayHit& hit) const {
  const RayHit* rh = &hit;
  const std::uint32_t si = m_geom_to_shape[rh->geom_id];
  const ShapeDesc& s = m_desc.shapes[si];
  SurfaceHit h;
  h.t = rh->t;
  h.shape = si;
  h.prim = rh->prim_id;
  if (s.kind == ShapeDesc::Kind::Sphere) {
    // Re-project onto the sphere: the analytic point is more accurate than o + t d.
    const Vec3 q = ray.o + rh->t * ray.d - s.center;
    h.ng = q.normalized();
    h.p = s.center + s.radius * h.ng;
  } else {
    // Barycentric interpolation of the vertices is exact up to rounding, unlike o + t d far from o.
    // The normal is the winding's (counter-clockwise = front), whatever Embree's convention.
    const float u = rh->uv.x(), v = rh->uv.y();
    const TriangleRecord& tri = m_triangles[m_triangle_base[si] + h.prim];
    h.p = (1.0f - u - v) * tri.a + u * tri.b + v * tri.c;
    h.ng = tri.has_normal ? tri.n : rh->ng.normalized();
  }
  return h;
}

}  // namespace pathlab
