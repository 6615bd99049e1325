// What the algorithms of the ladder share: the shading frame, ray tracing with accounting, BRDF and
// luminaire sampling, MIS weights and Russian roulette. Each algorithm composes these in its own file;
// none of them copies another's loop.
#pragma once

#include <optional>

#include "../algorithm.h"

namespace pathlab::algorithms {

// What one estimator evaluation needs besides the scene point: the scene, the sample's random stream
// and its ray counters.
struct PathContext {
  const Scene& scene;
  Sampler& sampler;
  PathCounters& counters;
  LightStrategy light = {};  // of the algorithms that sample luminaires
};

// A hit prepared for shading: surfaces are two-sided, so the frame's normal is turned toward wo.
struct ShadingPoint {
  SurfaceHit hit;
  Frame frame;
  Vec3 wo_local;
  const Material* material;
};
ShadingPoint make_shading_point(const Scene& scene, const SurfaceHit& hit, const Vec3& wo);

// The camera ray's hit (traced by the render loop), counted like a traced ray; then a traced ray
// counted under its kind. A hit counts as a vertex of the path unless the ray only probes for emission
// (v1.0m's B1 ray).
const std::optional<SurfaceHit>& camera_hit(PathContext& ctx, const CameraSample& camera);
std::optional<SurfaceHit> trace_indirect(PathContext& ctx, const Ray& ray, bool path_vertex = true);

// Radiance arriving along a traced ray from its hit (or the background): emission only.
Color emitted_toward(const Scene& scene, const std::optional<SurfaceHit>& hit, const Vec3& d);

// A direction drawn at a shading point, with weight f cos / pdf (pdf = 0 and delta for a mirror).
struct DirectionSample {
  Vec3 wi;  // world space
  Color weight;
  float pdf;
  bool delta;
};
// From the BRDF's own distribution (v0.75 and up).
std::optional<DirectionSample> sample_brdf(PathContext& ctx, const ShadingPoint& x);
// Uniform in projected solid angle whatever the BRDF (v0, v0.5): pdf = cos / pi, weight = f pi.
std::optional<DirectionSample> sample_projected_solid_angle(PathContext& ctx, const ShadingPoint& x);

// One luminaire sample L at a shading point: f cos Le / p_L if unoccluded, with the densities that MIS
// needs (p_L of the light strategy, p_B the BRDF strategy would have for the same direction). Drawn in
// two steps: draw_direct_light takes the random numbers and weighs the sample (nullopt when it
// contributes nothing, so no shadow ray is needed; at a delta vertex, which no light sample can reach,
// without drawing any), unoccluded traces its shadow ray. An algorithm draws its
// BRDF sample between the two, so that the two samples' arithmetic, independent of each other, runs
// back to back instead of on either side of a ray query; the random numbers are drawn in the same order.
// wi is the direction from x to the sample, the one at which pdf_brdf (and any other density of the B
// strategy, such as guided's) is evaluated; the shadow ray's own direction runs between the two offset ends.
struct DirectLightSample {
  Color value;
  float pdf_light;
  float pdf_brdf;
  Vec3 wi;
  Ray shadow;
};
std::optional<DirectLightSample> draw_direct_light(PathContext& ctx, const ShadingPoint& x);
bool unoccluded(PathContext& ctx, const DirectLightSample& ls);

// The emission a BRDF-sampled ray from x found, with the density the light strategy has for it.
struct EmissionFound {
  Color Le;
  float pdf_light;
};
EmissionFound emission_found(const PathContext& ctx, const ShadingPoint& x, const std::optional<SurfaceHit>& y,
                             const Vec3& wi);

enum class Heuristic { Balance, Power };
Heuristic read_heuristic(JsonReader& r);
const char* to_string(Heuristic h);
// The MIS weight of strategy a against b for one sample each: balance p_a / (p_a + p_b), power
// p_a^2 / (p_a^2 + p_b^2) (Veach 1997, ch. 9). The two weights of one direction sum to 1.
inline float mis_weight(float pdf_a, float pdf_b, Heuristic h) {
  if (h == Heuristic::Power) {
    // Scale by the larger density first so the squares neither overflow nor underflow.
    const float m = std::max(pdf_a, pdf_b);
    if (!(m > 0.0f)) return 0.0f;
    if (std::isinf(m)) return std::isinf(pdf_a) ? 1.0f : 0.0f;
    const float a = pdf_a / m, b = pdf_b / m;
    return a * a / (a * a + b * b);
  }
  const float s = pdf_a + pdf_b;
  if (!(s > 0.0f)) return 0.0f;
  if (std::isinf(s)) return std::isinf(pdf_a) ? 1.0f : 0.0f;
  return pdf_a / s;
}

// Russian roulette: a vertex is shaded with probability q and the survivors' estimates divided by q.
// q is constant, the path throughput's largest channel, or the vertex's largest albedo, clamped to
// [q_min, q_max] with q_max < 1 so no path is certain to go on. An optional safety cap on the depth
// ends the rest: each cap hit is truncation bias and is counted. Its keys, shared by every algorithm but v0:
//
// | key        | type                               | default    | meaning                                      |
// |------------|------------------------------------|------------|----------------------------------------------|
// | rr         | "constant", "throughput", "albedo" | throughput | how the roulette probability q is chosen     |
// | q          | number in (0, 1)                   | 0.8        | q for rr = constant                          |
// | q_min      | number in (0, q_max]               | 0.05       | lower clamp of q                             |
// | q_max      | number in [0, 1)                   | 0.95       | upper clamp of q (bounded away from 1)       |
// | max_depth  | integer >= 1                       | 10000      | safety cap; each hit is counted (it is bias) |
//
// v1.1 and guided also take rr = "adrrs" and "ears", a q (or splitting factor) learnt in iterations
// (splitting.h, with its own keys); survive() then plays throughput roulette.
struct Roulette {
  enum class Mode { Constant, Throughput, Albedo, Adrrs, Ears };
  Mode mode = Mode::Throughput;
  double q = 0.8, q_min = 0.05, q_max = 0.95;
  int max_depth = 10000;

