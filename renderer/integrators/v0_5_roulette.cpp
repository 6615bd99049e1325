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
  using Params = RouletteParams;
  explicit V05Roulette(Params p) : m_p(p) {}

  json describe() const override { return m_p.describe(); }

  // L(camera ray) by roulette_ray_radiance_est (common.h): Le(x) + [xi < q] L_r(x) / q, with
  // L_r(x) = f cos / p(wi) L(x, wi) and wi drawn by sample_projected_solid_angle.
  Color radiance(const CameraSample& camera, const Scene& scene, Sampler& sampler, PathCounters& counters) const override {
    PathContext ctx{scene, sampler, counters};
    return roulette_ray_radiance_est(ctx, m_p.rr, sample_projected_solid_angle, camera_hit(ctx, camera), camera.ray.d, 0, Color::Ones());
  }

 private:
  Params m_p;
};

PATHLAB_REGISTER_ALGORITHM(V05Roulette, "v0.5", "v0 with Russian roulette instead of a depth cap (unbiased), directions uniform in projected solid angle");

}  // namespace pathlab::integrators
