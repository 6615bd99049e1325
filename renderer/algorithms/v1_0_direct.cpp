// # v1.0: direct lighting by luminaire sampling (Kajiya)
//
// At each non-specular vertex one luminaire sample L (a shadow ray, no recursion) estimates the direct
// light, and one BRDF-sampled ray B estimates the indirect light: B counts the reflected radiance at the
// point it hits, never its emission, so each light path is counted once. After a delta (mirror) bounce
// luminaire sampling is impossible, so there B counts the emission too (as pbrt-v4's simplepath does).
// Two rays per bounce. Unbiased.
//
// Parameters: DirectParams (algorithms/common.h).
#include "common.h"

namespace pathlab::algorithms {

class V10Direct final : public FirstHitAlgorithm<V10Direct, DirectParams> {
 public:
  static constexpr AlgorithmTraits kTraits{.samples_lights = true, .rung = 4};
  using FirstHitAlgorithm::FirstHitAlgorithm;

  // L_r(x) = f cos Le / p_L (wi_L)  +  f cos / p_B [ L_r(y) / q ]        at a non-delta x
  // L_r(x) = R [ Le(y) + L_r(y) / q ]                                    at a mirror (y: the B hit)
  Color reflected_radiance_est(PathContext& ctx, const ShadingPoint& x, int depth, const Color& beta) const {
    ++ctx.counters.bounces;
    Color L = Color::Zero();
    const auto ls = draw_direct_light(ctx, x);
    const auto b = sample_brdf(ctx, x);
    if (ls && unoccluded(ctx, *ls)) L += ls->value;
    if (!b) return L;
    const auto y = trace_indirect(ctx, ctx.scene.spawn_ray(x.hit, b->wi));
    if (b->delta) L += b->weight * emitted_toward(ctx.scene, y, b->wi);
    return L + roulette_indirect(ctx, m_p.rr, *b, y, depth, beta, [&](const ShadingPoint& ys, int d, const Color& bt) {
             return reflected_radiance_est(ctx, ys, d, bt);
           });
  }
};

PATHLAB_REGISTER_ALGORITHM(V10Direct, "v1.0",
                           "direct lighting by luminaire sampling (L) + a BRDF ray B counting reflected light only "
                           "(Kajiya): 2 rays per bounce");

}  // namespace pathlab::algorithms
