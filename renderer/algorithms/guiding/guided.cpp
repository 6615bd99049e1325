// # guided: v1.1 with path guiding (Müller, Gross and Novák 2017, "Practical Path Guiding for Efficient
// Light-Transport Simulation")
//
// v1.1's estimator (one luminaire sample L and one direction sample B per bounce, B's emission MIS-weighted
// against L, the light reflected where B lands its indirect estimate), with B drawn from a one-sample
// mixture of the BRDF and a learnt density of incident radiance:
//   p_B(wi) = a p_f(wi) + (1 - a) p_g(wi),   a = brdf_probability (or its leaf's learnt fraction),
//   weight f cos / p_B,
// the one-sample balance heuristic of the two strategies (the discrete choice reuses the first value of
// B's 2D sample). p_B replaces the BRDF density in the MIS weights of L and B, so emission is still counted
// once. p_g is the D-tree of the spatial leaf that holds the vertex (sd_tree.h); at a delta vertex B is
// the BRDF's.
//
// Learning. A render call runs in iterations of 1, 1, 2, 4, ... samples per pixel (render.h). Iteration k
// draws from the tree built from iteration k-1's records and records, at each non-delta vertex, the
// estimate of the incident radiance along B over its density, (Le(y) + L_r(y) / q) / p_B, in the recording
// D-tree of its leaf. Between iterations each leaf that recorded more than c sqrt(n) samples (n: the
// iteration's spp, c = spatial_threshold) splits, and each leaf's recorded D-tree becomes its sampling one,
// refined where a quadrant holds more than rho of its energy into the tree that records the next iteration
// (SDTree::rebuild). The trees' memory stays within max_memory_mb.
//
// Unbiasedness and variance. Given the tree it is drawn from (a function of earlier iterations only), an
// iteration's samples are independent, and unbiased since a > 0 keeps p_B > 0 wherever f cos > 0. So each
// sample's error has mean zero given every earlier sample: the errors are uncorrelated (martingale
// differences), within a pixel and across pixels, although not independent. Each iteration's pixel mean and
// its variance of the mean s^2 / n are therefore unbiased, and so is any combination with weights fixed
// before each iteration's own samples, whose variance is sum_k w_k^2 V_k. combine = "last" (the default, as
// Müller et al. 2017 render: the last iteration alone, at least half the samples) is exactly unbiased.
// combine = "inverse_variance" (after Müller 2019, "Practical path guiding in production") weighs iteration
// k by 1 / V^_k, the variance of the mean predicted from the previous iteration, V_{k-1} n_{k-1} / n_k,
// since an iteration's own V_k comes from its samples and correlates with its image (weighing by it biased
// the furnace's mean by z = -3.4 over 24 seeds). The normalisation by sum_k w_k still sees later
// iterations' weights, so it is unbiased to that second-order term (tests/renderer/algorithms/
// guided_test.cpp measures both on the furnace over 64 seeds). The first iteration, and one after an
// iteration of one sample per pixel (no variance estimate), weigh 0. It is not the default: its early
// iterations draw from coarse guides, whose heavy tails (below) their few samples rarely show, so a
// pixel's combined variance is too often underestimated for a per-pixel z-test against v1.1 to hold.
//
// Finite variance needs the second moment of a bounce's weight, E[(f cos / p_B)^2], below the roulette's
// q_max (0.95), or long paths' contributions grow without bound. Where the learnt density is uniform (a
// closed diffuse furnace of albedo A, whose incident radiance is the same in every direction), it is
//   2 A^2 int_0^1 mu^2 / (a mu + (1 - a) / 4) d mu = 1.40 A^2 for a = 0.5 (1.06 A^2 for 0.9, A^2 for the BRDF),
// so such a furnace has finite variance for A < 0.82 only with the default, and for A < 0.97 with a = 0.99.
//
// That bound is why trusting the guide more made the variance worse (a smaller a): a bounce's weight
// f cos / p_B reaches albedo / a wherever the guide has no mass, so for a Lambertian surface of albedo A
// under a guide concentrated in a small solid angle, E[w^2] is about A^2 / a: 1.2 at a = 0.5 and 3 at a = 0.2
// for the box's A of 0.78, above q_max. Throughput roulette then keeps the boosted paths (q is capped at
// q_max) and their weights compound bounce after bounce: a heavy tail of rare, very bright samples, while the
// typical pixel's variance falls (cornell-door, CHANGELOG.md). splitting = "weight_window" keeps a path's
// throughput within the window: where a bounce lifts its largest channel to b > 1, the path goes on as n
// copies, n = floor(b) or floor(b) + 1 (with probability b - floor(b); at most 8), each carrying beta / n,
// and the mean of their estimates of L_r(y) replaces the single one (unbiased for any n >= 1; the choice of n
// takes the roulette's sample). Expected copies multiply by E[w] = A per bounce: the cost of a path of the
// BRDF's throughput. No roulette at a split vertex. results/guiding-trust measures a against splitting.
//
// Parameters (besides v1.1's rr, heuristic, light_sampling and light_selection):
//
// | key               | type                            | default          | meaning                                   |
// |-------------------|---------------------------------|------------------|-------------------------------------------|
// | brdf_probability  | number in (0, 1)                | 0.5              | a: the mixture's probability of the BRDF  |
// | rho               | number in (0, 1]                | 0.01             | D-tree refinement: energy share to split  |
// | spatial_threshold | number > 0                      | 12000            | c: a leaf splits past c sqrt(spp) records |
// | max_iterations    | integer in [1, 32]              | 16               | iterations per render call, at most       |
// | max_memory_mb     | number in [0.01, 65536]         | 64               | bound on the SD-tree's memory             |
// | combine           | "last" or "inverse_variance"    | last             | how the iterations' images combine        |
// | splitting         | "none", "weight_window", "adrrs", "adrrs_split" | none | split paths whose throughput exceeds 1, or by ADRRS (below) |
// | next_event        | true or false                   | true             | false: no luminaire sample, B alone (tests) |
// | learn_brdf_probability | true or false              | true             | a per spatial leaf, learnt (below)        |
// | fraction_loss     | "kl" or "variance"              | kl               | what the learnt a minimises (below)       |
// | spatial_filter    | "nearest" or "stochastic_box"   | nearest          | records to the vertex's leaf or a jittered one |
// | directional_filter | "nearest" or "box"             | nearest          | a record into its D-tree cell or a box    |
// | rr                | also "adrrs" or "ears"          | throughput       | learnt roulette and splitting (splitting.h; its keys but combine and max_iterations, which are these) |
//
// learn_brdf_probability: each spatial leaf learns its a from its records (Müller 2019; FractionOptimizer,
// sd_tree.h), starting from brdf_probability; an iteration samples with the fractions its predecessor's
// records left, so that, as for the tree, its samples are independent given the earlier iterations.
// fraction_loss "variance" minimises the second moment instead of the KL divergence (the gradient's F / p
// squared, as the authors' code offers). spatial_filter and directional_filter are the same paper's
// stochastic box filter in space (jittered_leaf) and box filter over directions (DTree::record_box).
// Defaults, from a pilot at 64 x 64, 1024 spp, 4 seeds, spatial_threshold 1000, on cornell-small-light,
// cornell-glossy and cornell-sky (not the confirmatory scenes), the variance per sample of the last
// iteration against fixed a = 0.5: learnt KL -4%, -37%, -6% (variance loss -3%, -39%, -6%); both filters
// +2%, -5%, +8%; learnt and both filters -5%, -34%, -3%. So the fraction is learnt (the KL), filters off.
#include <bit>
#include <cmath>

