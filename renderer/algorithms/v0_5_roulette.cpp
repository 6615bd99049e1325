// # v0.5: brute-force recursion with Russian roulette
//
// v0 without its depth cap: at each hit the reflected radiance is estimated with probability q and the
// survivors are divided by q, so the expectation is the untruncated sum. Directions stay uniform in
// projected solid angle. Unbiased, up to the safety cap (each of whose hits is counted).
//
// Parameters: RouletteParams (algorithms/common.h).
#include "common.h"

namespace pathlab::algorithms {

// L(camera ray) by roulette_ray_radiance_est (common.h): Le(x) + [xi < q] L_r(x) / q, with
// L_r(x) = f cos / p(wi) L(x, wi) and wi drawn by sample_projected_solid_angle.
class V05Roulette final : public RouletteRecursion<sample_projected_solid_angle> {
 public:
  static constexpr AlgorithmTraits kTraits{.rung = 2};
  using RouletteRecursion::RouletteRecursion;
};

PATHLAB_REGISTER_ALGORITHM(
    V05Roulette, "v0.5",
    "v0 with Russian roulette instead of a depth cap (unbiased), directions uniform in projected solid angle");

}  // namespace pathlab::algorithms
