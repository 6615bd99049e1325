#include "lights.h"

#include "shape.h"

namespace pathlab {

// Uniform in area, converted to solid angle: pdf_w = pmf / area * dist^2 / cos_theta_light, for the point
// at offset d from the reference point. nd = -n.d = dist cos_theta_light sits beside the square root, and
// one division serves both: m = 1 / (dist nd), so 1/dist = nd m and dist / nd = dist^2 m, hence
// dist^2 / cos_theta_light = dist^2 (dist^2 m). dist nd overflows only where dist^2 itself would. The back
// side does not emit; a zero-area triangle (inv_area = 0) is never chosen. The one formula for both the
// sampled direction (sample) and a direction that hit the light (pdf).
inline LightSet::TriangleDensity LightSet::triangle_density(const Light& light, float pmf, const Vec3& d) {
  const float dist2 = d.squaredNorm();
  const float nd = -light.n.dot(d);
  if (!(dist2 > 0.0f) || !(nd > 0.0f)) return {};
  TriangleDensity td;
  td.dist = std::sqrt(dist2);
  td.nd = nd;
  td.m = 1.0f / (td.dist * nd);
  const float pdf = pmf * light.inv_area * dist2 * (dist2 * td.m);
  td.pdf = pdf > 0.0f && std::isfinite(pdf) ? pdf : 0.0f;
  return td;
}

// The cone of directions that a sphere subtends from the point at offset -dc (dc = centre - ref):
// 1 - cos theta_max = sin^2 / (1 + cos), without cancellation for a distant sphere; 0 from inside. The one
// formula for both the sampled direction (sample) and a direction that hit the sphere (pdf).
inline LightSet::SphereCone LightSet::sphere_cone(const Light& sphere, const Vec3d& dc) {
  SphereCone c;
  c.d2 = dc.squaredNorm();
  c.r2 = static_cast<double>(sphere.radius) * sphere.radius;
  if (c.d2 <= c.r2) return c;
  const double sin2_max = c.r2 / c.d2;
  c.one_minus_cos_max = sin2_max / (1.0 + std::sqrt(1.0 - sin2_max));
  return c;
}

float LightSet::SphereCone::pdf(float pmf) const {
  return static_cast<float>(pmf * pdf_uniform_cone(one_minus_cos_max));
}

LightSet::SphericalTriangle LightSet::spherical_triangle(const Light& light, const Vec3& ref) {
  SphericalTriangle st;
  const Vec3d r = ref.cast<double>(), a = light.a.cast<double>();
  st.a = (a - r).normalized();
  st.b = (a + light.e1.cast<double>() - r).normalized();
  st.c = (a + light.e2.cast<double>() - r).normalized();
  st.area = spherical_triangle_area(st.a, st.b, st.c);
  return st;
}

LightSet::SphericalQuad LightSet::spherical_quad(const Light& light, const Vec3& ref) {
  SphericalQuad q;
  const Vec3d r = ref.cast<double>(), a = light.a.cast<double>(), e1 = light.e1.cast<double>(),
              e2 = light.e2.cast<double>();
  const Vec3d va = (a - r).normalized(), vb = (a + e1 - r).normalized(), vc = (a + e1 + e2 - r).normalized(),
              vd = (a + e2 - r).normalized();
  q.t0 = {va, vb, vc, spherical_triangle_area(va, vb, vc)};
  q.t1 = {va, vc, vd, spherical_triangle_area(va, vc, vd)};
  q.area = q.t0.area + q.t1.area;
  q.first_share = q.area > 0.0 ? q.t0.area / q.area : 0.0;
  return q;
}

std::optional<LightSample> LightSet::plane_sample(const Light& light, std::uint32_t id, float pmf, const Vec3& ref,
                                                  const Vec3d& w, double omega) {
  const Vec3d n = light.n.cast<double>();
  const double t = n.dot(light.a.cast<double>() - ref.cast<double>()) / n.dot(w);
  const float pdf = static_cast<float>(pmf / omega);
  if (!(t > 0.0) || !std::isfinite(t) || !(pdf > 0.0f) || !std::isfinite(pdf)) return std::nullopt;
  const Vec3 wf = w.cast<float>();
  return LightSample{wf, static_cast<float>(t), light.Le, pdf, ref + static_cast<float>(t) * wf, light.n, id};
}

// omega = int |cos theta_y| / |y - ref|^2 dA <= A / d^2, d the distance from ref to the ball about the centroid
// that holds the light; below 0.999 kMinSphericalArea (a margin far above either's rounding) the fallback's
// decision is the spherical area's, without computing it: the same samples and densities.
bool LightSet::surely_too_small(const Light& light, const Vec3& ref) {
  const double d = (ref - light.centroid).cast<double>().norm() - static_cast<double>(light.reach);
  return d > 0.0 && static_cast<double>(light.area) < 0.999 * kMinSphericalArea * d * d;
}

LightSet::SolidAngleSample LightSet::sample_solid_angle(const Light& light, std::uint32_t id, float pmf,
                                                        const Vec3& ref, const Vec2& u) {
  if (surely_too_small(light, ref)) return {};
  if (light.kind == Light::Kind::Triangle) {
    const SphericalTriangle st = spherical_triangle(light, ref);
    if (!solid_angle_usable(st.area)) return {};
    return {true, plane_sample(light, id, pmf, ref, sample_spherical_triangle(st.a, st.b, st.c, u), st.area)};
  }
  if (light.rectangle) {
    const Vec3d r = ref.cast<double>();
    const SphericalRectangle sr = spherical_rectangle(r, light.frame);
    if (!solid_angle_usable(sr.area)) return {};
    const RectangleDirection d = sample_spherical_rectangle(sr, light.frame, u);
    const float pdf = static_cast<float>(pmf / sr.area);
    if (!(d.dist > 0.0) || !std::isfinite(d.dist) || !(pdf > 0.0f) || !std::isfinite(pdf)) return {true, {}};
    return {true, LightSample{d.w.cast<float>(), static_cast<float>(d.dist), light.Le, pdf,
                              (r + d.dist * d.w).cast<float>(), light.n, id}};
  }
  const SphericalQuad q = spherical_quad(light, ref);
  if (!solid_angle_usable(q.area)) return {};
  // One of the two spherical triangles, in proportion to its solid angle: the choice reuses u.x.
  const bool first = u.x() < q.first_share;
  const float ur = first ? rescale_choice_sample(u.x(), 0.0, q.first_share)
                         : rescale_choice_sample(u.x(), q.first_share, 1.0 - q.first_share);
  const SphericalTriangle& t = first ? q.t0 : q.t1;
  return {true, plane_sample(light, id, pmf, ref, sample_spherical_triangle(t.a, t.b, t.c, Vec2(ur, u.y())), q.area)};
}

std::optional<LightSample> LightSet::sample_area(const Light& light, std::uint32_t id, float pmf, const Vec3& ref,
                                                 const Vec2& u) {
  const Vec2 b = light.kind == Light::Kind::Triangle ? sample_uniform_triangle(u) : u;
  const Vec3 y = light.a + b.x() * light.e1 + b.y() * light.e2;
  const Vec3 d = y - ref;
  const TriangleDensity td = triangle_density(light, pmf, d);
  if (!(td.pdf > 0.0f)) return std::nullopt;
  return LightSample{d * (td.nd * td.m), td.dist, light.Le, td.pdf, y, light.n, id};  // 1/dist = nd m
}

// Uniform in the cone of directions the sphere subtends (pbrt-v4, Sphere::Sample with a reference point).
std::optional<LightSample> LightSet::sample_sphere(const Light& light, std::uint32_t id, float pmf, const Vec3& ref,
                                                   const Vec2& u) {
  const Vec3d dc = (light.a - ref).cast<double>();
  const SphereCone cone = sphere_cone(light, dc);
  if (!(cone.one_minus_cos_max > 0.0)) return std::nullopt;  // inside: the outward-emitting surface is invisible
  const Vec3 axis = dc.normalized().cast<float>();
  const Vec3 wi = Frame(axis).to_world(sample_uniform_cone(u, cone.one_minus_cos_max)).normalized();
  // Nearest intersection of ref + t wi with the sphere, in double: t = b - sqrt(r^2 - (d^2 - b^2)).
  const double b = dc.dot(wi.cast<double>());
  const double h2 = std::max(0.0, cone.d2 - b * b);
  const double t = b - std::sqrt(std::max(0.0, cone.r2 - h2));
  const Vec3 y = ref + static_cast<float>(t) * wi;
  const Vec3 n = (y - light.a).normalized();
  const float pdf = cone.pdf(pmf);
  if (!(pdf > 0.0f) || !std::isfinite(pdf)) return std::nullopt;
  return LightSample{wi, static_cast<float>(t), light.Le, pdf, y, n, id};
}

std::optional<LightSet::Chosen> LightSet::select(LightSelection selection, const Vec3& ref, const Vec3& n,
                                                 float& u) const {
  if (selection == LightSelection::Power || selection == LightSelection::Uniform) {
    const DiscreteDistribution& d = selection == LightSelection::Power ? m_selection : m_uniform;
    const std::size_t li = d.sample(u);  // u rescaled to the chosen light's interval
    return Chosen{static_cast<std::uint32_t>(li), d.pmf(li)};
  }
  // bvh: the background with its power share, else a bounded light through the tree.
  const double p_background = background_share();
  if (u < p_background) {
    u = rescale_choice_sample(u, 0.0, p_background);
    return Chosen{m_background, static_cast<float>(p_background)};
  }
  double ut = std::clamp((static_cast<double>(u) - p_background) / (1.0 - p_background), 0.0, 0x1.fffffffffffffp-1);
  const auto c = m_bvh.sample(ref, n, ut);
  if (!c) return std::nullopt;
  u = static_cast<float>(std::min(ut, 0.99999994));
  const float pmf = static_cast<float>((1.0 - p_background) * c->pmf);
  if (!(pmf > 0.0f)) return std::nullopt;
  return Chosen{c->light, pmf};
}

float LightSet::selection_pmf(std::uint32_t light, LightSelection selection, const Vec3& ref, const Vec3& n) const {
  if (light >= m_lights.size()) return 0.0f;
  if (selection == LightSelection::Power) return m_selection.pmf(light);
  if (selection == LightSelection::Uniform) return m_uniform.pmf(light);
  const double p_background = background_share();
  if (light == m_background) return static_cast<float>(p_background);
  return static_cast<float>((1.0 - p_background) * m_bvh.pmf(ref, n, light));
}

namespace {
// Whether `strategy` samples the triangle or parallelogram `light`, chosen with probability pmf, from ref by
// its solid angle (LightSampling): auto's t < W < pi pmf, W = A |n.d| / |d|^3 with d = ref - c (c the
// centroid), compared squared in double, A^2 (n.d)^2 against t^2 |d|^6 and (pi pmf)^2 |d|^6: no division, no
// square root and no overflow.
bool by_solid_angle(const LightStrategy& strategy, const Light& light, const Vec3& ref, float pmf) {
  if (strategy.sampling == LightSampling::Area || !(light.inv_area > 0.0f)) return false;
  if (strategy.sampling == LightSampling::SolidAngle) return true;
  const Vec3d d = (ref - light.centroid).cast<double>();
  const double d2 = d.squaredNorm(), d6 = d2 * d2 * d2;
  const double s = static_cast<double>(light.area) * light.n.cast<double>().dot(d), s2 = s * s;
  const double t = strategy.auto_threshold, upper = M_PI * static_cast<double>(pmf);
  return s2 > t * t * d6 && s2 < upper * upper * d6;
}
}  // namespace

std::optional<EmittedRay> LightSet::sample_emission(Vec2 u_pos, const Vec2& u_dir, const Vec3& center,
                                                    float radius) const {
  if (m_lights.empty()) return std::nullopt;
  EmittedRay e;
  e.light = static_cast<std::uint32_t>(m_selection.sample(u_pos.x()));
  e.pmf = m_selection.pmf(e.light);
  const Light& light = m_lights[e.light];
  if (light.kind == Light::Kind::Background) {
    e.w = sample_uniform_sphere(u_dir);
    e.pdf = e.pmf * kUniformSpherePdf;
    const Frame f(e.w);
    const float r = radius * std::sqrt(u_pos.x()), phi = 2.0f * kPi * u_pos.y();
    e.p = center + radius * e.w + r * std::cos(phi) * f.s + r * std::sin(phi) * f.t;
    return e;
  }
  e.prim = light.prim;
  if (light.kind == Light::Kind::Triangle || light.kind == Light::Kind::Quad) {
    const Vec2 b = light.kind == Light::Kind::Triangle ? sample_uniform_triangle(u_pos) : u_pos;
    e.p = light.a + b.x() * light.e1 + b.y() * light.e2;
    e.n = light.n;
    if (light.kind == Light::Kind::Quad) e.prim = b.y() > b.x() ? 1 : 0;  // triangles p0 p1 p2, p0 p2 p3
  } else {
    e.n = sample_uniform_sphere(u_pos);
    e.p = light.a + light.radius * e.n;  // a sphere's centre and radius
  }
  e.pdf = light.area > 0.0f ? e.pmf / light.area : 0.0f;
  const Vec3 w_local = sample_cosine_hemisphere(u_dir);
  if (!(e.pdf > 0.0f) || w_local.z() <= 0.0f) return std::nullopt;
  e.w = Frame(e.n).to_world(w_local);
  return e;
}

std::optional<LightSample> LightSet::sample(const Vec3& ref, const Vec2& u_light, LightStrategy strategy,
                                            const Vec3& n) const {
  if (m_lights.empty()) return std::nullopt;
  float ux = u_light.x();
  const auto chosen = select(strategy.selection, ref, n, ux);
  if (!chosen) return std::nullopt;
  const Vec2 u(ux, u_light.y());
  const float pmf = chosen->pmf;
  const std::uint32_t id = chosen->light;
  const Light& light = m_lights[id];
  switch (light.kind) {
    case Light::Kind::Background: {
      const Vec3 wi = sample_uniform_sphere(u);
      return LightSample{wi, kInf, m_background_Le, pmf * kUniformSpherePdf, Vec3::Zero(), -wi, id};
    }
    case Light::Kind::Sphere:
      return sample_sphere(light, id, pmf, ref, u);
    case Light::Kind::Triangle:
    case Light::Kind::Quad:
      if (by_solid_angle(strategy, light, ref, pmf)) {
        if (!faces(light, ref.cast<double>())) return std::nullopt;  // behind it
        if (SolidAngleSample s = sample_solid_angle(light, id, pmf, ref, u); s.usable) return s.sample;
      }
      return sample_area(light, id, pmf, ref, u);
  }
  return std::nullopt;
}

float LightSet::pdf(const Vec3& ref, std::uint32_t shape, std::uint32_t prim, const Vec3& p, LightStrategy strategy,
                    const Vec3& n) const {
  const auto li = index(shape, prim);
  if (!li) return 0.0f;
  const Light& light = m_lights[*li];
  const float pmf = selection_pmf(*li, strategy.selection, ref, n);
  if (!(pmf > 0.0f)) return 0.0f;
  if (light.kind == Light::Kind::Sphere) {
    const SphereCone cone = sphere_cone(light, (light.a - ref).cast<double>());
    return cone.one_minus_cos_max > 0.0 ? cone.pdf(pmf) : 0.0f;
  }
  if (by_solid_angle(strategy, light, ref, pmf)) {
    const Vec3d r = ref.cast<double>();
    if (!faces(light, r)) return 0.0f;
    const double area = surely_too_small(light, ref)          ? 0.0
                        : light.kind == Light::Kind::Triangle ? spherical_triangle(light, ref).area
                        : light.rectangle                     ? spherical_rectangle(r, light.frame).area
                                                              : spherical_quad(light, ref).area;
    if (solid_angle_usable(area)) return static_cast<float>(pmf / area);
  }
  return triangle_density(light, pmf, p - ref).pdf;
}

float LightSet::background_pdf(LightSelection selection) const {
  if (m_background == kNoLight) return 0.0f;
  return selection_pmf(m_background, selection, Vec3::Zero()) * kUniformSpherePdf;  // no position: any ref
}

}  // namespace pathlab
