// The light set's construction: one entry per emitting sphere or parallelogram and per triangle of any other
// emitting shape, the background's, the selections' distributions and the light BVH (sampling: lights.cpp).
#include <initializer_list>

#include "lights.h"
#include "shape.h"

namespace pathlab {

namespace {
float triangle_area(const ShapeDesc& s, std::uint32_t prim) {
  const Vec3 a = triangle_vertex(s, prim, 0), b = triangle_vertex(s, prim, 1), c = triangle_vertex(s, prim, 2);
  return 0.5f * (b - a).cross(c - a).norm();
}
// Whether a quad's corners p0 p1 p2 p3 form a parallelogram (p0 + p2 = p1 + p3) with non-zero area, to a
// relative 1e-5 of its edges (float coordinates of a measured scene are exact to about 1e-7).
bool is_parallelogram(const ShapeDesc& s) {
  if (!s.quad || s.positions.size() != 4) return false;
  const Vec3 &p0 = s.positions[0], &p1 = s.positions[1], &p2 = s.positions[2], &p3 = s.positions[3];
  const float scale = std::max((p1 - p0).norm(), (p3 - p0).norm());
  return scale > 0.0f && ((p0 + p2) - (p1 + p3)).norm() <= 1e-5f * scale && (p1 - p0).cross(p3 - p0).norm() > 0.0f;
}

// The light entries of an emitting shape: a sphere, a parallelogram, one triangle of a mesh.
Light sphere_light(std::uint32_t si, const ShapeDesc& s) {
  Light l{Light::Kind::Sphere, si, 0, 4.0f * kPi * s.radius * s.radius};
  l.a = s.center;
  l.radius = s.radius;
  l.Le = s.emission;
  return l;
}

// The vertices' largest distance from the centroid, rounded up by a part in 10^6 (the float bounds it).
float reach_of(const Light& l, std::initializer_list<Vec3> vertices) {
  double r2 = 0.0;
  for (const Vec3& v : vertices) r2 = std::max(r2, (v.cast<double>() - l.centroid.cast<double>()).squaredNorm());
  return static_cast<float>(std::sqrt(r2) * (1.0 + 1e-6));
}

Light parallelogram_light(std::uint32_t si, const ShapeDesc& s) {
  Light l{Light::Kind::Quad, si, 0};
  l.a = s.positions[0];
  l.e1 = s.positions[1] - l.a;
  l.e2 = s.positions[3] - l.a;
  const Vec3 c = l.e1.cross(l.e2);
  l.area = c.norm();
  l.n = c / l.area;
  l.inv_area = 1.0f / l.area;
  l.centroid = l.a + 0.5f * (l.e1 + l.e2);
  l.reach = reach_of(l, {l.a, l.a + l.e1, l.a + l.e2, l.a + l.e1 + l.e2});
  l.Le = s.emission;
  l.rectangle = std::abs(l.e1.dot(l.e2)) <= 1e-6f * l.e1.norm() * l.e2.norm();
  if (l.rectangle) l.frame = rectangle_frame(l.a.cast<double>(), l.e1.cast<double>(), l.e2.cast<double>());
  return l;
}

Light triangle_light(std::uint32_t si, const ShapeDesc& s, std::uint32_t prim) {
  const float area = triangle_area(s, prim);
  Light l{Light::Kind::Triangle, si, prim, area};
  l.a = triangle_vertex(s, prim, 0);
  l.e1 = triangle_vertex(s, prim, 1) - l.a;
  l.e2 = triangle_vertex(s, prim, 2) - l.a;
  l.n = l.e1.cross(l.e2).normalized();
  l.inv_area = area > 0.0f ? 1.0f / area : 0.0f;
  l.centroid = l.a + (l.e1 + l.e2) / 3.0f;
  l.reach = reach_of(l, {l.a, l.a + l.e1, l.a + l.e2});
  l.Le = s.emission;
  return l;
}
}  // namespace

// Power of a uniform one-sided emitter: Le * area * pi (zero-area triangles get weight 0 and are never
// chosen); of a uniform environment seen by a scene of radius R: Le * pi * 4 pi R^2 (as in pbrt-v4).
LightSet::LightSet(const std::vector<ShapeDesc>& shapes, const Color& background, float scene_radius)
    : m_background_Le(background) {
  std::vector<double> power;
  m_first_light.assign(shapes.size(), kNoLight);
  m_light_per_prim.assign(shapes.size(), 1);
  for (std::uint32_t si = 0; si < shapes.size(); ++si) {
    const ShapeDesc& s = shapes[si];
    const double le = s.emission.mean();
    if (!(le > 0.0)) continue;
    m_first_light[si] = static_cast<std::uint32_t>(m_lights.size());
    const bool one_light = s.kind == ShapeDesc::Kind::Sphere || is_parallelogram(s);
    if (one_light) {
      m_lights.push_back(s.kind == ShapeDesc::Kind::Sphere ? sphere_light(si, s) : parallelogram_light(si, s));
      power.push_back(le * m_lights.back().area * M_PI);
      m_light_per_prim[si] = 0;
      continue;
    }
    for (std::uint32_t prim = 0; prim < s.indices.size() / 3; ++prim) {
      m_lights.push_back(triangle_light(si, s, prim));
      power.push_back(le * m_lights.back().area * M_PI);
    }
  }
  if (background.mean() > 0.0f) {
    m_background = static_cast<std::uint32_t>(m_lights.size());
    m_lights.push_back({Light::Kind::Background, 0, 0, 0.0f});
    power.push_back(background.mean() * 4.0 * M_PI * M_PI * scene_radius * scene_radius);
  }
  double total = 0.0;
  for (double w : power) total += w;
  if (!(total > 0.0)) {
    m_lights.clear();
    return;
  }
  m_selection = DiscreteDistribution(power);
  std::vector<double> emits(power.size());
  for (std::size_t i = 0; i < power.size(); ++i) emits[i] = power[i] > 0.0 ? 1.0 : 0.0;
  m_uniform = DiscreteDistribution(emits);
  build_bvh(power);
}

// The bounds of every bounded light that emits: a triangle or parallelogram one-sided about its normal, a
// sphere in every direction.
void LightSet::build_bvh(const std::vector<double>& power) {
  std::vector<LightBounds>& bounds = m_bvh_bounds;
  std::vector<std::uint32_t>& ids = m_bvh_ids;
  for (std::uint32_t i = 0; i < m_lights.size(); ++i) {
    const Light& l = m_lights[i];
    if (!(power[i] > 0.0) || l.kind == Light::Kind::Background) continue;
    const Vec3d a = l.a.cast<double>();
    if (l.kind == Light::Kind::Sphere) {
      const Vec3d r = Vec3d::Constant(l.radius);
      bounds.push_back(LightBounds::omnidirectional(a - r, a + r, power[i]));
    } else {
      const Vec3d b = a + l.e1.cast<double>(), c = a + l.e2.cast<double>();
      const Vec3d d = l.kind == Light::Kind::Quad ? Vec3d(b + l.e2.cast<double>()) : c;
      bounds.push_back(LightBounds::planar(a.cwiseMin(b).cwiseMin(c).cwiseMin(d), a.cwiseMax(b).cwiseMax(c).cwiseMax(d),
                                           l.n.cast<double>(), power[i]));
    }
    ids.push_back(i);
  }
  m_bvh = LightBvh(bounds, ids);
}

}  // namespace pathlab
