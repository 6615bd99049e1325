// # v0.75: Russian roulette with BRDF importance sampling
//
// v0.5 with each direction drawn from the BRDF's own distribution: the cosine lobe for diffuse
// surfaces, the cos^n lobe (mixed with the cosine lobe by albedo) for glossy ones, the mirror direction
// for mirrors. Emission is found only by BRDF-sampled rays hitting emitters. Unbiased.
//
// | key        | type                               | default    | meaning                                     |
// |------------|------------------------------------|------------|---------------------------------------------|
// | rr         | "constant", "throughput", "albedo" | throughput | how the roulette probability q is chosen     |
// | q          | number in (0, 1)                   | 0.8        | q for rr = constant                          |
// | q_min      | number in (0, q_max]               | 0.05       | lower clamp of q                             |
// | q_max      | number in [0, 1)                   | 0.95       | upper clamp of q (bounded away from 1)       |
// | max_depth  | integer >= 1                       | 10000      | safety cap; each hit is counted (it is bias) |
#include "common.h"

namespace pathlab::integrators {

class V075Brdf final : public Integrator {
 public:
  struct Params {
    Roulette rr;
    static Params read(JsonReader& r) { return {Roulette::read(r)}; }
  };
  explicit V075Brdf(Params p) : m_p(p) {}

  json describe() const override { return m_p.rr.describe(); }

  Color radiance(const Ray& ray, const Scene& scene, Sampler& sampler, PathCounters& counters) const override {
    PathContext ctx{scene, sampler, counters};
    return ray_radiance_est(ctx, trace_camera(ctx, ray), ray.d, 0, Color::Ones());
  }

 private:
  // L(ray) = Le(x) + [xi < q] L_r(x) / q.
  Color ray_radiance_est(PathContext& ctx, const std::optional<SurfaceHit>& x, const Vec3& d, int depth,
                         const Color& beta) const {
    const Color Le = emitted_toward(ctx.scene, x, d);
    if (!x) return Le;
    const ShadingPoint xs = make_shading_point(ctx.scene, *x, -d);
    const auto q = m_p.rr.survive(ctx, depth, beta, *xs.material);
    if (!q) return Le;
    return Le + reflected_radiance_est(ctx, xs, depth, beta / *q) / *q;
  }

  // L_r(x) = f(wi) cos / p_B(wi) L(x, wi), wi ~ p_B the BRDF's density (for a mirror: R L(x, r)).
  Color reflected_radiance_est(PathContext& ctx, const ShadingPoint& x, int depth, const Color& beta) const {
    ++ctx.counters.bounces;
    const auto s = sample_brdf(ctx, x);
    if (!s) return Color::Zero();
    const auto y = trace_indirect(ctx, ctx.scene.spawn_ray(x.hit, s->wi));
    return s->weight * ray_radiance_est(ctx, y, s->wi, depth + 1, beta * s->weight);
  }

  Params m_p;
};

PATHLAB_REGISTER_ALGORITHM(V075Brdf, "v0.75", "v0.5 with directions importance-sampled from the BRDF (unbiased)");

}  // namespace pathlab::integrators