  // max_depth defaults to and is bounded by the given values (bdpt keeps its subpaths in fixed arrays).
  // learnt: whether "adrrs" and "ears" are accepted.
  static Roulette read(JsonReader& r, int default_max_depth = 10000, int largest_max_depth = 100000,
                       bool learnt = false);
  bool learnt() const { return mode == Mode::Adrrs || mode == Mode::Ears; }
  json describe() const;
  // Returns q when the vertex at `depth` (0 = camera hit) is to be shaded, nullopt when the path ends.
  std::optional<float> survive(PathContext& ctx, int depth, const Color& beta, const Material& m) const;
};

inline std::optional<float> Roulette::survive(PathContext& ctx, int depth, const Color& beta, const Material& m) const {
  if (depth >= max_depth) {
    ++ctx.counters.depth_cap_hits;
    return std::nullopt;
  }
  double p = q;
  if (mode == Mode::Throughput || learnt())
    p = std::clamp(static_cast<double>(beta.maxCoeff()), q_min, q_max);
  else if (mode == Mode::Albedo)
    p = std::clamp(static_cast<double>(m.albedo().maxCoeff()), q_min, q_max);
  if (ctx.sampler.next_1d() >= p) {
    ++ctx.counters.rr_terminations;
    return std::nullopt;
  }
  return static_cast<float>(p);
}

// The parameter sets of the algorithms: RouletteParams (the roulette's keys), DirectParams (with
// light_sampling and light_selection) and MisParams (with those and heuristic):
//
// | key             | type                        | default | meaning                                               |
// |-----------------|-----------------------------|---------|-------------------------------------------------------|
// | light_sampling  | "area" or "solid_angle"     | area    | triangle lights: uniform in area or in solid angle    |
// | light_selection | "uniform", "power" or "bvh" | power   | how a luminaire sample chooses its light (lights.h)    |
// | heuristic       | "balance" or "power"        | balance | MIS weighting of the luminaire and BRDF direct-light rays |
struct RouletteParams {
  Roulette rr;
  static RouletteParams read(JsonReader& r) { return {Roulette::read(r)}; }
  json describe() const { return rr.describe(); }
};
// light_sampling and light_selection; describe() leaves light_selection out at its default unless every_key
// (Algorithm::parameters: earlier runs keep their fingerprints).
LightStrategy read_light_strategy(JsonReader& r);
void describe(const LightStrategy& s, json& j, bool every_key);
struct DirectParams {
  Roulette rr;
  LightStrategy light = {};
  static DirectParams read(JsonReader& r) { return {Roulette::read(r), read_light_strategy(r)}; }
  json describe(bool every_key = false) const {
    json j = rr.describe();
    algorithms::describe(light, j, every_key);
    return j;
  }
};
struct MisParams {
  Roulette rr;
  Heuristic heuristic = Heuristic::Balance;
  LightStrategy light = {};
  static MisParams read(JsonReader& r, bool learnt_rr = false) {
    return {Roulette::read(r, 10000, 100000, learnt_rr), read_heuristic(r), read_light_strategy(r)};
  }
  json describe(bool every_key = false) const {
    json j = rr.describe();
    j["heuristic"] = to_string(heuristic);
    algorithms::describe(light, j, every_key);
    return j;
  }
};

// The recursion of v0.5 and v0.75, which differ only in how they draw directions (`sample` is
// sample_projected_solid_angle or sample_brdf):
//   L(ray)  = Le(x) + [xi < q] L_r(x) / q        at the hit x of a traced ray (q < 1: no depth cap needed)
//   L_r(x)  = f(wi) cos / p(wi) L(x, wi)          one recursive sample, wi ~ p
template <typename SampleDirection>
Color roulette_ray_radiance_est(PathContext& ctx, const Roulette& rr, SampleDirection sample,
                                const std::optional<SurfaceHit>& x, const Vec3& d, int depth, const Color& beta) {
  const Color Le = emitted_toward(ctx.scene, x, d);
  if (!x) return Le;
  const auto q = rr.survive(ctx, depth, beta, ctx.scene.material(*x));
  if (!q) return Le;
  const ShadingPoint xs = make_shading_point(ctx.scene, *x, -d);  // only for the survivors
  // L_r(x) / q, with the reflected sample inline.
  ++ctx.counters.bounces;
  const auto s = sample(ctx, xs);
  if (!s) return Le;
  const auto y = trace_indirect(ctx, ctx.scene.spawn_ray(xs.hit, s->wi));
  const float inv_q = 1.0f / *q;
  const Color beta_y = beta * inv_q * s->weight;
  return Le + s->weight * inv_q * roulette_ray_radiance_est(ctx, rr, sample, y, s->wi, depth + 1, beta_y);
}

// The camera ray of the v1.x algorithms: L = Le(x) + L_r(x), the first hit always shaded.
template <typename Reflected>
Color first_hit_radiance(PathContext& ctx, const CameraSample& camera, Reflected reflected_radiance_est) {
  const auto& x = camera_hit(ctx, camera);
  const Vec3& d = camera.ray.d;
  const Color Le = emitted_toward(ctx.scene, x, d);
  if (!x) return Le;
  return Le + reflected_radiance_est(make_shading_point(ctx.scene, *x, -d), 0, Color::Ones());
}

// The indirect term of the v1.x algorithms: the reflected radiance at the point y that a B ray (direction
// sample b from a vertex at `depth`) hit, shaded with the roulette's probability q and divided by it:
//   f cos / p_B [xi < q] L_r(y) / q.
template <typename Reflected>
Color roulette_indirect(PathContext& ctx, const Roulette& rr, const DirectionSample& b,
                        const std::optional<SurfaceHit>& y, int depth, const Color& beta,
                        Reflected reflected_radiance_est) {
  if (!y) return Color::Zero();
  const Color beta_y = beta * b.weight;
  const auto q = rr.survive(ctx, depth + 1, beta_y, ctx.scene.material(*y));
  if (!q) return Color::Zero();
  const ShadingPoint ys = make_shading_point(ctx.scene, *y, -b.wi);  // only for the survivors
  const float inv_q = 1.0f / *q;
  return b.weight * inv_q * reflected_radiance_est(ys, depth + 1, beta_y * inv_q);
}

// An algorithm configured by one Params value (each algorithm's Params::read reads it from the JSON): holds it
// and reports it, describe() as Params::describe() (the keys an experiment's manifest records) and parameters()
// as Params::describe(every_key = true) where Params takes that argument (`pathlab algorithms --params`).
template <typename P>
class ParamsAlgorithm : public Algorithm {
 public:
  using Params = P;
  explicit ParamsAlgorithm(Params p) : m_p(std::move(p)) {}
  json describe() const override { return m_p.describe(); }
  json parameters() const override {
    if constexpr (requires(const Params& q) { q.describe(true); })
      return m_p.describe(/*every_key=*/true);
    else
      return m_p.describe();
  }