#include "../../rng.h"
#include "../common.h"
#include "../splitting.h"
#include "guided_params.h"
#include "guided_pass.h"
#include "quadtree.h"
#include "sd_tree.h"

namespace pathlab::algorithms {

using guided_detail::GuidedParams;
using guided_detail::GuidedPass;
using guided_detail::GuideRecords;
using guided_detail::PassOptions;
using guiding::DTreeDensity;
using guiding::SDTree;
using guiding::quadtree::kBelowOne;

class Guided final : public ParamsAlgorithm<GuidedParams> {
 public:
  static constexpr AlgorithmTraits kTraits{.samples_lights = true, .learns = true};
  using ParamsAlgorithm::ParamsAlgorithm;

  int max_iterations() const override { return m_p.max_iterations; }

  std::unique_ptr<RenderPass> prepare(const Scene& scene, const PassSetup& setup, PathCounters&) const override {
    const auto max_bytes = static_cast<std::size_t>(m_p.max_memory_mb * 1024.0 * 1024.0);
    auto* previous = dynamic_cast<GuidedPass*>(setup.previous);
    const auto a = static_cast<float>(m_p.brdf_probability);
    const PassOptions options{m_p.learn_fraction, m_p.box_directions, m_p.adrrs()};
    std::optional<SplittingState> split;
    if (m_p.learnt_rr) split.emplace(scene, *m_p.learnt_rr, setup, previous ? previous->split() : nullptr);
    if (!previous)
      return std::make_unique<GuidedPass>(SDTree(scene.center(), scene.radius(), a), !setup.last, options, setup.spp, 0,
                                          setup.film_pixels, nullptr, std::move(split));
    const double threshold = m_p.spatial_threshold * std::sqrt(static_cast<double>(previous->spp()));
    SDTree tree = previous->take_tree();
    tree.rebuild(m_p.rho, threshold, max_bytes, m_p.learn_fraction);
    return std::make_unique<GuidedPass>(std::move(tree), !setup.last, options, setup.spp, previous->peak_bytes(),
                                        setup.film_pixels, previous, std::move(split));
  }

