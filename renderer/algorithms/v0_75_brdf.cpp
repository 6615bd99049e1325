// # v0.75: Russian roulette with BRDF importance sampling
//
// v0.5 with each direction drawn from the BRDF's own distribution: the cosine lobe for diffuse
// surfaces, the cos^n lobe (mixed with the cosine lobe by albedo) for glossy ones, the mirror direction
// for mirrors. Emission is found only by BRDF-sampled rays hitting emitters. Unbiased.
//
// Parameters: RouletteParams (algorithms/common.h).
#include "common.h"

namespace pathlab::algorithms {

// L(camera ray) by roulette_ray_radiance_est (common.h): Le(x) + [xi < q] L_r(x) / q, with
// L_r(x) = f cos / p(wi) L(x, wi) and wi drawn by sample_brdf.
class V075Brdf final : public RouletteRecursion<sample_brdf> {
 public:
  static constexpr AlgorithmTraits kTraits{.rung = 3};
  using RouletteRecursion::RouletteRecursion;
};

PATHLAB_REGISTER_ALGORITHM(V075Brdf, "v0.75", "v0.5 with directions importance-sampled from the BRDF (unbiased)");

}  // namespace pathlab::algorithms