 protected:
  Params m_p;
};

// The class of v0.5 and v0.75: Params, describe() and radiance() as the roulette recursion
// (roulette_ray_radiance_est) with directions from `Sample`; each algorithm's file names its Sample and
// traits.
template <std::optional<DirectionSample> (*Sample)(PathContext&, const ShadingPoint&)>
class RouletteRecursion : public ParamsAlgorithm<RouletteParams> {
 public:
  using ParamsAlgorithm::ParamsAlgorithm;
  Color radiance(const CameraSample& camera, const Scene& scene, Sampler& sampler, PathCounters& counters,
                 SampleSink&) const override {
    PathContext ctx{scene, sampler, counters};
    return roulette_ray_radiance_est(ctx, m_p.rr, Sample, camera_hit(ctx, camera), camera.ray.d, 0, Color::Ones());
  }
};

// The class of the v1.x algorithms: Params (with the light strategy), describe(), and radiance() as
// L(camera ray) = Le(x) + L_r(x) with the first hit always shaded (first_hit_radiance), L_r being the
// derived class's reflected_radiance_est(ctx, x, depth, beta).
template <typename Derived, typename ParamsT>
class FirstHitAlgorithm : public ParamsAlgorithm<ParamsT> {
 public:
  using ParamsAlgorithm<ParamsT>::ParamsAlgorithm;
  Color radiance(const CameraSample& camera, const Scene& scene, Sampler& sampler, PathCounters& counters,
                 SampleSink&) const override {
    PathContext ctx{scene, sampler, counters, this->m_p.light};
    return first_hit_radiance(ctx, camera, [&](const ShadingPoint& x, int depth, const Color& beta) {
      return static_cast<const Derived&>(*this).reflected_radiance_est(ctx, x, depth, beta);
    });
  }
};

}  // namespace pathlab::algorithms