  // The last iteration alone, or 1 / V^_k predicted from the previous iteration (inverse_variance); see the
  // header.
  double iteration_weight(const Film* previous, std::uint32_t previous_spp, std::uint32_t spp,
                          bool last) const override {
    if (m_p.last_only) return last ? 1.0 : 0.0;
    return predicted_inverse_variance_weight(previous, previous_spp, spp, last);
  }

  Color radiance(const CameraSample& camera, const Scene& scene, Sampler& sampler, PathCounters& counters,
                 SampleSink&) const override {
    PathContext ctx{scene, sampler, counters, m_p.mis.light};
    const auto* pass = static_cast<const GuidedPass*>(camera.pass);
    auto* records = static_cast<GuideRecords*>(camera.record);
    Guide guide{
        pass ? &pass->tree() : nullptr, records, pass && m_p.adrrs() ? pass->pixel_estimate(camera.pixel) : 0.0f, {}};
    if (m_p.learnt_rr)
      guide.split = splitting_path(*m_p.learnt_rr, pass ? pass->split() : nullptr, records ? &records->split : nullptr,
                                   camera.pixel);
    const std::uint64_t before = estimate_cost(counters);
    const Color L = first_hit_radiance(ctx, camera, [&](const ShadingPoint& x, int depth, const Color& beta) {
      if (!m_p.learnt_rr) return reflected_radiance_est(ctx, guide, x, depth, beta);
      // The first hit's L_r, split or rouletted as the learnt roulette decides (splitting.h).
      return split_reflected(ctx, *m_p.learnt_rr, m_p.mis.rr, guide.split, x.hit.p, camera.ray.d,
                             x.material->is_delta(), depth, beta,
                             [&](const Color& b) { return reflected_radiance_est(ctx, guide, x, depth, b); });
    });
    if (guide.records && m_p.adrrs() && std::isfinite(luminance(L)))
      guide.records->pixels.push_back({static_cast<std::uint32_t>(camera.pixel), luminance(L)});
    if (m_p.learnt_rr) record_sample(guide.split, camera.pixel, L, 1 + estimate_cost(counters) - before);
    return L;
  }

 private:
  // The tree to sample (null: none trained, p_g uniform) and the tile's records (null: none kept).
  struct Guide {
    const SDTree* tree;
    GuideRecords* records;
    float pixel_estimate;  // splitting = "adrrs": the pixel's value so far (0: unknown)
    SplittingPath split;   // rr = "adrrs" or "ears"
  };

  static constexpr int kMaxSplit = 8;

  // A vertex's spatial leaf and the extent of its cell (the extent only for the spatial box filter).
  struct Located {
    std::uint32_t leaf = 0;
    Vec3 extent = Vec3::Zero();
  };
  Located locate(const Guide& guide, const Vec3& p) const {
    Located at;
    if (guide.tree) at.leaf = guide.tree->leaf_of(p, m_p.box_space ? &at.extent : nullptr);
    return at;
  }

