// # v0: brute-force recursive sampling
//
// At each hit: the emitted radiance plus one recursive sample of the reflected radiance, the direction
// drawn uniformly in projected solid angle (cosine-weighted) whatever the BRDF. Nothing stops a path
// but the depth cap, so the estimate is biased low by the missing tail: in a closed furnace of albedo a
// it converges to Le (1 - a^(N+1)) / (1 - a), not Le / (1 - a). Mirrors reflect nothing (a delta BRDF
// is zero for every direction this strategy can draw).
//
// | key        | type          | default  | meaning                                                        |
// |------------|---------------|----------|----------------------------------------------------------------|
// | max_depth  | integer >= 0  | required | reflected bounces estimated; every path alive at the cap counts |
#include "common.h"

namespace pathlab::algorithms {

struct V0Params {
  int max_depth = 0;
  static V0Params read(JsonReader& r) { return {static_cast<int>(r.integer("max_depth", 0, 100000))}; }
  json describe() const { return {{"max_depth", max_depth}}; }
};

class V0Brute final : public ParamsAlgorithm<V0Params> {
 public:
  static constexpr RequiredParam kRequired[] = {{"max_depth", 5}};
  static constexpr AlgorithmTraits kTraits{.unbiased = false, .required = kRequired, .rung = 1};
  using ParamsAlgorithm::ParamsAlgorithm;

  Color radiance(const CameraSample& camera, const Scene& scene, Sampler& sampler, PathCounters& counters,
                 SampleSink&) const override {
    PathContext ctx{scene, sampler, counters};
    return ray_radiance_est(ctx, camera_hit(ctx, camera), camera.ray.d, 0);
  }

 private:
  // L(ray) = Le(x) + [depth < N] L_r(x): emitted plus reflected radiance at the hit x of a traced ray.
  Color ray_radiance_est(PathContext& ctx, const std::optional<SurfaceHit>& x, const Vec3& d, int depth) const {
    const Color Le = emitted_toward(ctx.scene, x, d);
    if (!x) return Le;
    if (depth >= m_p.max_depth) {
      ++ctx.counters.depth_cap_hits;  // the truncated tail: the bias of this algorithm
      return Le;
    }
    return Le + reflected_radiance_est(ctx, make_shading_point(ctx.scene, *x, -d), depth);
  }

  // L_r(x) = f(wi) cos / p(wi) L(x, wi) with p = cos / pi:  = pi f(wi) L(x, wi).
  Color reflected_radiance_est(PathContext& ctx, const ShadingPoint& x, int depth) const {
    ++ctx.counters.bounces;
    const auto s = sample_projected_solid_angle(ctx, x);
    if (!s) return Color::Zero();
    const auto y = trace_indirect(ctx, ctx.scene.spawn_ray(x.hit, s->wi));
    return s->weight * ray_radiance_est(ctx, y, s->wi, depth + 1);
  }
};

PATHLAB_REGISTER_ALGORITHM(
    V0Brute, "v0",
    "brute-force recursion, directions uniform in projected solid angle, stopped only by max_depth (biased)");

}  // namespace pathlab::algorithms
