// # v1.1: direct lighting by MIS, sharing one BRDF ray with the indirect estimate
//
// At each vertex one luminaire sample L and one BRDF sample B. The light that B finds is used twice:
// its emission is the BRDF strategy's half of a two-sample MIS estimate of direct lighting, and the
// reflected light at the point it hits is the indirect estimate. Two rays per bounce (one shadow, one B).
//
// Parameters: MisParams (algorithms/common.h).
#include "common.h"

namespace pathlab::algorithms {

class V11Shared final : public FirstHitAlgorithm<V11Shared, MisParams> {
 public:
  static constexpr AlgorithmTraits kTraits{.samples_lights = true};
  using FirstHitAlgorithm::FirstHitAlgorithm;

  // Reflected radiance at x toward wo, from one L sample (density p_L) and one B sample (p_B, hitting y):
  //   L_r(x) = w_L(wi_L) f cos Le / p_L  +  f cos / p_B [ w_B(wi_B) Le(y) + L_r(y) / q ]
  // with w_L + w_B = 1 for every direction (balance: w_L = p_L / (p_L + p_B)), so the emitted light is
  // counted once; the roulette shades y with probability q. After a delta bounce p_L is zero and the B
  // ray counts all emission. Unbiased (up to the safety cap's counted hits).
  Color reflected_radiance_est(PathContext& ctx, const ShadingPoint& x, int depth, const Color& beta) const {
    ++ctx.counters.bounces;
    Color L = Color::Zero();
    const auto ls = draw_direct_light(ctx, x);
    const auto b = sample_brdf(ctx, x);
    if (ls && unoccluded(ctx, *ls)) L += ls->value * mis_weight(ls->pdf_light, ls->pdf_brdf, m_p.heuristic);
    if (!b) return L;
    const auto y = trace_indirect(ctx, ctx.scene.spawn_ray(x.hit, b->wi));
    const EmissionFound e = emission_found(ctx, x, y, b->wi);
    if (!is_black(e.Le)) L += b->weight * e.Le * (b->delta ? 1.0f : mis_weight(b->pdf, e.pdf_light, m_p.heuristic));
    return L + roulette_indirect(ctx, m_p.rr, *b, y, depth, beta, [&](const ShadingPoint& ys, int d, const Color& bt) {
             return reflected_radiance_est(ctx, ys, d, bt);
           });
  }
};

PATHLAB_REGISTER_ALGORITHM(V11Shared, "v1.1",
                           "direct lighting by MIS (L + B, balance heuristic) sharing the B ray with the indirect "
                           "estimate: 2 rays per bounce");

}  // namespace pathlab::algorithms