  // How the path goes on from the vertex y that B reached with throughput beta: as `copies` paths of
  // beta / copies whose estimates are averaged, or as one with probability `survival` carrying
  // beta / survival (0: it ends). Every choice keeps each estimate's expectation.
  // With a learnt roulette, N copies of survival n / N: each carries beta / n and the estimate is their sum
  // over n (splitting.h); `training` is where their estimates are recorded.
  struct Continuation {
    int copies = 1;
    float survival = 0.0f;
    std::optional<std::uint32_t> training = std::nullopt;
  };
  Continuation continuation(PathContext& ctx, const Guide& guide, const SurfaceHit& y, const Vec3& d, const Color& beta,
                            int depth, std::optional<Located>& at_y) const {
    if (m_p.learnt_rr) return learnt_continuation(ctx, guide, y, d, beta, depth);
    if (m_p.adrrs())
      if (const auto c = adrrs_decision(ctx, guide, y, beta, depth, at_y)) return *c;
    // Past the weight window (splitting = "weight_window"; header): n = floor(b) or floor(b) + 1 copies.
    const float boost = beta.maxCoeff();
    if (m_p.splitting == GuidedParams::Splitting::WeightWindow && boost > 1.0f && depth + 1 < m_p.mis.rr.max_depth) {
      const float whole = std::floor(boost);
      return {std::clamp(static_cast<int>(whole) + (ctx.sampler.next_1d() < boost - whole ? 1 : 0), 1, kMaxSplit),
              1.0f};
    }
    const auto q = m_p.mis.rr.survive(ctx, depth + 1, beta, ctx.scene.material(y));
    return {1, q ? *q : 0.0f};
  }

  Continuation learnt_continuation(PathContext& ctx, const Guide& guide, const SurfaceHit& y, const Vec3& d,
                                   const Color& beta, int depth) const {
    if (depth + 1 >= m_p.mis.rr.max_depth) {
      ++ctx.counters.depth_cap_hits;
      return {1, 0.0f};
    }
    std::optional<SplittingCache::Lookup> at;
    if (guide.split.state) at = guide.split.state->cache().lookup(y.p, d);
    const float n = splitting_factor(*m_p.learnt_rr, m_p.mis.rr, guide.split, at ? &*at : nullptr, depth + 1, beta,
                                     ctx.scene.material(y).is_delta());
    const int copies = split_count(n, ctx.sampler.next_1d());
    if (copies == 0) {
      ++ctx.counters.rr_terminations;
      return {1, 0.0f};
    }
    return {copies, n / static_cast<float>(copies), at ? std::optional(at->training) : std::nullopt};
  }

  // ADRRS (Vorba and Křivánek 2016, "Adjoint-Driven Russian Roulette and Splitting in Light Transport
  // Simulation"): at the vertex y that B reached with throughput beta, the expected contribution of going on
  // is about beta A(y), A(y) the adjoint, here the mean luminance of L_r estimated at the vertices of y's
  // leaf in earlier iterations. The weight window in throughput is centred on C = I / A(y), I the pixel's
  // value so far: [2 C / (1 + s), 2 s C / (1 + s)], s = 5. Above it the path splits into about beta / C copies
  // of beta / n (n = floor or floor + 1 by the roulette's sample, at most kMaxSplit); below it, it survives
  // with probability beta / C and carries C; within it, it goes on. Unbiased for any window: the copies'
  // mean and the survivor's 1 / q keep every estimate's expectation (the window is from earlier iterations).
  // nullopt where I or A(y) is unknown: throughput roulette decides; y's leaf is left in at_y. "adrrs_split"
  // leaves the roulette below the window to throughput's (whose survivors do not carry C, fireflies where
  // A(y) underestimates L_r: results/guiding-trust/README.md).
  std::optional<Continuation> adrrs_decision(PathContext& ctx, const Guide& guide, const SurfaceHit& y,
                                             const Color& beta, int depth, std::optional<Located>& at_y) const {
    if (!guide.tree || !(guide.pixel_estimate > 0.0f)) return std::nullopt;
    at_y = locate(guide, y.p);
    const float adjoint = guide.tree->leaf(at_y->leaf).adjoint;
    if (!(adjoint > 0.0f)) return std::nullopt;
    if (depth + 1 >= m_p.mis.rr.max_depth) return Continuation{1, 0.0f};
    constexpr float kRatio = 5.0f;
    const float centre = guide.pixel_estimate / adjoint, lo = 2.0f * centre / (1.0f + kRatio), hi = kRatio * lo;
    const float b = luminance(beta);
    const float xi = ctx.sampler.next_1d();
    if (b > hi) {
      const float r = b / centre, whole = std::floor(r);
      return Continuation{std::clamp(static_cast<int>(whole) + (xi < r - whole ? 1 : 0), 1, kMaxSplit), 1.0f};
    }
    if (b < lo) {
      if (m_p.splitting == GuidedParams::Splitting::AdrrsSplit) return std::nullopt;
      const float q = b / centre;
      return Continuation{1, xi < q ? q : 0.0f};
    }
    return Continuation{1, 1.0f};
  }

