// # v0.5: brute-force recursion with Russian roulette
//
// v0 without its depth cap: at each hit the reflected radiance is estimated with probability q and the
// survivors are divided by q, so the expectation is the untruncated sum. Directions stay uniform in
// projected solid angle. Unbiased, up to the safety cap (each of whose hits is counted).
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

class V05Roulette final : public Integrator {
 public:
  struct Params {
    Roulette rr;
    static Params read(JsonReader& r) { return {Roulette::read(r)}; }
  };
  explicit V05Roulette(Params p) : m_p(p) {}

  json describe() const override { return m_p.rr.describe(); }

  Color radiance(const Ray& ray, const Scene& scene, Sampler& sampler, PathCounters& counters) const override {
    PathContext ctx{scene, sampler, counters};
    return ray_radiance_est(ctx, trace_camera(ctx, ray), ray.d, 0, Color::Ones());
  }

 private:
  // L(ray) = Le(x) + [xi < q] L_r(x) / q: with q < 1 a path of k vertices has probability q^(k-1)(1-q).
  Color ray_radiance_est(PathContext& ctx, const std::optional<SurfaceHit>& x, const Vec3& d, int depth,
                         const Color& beta) const {
    const Color Le = emitted_toward(ctx.scene, x, d);
    if (!x) return Le;
    const ShadingPoint xs = make_shading_point(ctx.scene, *x, -d);
    const auto q = m_p.rr.survive(ctx, depth, beta, *xs.material);
    if (!q) return Le;
    return Le + reflected_radiance_est(ctx, xs, depth, beta / *q) / *q;
  }

  // L_r(x) = pi f(wi) L(x, wi), wi uniform in projected solid angle.
  Color reflected_radiance_est(PathContext& ctx, const ShadingPoint& x, int depth, const Color& beta) const {
    ++ctx.counters.bounces;
    const auto s = sample_projected_solid_angle(ctx, x);
    if (!s) return Color::Zero();
    const auto y = trace_indirect(ctx, ctx.scene.spawn_ray(x.hit, s->wi));
    return s->weight * ray_radiance_est(ctx, y, s->wi, depth + 1, beta * s->weight);
  }

  Params m_p;
};

PATHLAB_REGISTER_ALGORITHM(V05Roulette, "v0.5", "v0 with Russian roulette instead of a depth cap (unbiased), directions uniform in projected solid angle");

}  // namespace pathlab::integrators
