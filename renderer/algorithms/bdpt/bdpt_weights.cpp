#include "../../sampling.h"
#include "bdpt.h"

namespace pathlab::algorithms::bdpt {

float to_area(float pdf_solid_angle, const Vertex& from, const Vertex& to) {
  if (to.kind == Vertex::Kind::Background) return pdf_solid_angle;
  const Vec3 d = to.p - from.p;
  const float d2 = d.squaredNorm();
  if (!(d2 > 0.0f)) return 0.0f;
  if (to.kind == Vertex::Kind::Camera) return pdf_solid_angle / d2;
  return pdf_solid_angle * std::abs(to.n.dot(d)) / (d2 * std::sqrt(d2));
}

float light_origin_density(const Scene& scene, const Vertex& emitter) {
  std::optional<std::uint32_t> li;
  if (emitter.kind == Vertex::Kind::Surface)
    li = scene.light_index(emitter.hit);
  else if (emitter.kind == Vertex::Kind::Light || emitter.kind == Vertex::Kind::Background)
    li = emitter.light;
  if (!li || !scene.has_lights()) return 0.0f;
  const float pmf = scene.light_power_selection().pmf(*li);
  const Light& light = scene.lights()[*li];
  if (light.kind == Light::Kind::Background) return pmf * kUniformSpherePdf;
  return light.area > 0.0f ? pmf / light.area : 0.0f;
}

float emission_density(const Scene& scene, const Vertex& emitter, const Vertex& next) {
  if (emitter.kind == Vertex::Kind::Background) {
    // The emitted ray starts uniformly on a disk of the scene's radius, perpendicular to its direction.
    const float r = scene.radius();
    return std::abs(next.n.dot(emitter.n)) / (kPi * r * r);
  }
  // A one-sided uniform emitter: cosine-distributed about its front normal.
  const float c = emitter.n.dot(direction(emitter, next));
  return c > 0.0f ? to_area(c * kInvPi, emitter, next) : 0.0f;
}

float density(const Scene& scene, const CameraModel& cam, const Vertex* prev, const Vertex& cur, const Vertex& next) {
  switch (cur.kind) {
    case Vertex::Kind::Camera:
      return to_area(cam.pdf(direction(cur, next)), cur, next);
    case Vertex::Kind::Light:
    case Vertex::Kind::Background:
      return emission_density(scene, cur, next);
    case Vertex::Kind::Surface:
      break;
  }
  const Vec3 wo = prev ? direction(cur, *prev) : cur.wo;
  const Vec3 wi = direction(cur, next);
  if (cur.delta) return to_area(1.0f, cur, next);  // see bdpt.h: delta factors cancel
  const Frame frame(face_toward(cur.n, wo));
  return to_area(bsdf_pdf(*cur.material, frame.to_local(wo), frame.to_local(wi)), cur, next);
}

namespace {
// Sets a value for one strategy's weight and restores it on leaving.
class Scoped {
 public:
  Scoped() = default;
  void set(float& target, float value) {
    m_target = &target;
    m_old = target;
    target = value;
  }
  ~Scoped() {
    if (m_target) *m_target = m_old;
  }
  Scoped(const Scoped&) = delete;
  Scoped& operator=(const Scoped&) = delete;

 private:
  float* m_target = nullptr;
  float m_old = 0.0f;
};

double heuristic(double r, Heuristic h) { return h == Heuristic::Power ? r * r : r; }
double ratio(const Vertex& v) { return v.pdf_fwd > 0.0f ? static_cast<double>(v.pdf_rev) / v.pdf_fwd : 0.0; }
}  // namespace

// w_s = h(n_s p_s) / sum_i h(n_i p_i) = 1 / (1 + sum_{i != s} h(n_i p_i / (n_s p_s))), the balance or power
// heuristic with sample counts (Veach 1997, ch. 9.2): n_i = 1 for the strategies that do not use the light
// subpath (i <= 1), light_rate for light tracing (t = 1), inner_rate for the inner connections. The density ratios are walked outward from the connection: toward the
// camera each step moves one camera vertex to the light side (times p_L(z_i) / p_E(z_i)), toward the light
// one light vertex to the camera side (times p_E(y_i) / p_L(y_i)). A strategy whose connection touches a
// delta vertex (or joins the pinhole to the background) is not counted; the walk still passes through it.
// (1, 1) never arises here: s + t = 2 returns first.
float mis_weight(const Scene& scene, const CameraModel& cam, Vertex* light, int s, Vertex* camera, int t, Heuristic h,
                 float light_rate, float inner_rate) {
  if (s + t == 2) return 1.0f;
  Vertex* qs = s > 0 ? &light[s - 1] : nullptr;
  Vertex* pt = &camera[t - 1];
  Vertex* qs_prev = s > 1 ? &light[s - 2] : nullptr;
  Vertex* pt_prev = t > 1 ? &camera[t - 2] : nullptr;
  Scoped a, b, c, d;
  a.set(pt->pdf_rev, s > 0 ? density(scene, cam, qs_prev, *qs, *pt) : light_origin_density(scene, *pt));
  if (pt_prev)
    b.set(pt_prev->pdf_rev, s > 0 ? density(scene, cam, qs, *pt, *pt_prev) : emission_density(scene, *pt, *pt_prev));
  if (qs) c.set(qs->pdf_rev, density(scene, cam, pt_prev, *pt, *qs));
  if (qs_prev) d.set(qs_prev->pdf_rev, density(scene, cam, pt, *qs, *qs_prev));

  // count(i) / count(s) for strategy (i, s + t - i)
  auto count = [&](int i, int j) -> double { return i <= 1 ? 1.0 : j == 1 ? light_rate : inner_rate; };
  const double own = count(s, t);
  auto relative_count = [&](int i) { return count(i, s + t - i) / own; };
  double sum = 0.0, r = 1.0;
  for (int i = t - 1; i > 0; --i) {  // strategy (s + t - i, i)
    r *= ratio(camera[i]);
    const bool to_sky = i == 1 && camera[1].kind == Vertex::Kind::Background;
    if (!camera[i].delta && !camera[i - 1].delta && !to_sky) sum += heuristic(r * relative_count(s + t - i), h);
  }
  r = 1.0;
  for (int i = s - 1; i >= 0; --i) {  // strategy (i, s + t - i)
    r *= ratio(light[i]);
    const bool delta_before = i > 0 && light[i - 1].delta;
    if (!light[i].delta && !delta_before) sum += heuristic(r * relative_count(i), h);
  }
  return static_cast<float>(1.0 / (1.0 + sum));
}

}  // namespace pathlab::algorithms::bdpt