  // The stochastic spatial box filter (Müller 2019): a record goes to the leaf of a point drawn uniformly
  // in a box as large as the cell of the vertex's leaf, centred on the vertex. Its three uniforms come from
  // a hash of the vertex and the direction, not from the sampler, whose dimensions stay those of the
  // unfiltered guide.
  static std::uint32_t jittered_leaf(const SDTree& tree, const Vec3& p, const Vec3& extent, const Vec2& u) {
    const auto bits = [](float f) { return static_cast<std::uint64_t>(std::bit_cast<std::uint32_t>(f)); };
    std::uint64_t h = hash_key(bits(p.x()) << 32 | bits(p.y()), bits(p.z()) << 32 | bits(u.x()), bits(u.y()));
    Vec3 offset;
    for (int k = 0; k < 3; ++k) {
      h = mix64(h);
      offset[k] = (to_unit_float(static_cast<std::uint32_t>(h >> 32)) - 0.5f) * extent[k];
    }
    return tree.leaf_of(p + offset);
  }

  // B, its direction on the guide's square (what its record is keyed by) and the mixture's two densities
  // there, per unit solid angle.
  struct MixtureSample {
    DirectionSample b;
    Vec2 u;
    float p_f = 0.0f, p_g = 0.0f;
  };

  // B from the mixture a p_f + (1 - a) p_g (header) by the 2D sample the caller drew; at a delta vertex
  // (none drawn) the BRDF's own sample. A direction the guide draws takes its cell's density.
  std::optional<MixtureSample> sample_mixture(PathContext& ctx, const ShadingPoint& x, const DTreeDensity* g, float a,
                                              const Vec2* u) const {
    if (!u) {
      const auto b = sample_brdf(ctx, x);
      return b ? std::optional(MixtureSample{*b, Vec2::Zero()}) : std::nullopt;
    }
    Vec3 wi, wi_local;
    Vec2 square;
    float p_g, p_f;
    Color f_cos;  // f cos theta_i
    if (u->x() < a) {
      // The BRDF's sample carries its density and f cos / p_f: neither is evaluated again.
      const auto bs = bsdf_sample(*x.material, x.wo_local, Vec2(std::min(u->x() / a, kBelowOne), u->y()));
      if (!bs) return std::nullopt;
      wi_local = bs->wi;
      if (!(wi_local.z() > 0.0f)) return std::nullopt;
      wi = x.frame.to_world(wi_local);
      square = guiding::direction_to_square(wi);
      p_g = g ? g->pdf(square) : 1.0f;
      p_f = bs->pdf;
      f_cos = bs->weight * bs->pdf;
    } else {
      const Vec2 v(std::min((u->x() - a) / (1.0f - a), kBelowOne), u->y());
      p_g = 1.0f;
      square = g ? g->sample(v, &p_g) : v;
      wi = guiding::square_to_direction(square);
      wi_local = x.frame.to_local(wi);
      if (!(wi_local.z() > 0.0f)) return std::nullopt;
      p_f = bsdf_pdf(*x.material, x.wo_local, wi_local);
      f_cos = bsdf_eval(*x.material, x.wo_local, wi_local) * wi_local.z();
    }
    p_g *= guiding::kInvFourPi;
    const float p = a * p_f + (1.0f - a) * p_g;
    if (!(p > 0.0f)) return std::nullopt;
    return MixtureSample{{wi, f_cos / p, p, false}, square, p_f, p_g};
  }

  // L's estimate at x, MIS-weighted against B's mixture whose 2D sample is u (none at a delta vertex).
  // What B and L's weight read of the guide is prefetched first: the shadow ray hides the misses.
  Color light_estimate(PathContext& ctx, const std::optional<DirectLightSample>& ls, const DTreeDensity* g, float a,
                       const Vec2* u) const {
    const Vec2 ls_square = ls && g ? guiding::direction_to_square(ls->wi) : Vec2::Zero();
    if (g) {
      if (u && u->x() >= a) g->prefetch_sample((u->x() - a) / (1.0f - a));
      if (ls) g->prefetch_pdf(ls_square);
    }
    if (!ls || !unoccluded(ctx, *ls)) return Color::Zero();
    const float p_g = (g ? g->pdf(ls_square) : 1.0f) * guiding::kInvFourPi;
    return ls->value * mis_weight(ls->pdf_light, a * ls->pdf_brdf + (1.0f - a) * p_g, m_p.mis.heuristic);
  }

