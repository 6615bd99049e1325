// # v1.0m: direct lighting by MIS of one L and one B sample, plus a separate indirect ray
//
// At each non-specular vertex the direct light is a two-sample MIS estimate: one luminaire sample L and
// one BRDF sample B1 whose emission is weighted by the heuristic. The indirect light is estimated by a
// second, independent BRDF sample B2 that counts reflected radiance only. Three rays per bounce.
//
// Parameters: MisParams (algorithms/common.h).
#include "common.h"

namespace pathlab::algorithms {

class V10mMis final : public FirstHitAlgorithm<V10mMis, MisParams> {
 public:
  static constexpr AlgorithmTraits kTraits{.samples_lights = true, .rung = 5};
  using FirstHitAlgorithm::FirstHitAlgorithm;

  // L_r(x) = w_L f cos Le / p_L  +  w_B1 f cos Le(y1) / p_B(wi1)  +  f cos / p_B(wi2) L_r(y2) / q
  // with w_L + w_B = 1 per direction (balance heuristic by default). At a mirror, one B ray counts
  // Le(y) + L_r(y) / q. Unbiased.
  Color reflected_radiance_est(PathContext& ctx, const ShadingPoint& x, int depth, const Color& beta) const {
    ++ctx.counters.bounces;
    Color L = Color::Zero();
    if (x.material->is_delta()) {
      const auto b = sample_brdf(ctx, x);
      if (!b) return L;
      const auto y = trace_indirect(ctx, ctx.scene.spawn_ray(x.hit, b->wi));
      L += b->weight * emitted_toward(ctx.scene, y, b->wi);
      return L + indirect(ctx, *b, y, depth, beta);
    }
    const auto ls = draw_direct_light(ctx, x);
    const auto b1 = sample_brdf(ctx, x);
    if (ls && unoccluded(ctx, *ls)) L += ls->value * mis_weight(ls->pdf_light, ls->pdf_brdf, m_p.heuristic);
    if (b1) {
      const auto y1 = trace_indirect(ctx, ctx.scene.spawn_ray(x.hit, b1->wi), /*path_vertex=*/false);
      const EmissionFound e = emission_found(ctx, x, y1, b1->wi);
      if (!is_black(e.Le)) L += b1->weight * e.Le * mis_weight(b1->pdf, e.pdf_light, m_p.heuristic);
    }
    const auto b2 = sample_brdf(ctx, x);
    if (!b2) return L;
    const auto y2 = trace_indirect(ctx, ctx.scene.spawn_ray(x.hit, b2->wi));
    return L + indirect(ctx, *b2, y2, depth, beta);
  }

  // The reflected radiance a B ray carries back from its hit y, shaded with the roulette's probability.
  Color indirect(PathContext& ctx, const DirectionSample& b, const std::optional<SurfaceHit>& y, int depth,
                 const Color& beta) const {
    return roulette_indirect(ctx, m_p.rr, b, y, depth, beta, [&](const ShadingPoint& ys, int d, const Color& bt) {
      return reflected_radiance_est(ctx, ys, d, bt);
    });
  }
};

PATHLAB_REGISTER_ALGORITHM(
    V10mMis, "v1.0m",
    "direct lighting by MIS of L and B (balance heuristic) + a separate B ray for indirect: 3 rays per bounce");

}  // namespace pathlab::algorithms
