// # v0.5: brute-force recursion with Russian roulette
//
// v0 without its depth cap: at each hit the reflected radiance is estimated with probability q and the
// survivors are divided by q, so the expectation is the untruncated sum. Directions stay uniform in
// projected solid angle. Unbiased, up to the safety cap (each of whose hits is counted).
//
// Parameters: RouletteParams (algorithms/common.h).
#include "common.h"

namespace pathlab::algorithms {

class V05Roulette final : public Algorithm {
 public:
  static constexpr AlgorithmTraits kTraits{};
  using Params = RouletteParams;
  explicit V05Roulette(Params p) : m_p(p) {}

  json describe() const override { return m_p.describe(); }

  // L(camera ray) by roulette_ray_radiance_est (common.h): Le(x) + [xi < q] L_r(x) / q, with
  // L_r(x) = f cos / p(wi) L(x, wi) and wi drawn by sample_projected_solid_angle.
  Color radiance(const CameraSample& camera, const Scene& scene, Sampler& sampler, PathCounters& counters,
                 SampleSink&) const override {
    PathContext ctx{scene, sampler, counters};
    return roulette_ray_radiance_est(ctx, m_p.rr, sample_projected_solid_angle, camera_hit(ctx, camera), camera.ray.d,
                                     0, Color::Ones());
  }

 private:
  Params m_p;
};

PATHLAB_REGISTER_ALGORITHM(
    V05Roulette, "v0.5",
    "v0 with Russian roulette instead of a depth cap (unbiased), directions uniform in projected solid angle");

}  // namespace pathlab::algorithms