  // v1.1's reflected radiance at x (v1_1_shared.cpp) with B from the mixture, recording B's incident
  // radiance estimate (header).
  Color reflected_radiance_est(PathContext& ctx, const Guide& guide, const ShadingPoint& x, int depth,
                               const Color& beta, std::optional<Located> located = std::nullopt) const {
    ++ctx.counters.bounces;
    if (!located) located = locate(guide, x.hit.p);
    const auto [leaf, extent] = *located;
    const DTreeDensity* g = guide.tree ? &guide.tree->leaf(leaf).sampling : nullptr;
    const float a = guide.tree ? guide.tree->leaf(leaf).brdf_fraction : static_cast<float>(m_p.brdf_probability);
    const auto ls = m_p.next_event ? draw_direct_light(ctx, x) : std::nullopt;
    const bool delta = x.material->is_delta();
    const Vec2 u = delta ? Vec2::Zero() : ctx.sampler.next_2d();  // B's, after L's (a delta BRDF draws its own)
    Color L = light_estimate(ctx, ls, g, a, delta ? nullptr : &u);
    const auto mixture = sample_mixture(ctx, x, g, a, delta ? nullptr : &u);
    if (!mixture) return L;
    const DirectionSample* b = &mixture->b;
    const auto y = trace_indirect(ctx, ctx.scene.spawn_ray(x.hit, b->wi));
    const EmissionFound e = emission_found(ctx, x, y, b->wi);
    // Without the luminaire sample (next_event false) B counts its emission alone, weight 1.
    const bool weighed = !b->delta && m_p.next_event;
    const float w_e = weighed ? mis_weight(b->pdf, e.pdf_light, m_p.mis.heuristic) : 1.0f;
    if (!is_black(e.Le)) L += b->weight * e.Le * w_e;
    // L_r(y) as the continuation chosen at y goes on: the mean of its copies' estimates, or one estimate over
    // its survival probability, else 0.
    Color reflected = Color::Zero();
    if (y) {
      const Color beta_y = beta * b->weight;
      std::optional<Located> at_y;  // y's leaf, when ADRRS looked it up
      const Continuation next = continuation(ctx, guide, *y, b->wi, beta_y, depth, at_y);
      if (next.survival > 0.0f) {
        const ShadingPoint ys = make_shading_point(ctx.scene, *y, -b->wi);
        const float n = static_cast<float>(next.copies), inv_q = 1.0f / next.survival;
        for (int i = 0; i < next.copies; ++i) {
          const std::uint64_t before = estimate_cost(ctx.counters);
          const Color lr = reflected_radiance_est(ctx, guide, ys, depth + 1, beta_y * inv_q / n, at_y);
          reflected += lr;
          if (next.training && guide.split.records && is_finite(lr))
            guide.split.records->add(*next.training, lr, static_cast<float>(estimate_cost(ctx.counters) - before));
        }
        reflected = reflected * inv_q / n;
      }
    }
    if (guide.records && !b->delta) {
      const float value = luminance(e.Le + reflected) / b->pdf;
      // The KL gradient for the leaf's fraction (sd_tree.h), F / p being B's contribution estimate.
      const float contribution = luminance(b->weight * (w_e * e.Le + reflected));
      const float gradient = m_p.learn_fraction ? -(m_p.variance_loss ? contribution * contribution : contribution) *
                                                      (mixture->p_f - mixture->p_g) * a * (1.0f - a) / b->pdf
                                                : 0.0f;
      if (std::isfinite(value))
        guide.records->entries.push_back(
            {m_p.box_space ? jittered_leaf(*guide.tree, x.hit.p, extent, mixture->u) : leaf, mixture->u, value,
             std::isfinite(gradient) ? gradient : 0.0f, luminance(L + b->weight * reflected)});
    }
    return L + b->weight * reflected;
  }
};

PATHLAB_REGISTER_ALGORITHM(Guided, "guided",
                           "v1.1 with BRDF-ray directions from a one-sample mixture of the BRDF and an SD-tree of "
                           "incident radiance learnt in iterations (practical path guiding)");

}  // namespace pathlab::algorithms
