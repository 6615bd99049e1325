// # v1.1: direct lighting by MIS, sharing one BRDF ray with the indirect estimate
//
// At each vertex one luminaire sample L and one BRDF sample B. The light that B finds is used twice:
// its emission is the BRDF strategy's half of a two-sample MIS estimate of direct lighting, and the
// reflected light at the point it hits is the indirect estimate. Two rays per bounce (one shadow, one B).
//
// Parameters: MisParams (algorithms/common.h); with rr = "adrrs" or "ears", the learnt roulette and
// splitting of splitting.h, which makes v1.1 render in iterations like guided.
#include "common.h"
#include "splitting.h"

namespace pathlab::algorithms {

namespace {

struct V11Params : MisParams {
  std::optional<SplittingParams> splitting;  // rr adrrs or ears
  static V11Params read(JsonReader& r) {
    V11Params p{MisParams::read(r, /*learnt_rr=*/true), std::nullopt};
    p.splitting = SplittingParams::read(r, p.rr);
    return p;
  }
  json describe(bool every_key = false) const {
    json j = MisParams::describe(every_key);
    if (splitting) splitting->describe(j);
    return j;
  }
};

// The learnt roulette's state for one iteration, and its records of a tile's samples.
struct SplittingTileRecord final : TileRecord {
  SplittingRecords records;
};
class SplittingPass final : public RenderPass {
 public:
  SplittingPass(const Scene& scene, const SplittingParams& p, const PassSetup& setup, SplittingPass* previous)
      : m_state(scene, p, setup, previous ? &previous->m_state : nullptr) {}
  const SplittingState& state() const { return m_state; }
  std::unique_ptr<TileRecord> make_tile_record() const override {
    return m_state.recording() ? std::make_unique<SplittingTileRecord>() : nullptr;
  }
  void merge(TileRecord& r) override { m_state.merge(static_cast<SplittingTileRecord&>(r).records); }
  json describe() const override { return m_state.describe(); }

 private:
  SplittingState m_state;
};

}  // namespace

class V11Shared final : public FirstHitAlgorithm<V11Shared, V11Params> {
 public:
  static constexpr AlgorithmTraits kTraits{.samples_lights = true, .rung = 6};
  using FirstHitAlgorithm::FirstHitAlgorithm;

  bool learns() const { return m_p.splitting.has_value(); }
  int max_iterations() const override { return m_p.splitting ? m_p.splitting->max_iterations : 1; }

  // Reflected radiance at x toward wo, from one L sample (density p_L) and one B sample (p_B, hitting y):
  //   L_r(x) = w_L(wi_L) f cos Le / p_L  +  f cos / p_B [ w_B(wi_B) Le(y) + L_r(y) / q ]
  // with w_L + w_B = 1 for every direction (balance: w_L = p_L / (p_L + p_B)), so the emitted light is
  // counted once; the roulette shades y with probability q. After a delta bounce p_L is zero and the B
  // ray counts all emission. Unbiased (up to the safety cap's counted hits).
  Color reflected_radiance_est(PathContext& ctx, const ShadingPoint& x, int depth, const Color& beta) const {
    return shade(ctx, x, [&](const DirectionSample& b, const std::optional<SurfaceHit>& y) {
      return roulette_indirect(ctx, m_p.rr, b, y, depth, beta, [&](const ShadingPoint& ys, int d, const Color& bt) {
        return reflected_radiance_est(ctx, ys, d, bt);
      });
    });
  }

  // With a learnt roulette: L_r(x) as the mean of N estimates over n (splitting.h), each the one above with
  // the learnt choice at y in place of the roulette.
  Color split_radiance_est(PathContext& ctx, const SplittingPath& path, const ShadingPoint& x, const Vec3& d, int depth,
                           const Color& beta) const {
    return split_reflected(
        ctx, *m_p.splitting, m_p.rr, path, x.hit.p, d, x.material->is_delta(), depth, beta, [&](const Color& beta_i) {
          return shade(ctx, x, [&](const DirectionSample& b, const std::optional<SurfaceHit>& y) {
            if (!y) return Color(Color::Zero());
            const ShadingPoint ys = make_shading_point(ctx.scene, *y, -b.wi);
            return Color(b.weight * split_radiance_est(ctx, path, ys, b.wi, depth + 1, beta_i * b.weight));
          });
        });
  }

  std::unique_ptr<RenderPass> prepare(const Scene& scene, const PassSetup& setup, PathCounters&) const override {
    if (!m_p.splitting) return nullptr;
    return std::make_unique<SplittingPass>(scene, *m_p.splitting, setup, dynamic_cast<SplittingPass*>(setup.previous));
  }
  double iteration_weight(const Film* previous, std::uint32_t previous_spp, std::uint32_t spp,
                          bool last) const override {
    if (!m_p.splitting || m_p.splitting->last_only) return last || !m_p.splitting ? 1.0 : 0.0;
    return predicted_inverse_variance_weight(previous, previous_spp, spp, last);
  }

  Color radiance(const CameraSample& camera, const Scene& scene, Sampler& sampler, PathCounters& counters,
                 SampleSink& sink) const override {
    if (!m_p.splitting) return FirstHitAlgorithm::radiance(camera, scene, sampler, counters, sink);
    PathContext ctx{scene, sampler, counters, m_p.light};
    const auto* pass = static_cast<const SplittingPass*>(camera.pass);
    const SplittingPath path = splitting_path(
        *m_p.splitting, pass ? &pass->state() : nullptr,
        camera.record ? &static_cast<SplittingTileRecord*>(camera.record)->records : nullptr, camera.pixel);
    const std::uint64_t before = estimate_cost(counters);
    const auto& hit = camera_hit(ctx, camera);
    const Vec3& d = camera.ray.d;
    Color L = emitted_toward(scene, hit, d);
    if (hit) L += split_radiance_est(ctx, path, make_shading_point(scene, *hit, -d), d, 0, Color::Ones());
    record_sample(path, camera.pixel, L, 1 + estimate_cost(counters) - before);
    return L;
  }

 private:
  // The estimate at x but the light reflected at y: the luminaire sample, the B ray, and B's emission, plus
  // indirect(b, y), the B sample's f cos / p_B times L_r(y) as the caller estimates it.
  template <typename Indirect>
  Color shade(PathContext& ctx, const ShadingPoint& x, Indirect indirect) const {
    ++ctx.counters.bounces;
    Color L = Color::Zero();
    const auto ls = draw_direct_light(ctx, x);
    const auto b = sample_brdf(ctx, x);
    if (ls && unoccluded(ctx, *ls)) L += ls->value * mis_weight(ls->pdf_light, ls->pdf_brdf, m_p.heuristic);
    if (!b) return L;
    const auto y = trace_indirect(ctx, ctx.scene.spawn_ray(x.hit, b->wi));
    const EmissionFound e = emission_found(ctx, x, y, b->wi);
    if (!is_black(e.Le)) L += b->weight * e.Le * (b->delta ? 1.0f : mis_weight(b->pdf, e.pdf_light, m_p.heuristic));
    return L + indirect(*b, y);
  }
};

PATHLAB_REGISTER_ALGORITHM(V11Shared, "v1.1",
                           "direct lighting by MIS (L + B, balance heuristic) sharing the B ray with the indirect "
                           "estimate: 2 rays per bounce");

}  // namespace pathlab::algorithms
