// # Learnt Russian roulette and splitting: ADRRS and EARS (rr = "adrrs", rr = "ears")
//
// At a vertex x reached with throughput beta, the path's estimate of the light reflected at x, L_r(x), is
//   (1 / n) sum_{i < N} L_r^(i)(x),   N = floor(n + xi), xi uniform, so E[N] = n,
// N independent estimates (each one luminaire sample, one B ray and the recursion below it). For any n > 0
// fixed before the estimates its expectation is E[N] E[L_r] / n = L_r: n < 1 is Russian roulette (the
// estimate survives with probability n and carries 1 / n), n > 1 splitting. The method picks n from a cache
// learnt in earlier iterations (SplittingCache, below), so each iteration is unbiased given the earlier ones:
//  - adrrs (Vorba and Křivánek 2016, "Adjoint-Driven Russian Roulette and Splitting in Light Transport
//    Simulation"): the expected contribution of x's reflected light relative to the pixel's value,
//      s = mean_c T_c Lr~_c(x),   T = beta / (I + 0.01),
//    Lr~ the cache's mean of L_r at x, I the learnt pixel estimate. s is kept within the weight window
//    [2 / (1 + 5), 5 * 2 / (1 + 5)] = [1/3, 5/3] around 1: n = 3 s below it, 3 s / 5 above it, 1 within.
//  - ears (Rath, Grittmann, Herholz, Weier and Slusallek 2022, "EARS: Efficiency-Aware Russian Roulette and
//    Splitting"): the n that maximises the efficiency, 1 / (variance x cost), of the pixel estimate in relative
//    error (their eq. 14):
//      n = sqrt(mean_c T_c^2 M_c(x) / C(x)) sqrt(C_I / V_I),
//    M the second moment of L_r(x) (for roulette) or its variance (for splitting), C(x) the cost of one L_r(x)
//    estimate, C_I and V_I the image's cost and relative squared error per sample (the largest 10 left out).
//    Where the variance's n splits and the second moment's does too, the variance's is taken; where they
//    disagree, n = 1; otherwise the second moment's (the authors' rule).
// Both clamp n to [split_min, split_max] (the paper's 0.05 and 20) and decide at non-delta vertices from
// depth rr_depth on (0: the camera's hit; the authors use their first vertex for ears and their second for
// adrrs); a vertex below rr_depth is shaded once. At a delta vertex, where the cache has no learnt bin, and in
// the first `pretraining` iterations (the authors' 3, while the cache is coarse), throughput roulette
// (common.h) decides, so those iterations are v1.1's estimator.
//
// Costs are counted, not timed, so that n is the same for any thread count: an L_r estimate costs its
// luminaire samples and B rays, a camera sample also its camera ray (the paper's model: every ray the same).
// The pixel estimate I is the mean of the pixel's training samples so far (the authors denoise it; no
// denoiser is among our dependencies, and a box filter over neighbours let a light's pixels spill into the
// pixels around them, whose paths the roulette then cut).
//
// The error minimised. ears by default minimises the image's mean squared error, the metric this testbed's
// verdicts use: T = beta and V_I the absolute squared error (the authors' "absolute throughput" variant).
// rr_error = "relative" is the paper's relative error, T = beta / (I + 0.01). Relative error asks for few
// paths under a bright pixel: a light seen directly has a small relative variance however its reflected
// light is rouletted, and in absolute terms those pixels then carried 70% of cornell-box's variance (64 x 64).
// adrrs is relative by its construction (the window is centred on the pixel's value).
//
// Keys (v1.1 and guided, besides the roulette's; only with rr "adrrs" or "ears"):
//
// | key              | type                   | default          | meaning                                         |
// |------------------|------------------------|------------------|-------------------------------------------------|
// | rr_depth         | integer in [0, 1000]   | ears 0, adrrs 1  | first depth that the learnt n decides            |
// | split_min        | number in (0, 1]       | 0.05             | lower clamp of n                                  |
// | split_max        | number in [1, 64]      | 20               | upper clamp of n                                  |
// | pretraining      | integer in [0, 31]     | 3                | first iterations with throughput roulette        |
// | rr_leaf_samples  | number >= 1            | 20000            | a cache cell splits past this many L_r estimates |
// | rr_memory_mb     | number in [0.1, 4096]  | 24               | bound on the cache's memory                       |
// | rr_error         | "absolute" or "relative" | absolute       | ears: the error minimised (below)              |
// | combine          | "inverse_variance" or "last" | inverse_variance | how the iterations' images combine (render.h) |
// | max_iterations   | integer in [1, 32]     | 16               | iterations per render call, at most              |
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <vector>

#include "common.h"

namespace pathlab::algorithms {

struct SplittingParams {
  enum class Method { Adrrs, Ears };
  Method method = Method::Ears;
  int rr_depth = 0, pretraining = 3, max_iterations = 16;
  double split_min = 0.05, split_max = 20.0, leaf_samples = 20000.0, memory_mb = 24.0;
  bool last_only = false;
  bool relative = false;  // rr_error: the error EARS minimises is relative to the pixel (adrrs: always)

  // Reads the keys when rr is learnt; rejects them otherwise. Without iteration_keys, combine and
  // max_iterations are the algorithm's own (guided's) and left alone.
  static std::optional<SplittingParams> read(JsonReader& r, const Roulette& rr, bool iteration_keys = true);
  void describe(json& j, bool iteration_keys = true) const;
};

// The cache of L_r's moments and cost (the authors' octree): an octree over the scene's bounding box whose
// cells each hold 4 x 4 bins over the direction of the ray arriving at the vertex (the equal-area map of
// sd_tree.h). A cell's bins are learnt from the estimates recorded in it since the first iteration (the
// authors' incremental training); an inner cell's from its subtree's. A lookup takes the deepest cell on the
// point's path whose bin holds at least 2 rr_leaf_samples estimates, or the root's child. After an iteration
// a leaf cell with a bin past rr_leaf_samples splits into 8, until the memory bound. The direction's bins
// are 4 bands of cos theta (z) by the 4 quadrants of phi (the signs of x and y), so no angle is computed.
// Sums of L_r estimates: their count, cost, and first and second moments per channel.
struct SplitMoments {
  double weight = 0.0, cost = 0.0;
  std::array<double, 3> first{}, second{};
  void add(const SplitMoments& o);
  void add(const Color& lr, double c) {
    weight += 1.0;
    cost += c;
    for (int k = 0; k < 3; ++k) {
      first[k] += lr[k];
      second[k] += static_cast<double>(lr[k]) * lr[k];
    }
  }
};

class SplittingCache {
 public:
  static constexpr int kBins = 16;
  struct Learnt {
    Color lr = Color::Zero();        // mean of L_r
    Color factor_r = Color::Zero();  // second moment / cost
    Color factor_s = Color::Zero();  // variance / cost
    float weight = 0.0f;             // estimates it was learnt from (0: unknown)
  };
  struct Lookup {
    std::uint32_t training;  // where the vertex's estimates are recorded
    const Learnt* learnt;
  };

  SplittingCache(const Vec3& lower, const Vec3& upper, double leaf_samples, std::size_t max_bytes);
  Lookup lookup(const Vec3& p, const Vec3& d) const;
  void add(std::uint32_t training, const SplitMoments& m) { m_training[training].add(m); }
  // Learns every bin from what was recorded so far and splits the leaves past the threshold.
  void rebuild();
  std::size_t nodes() const { return m_child.size() / 8; }
  static constexpr std::size_t kNodeBytes =
      8 * (sizeof(std::uint32_t) + sizeof(std::uint16_t) + kBins * (sizeof(Learnt) + 8 * sizeof(double)));
  std::size_t bytes() const { return nodes() * kNodeBytes; }
  int depth() const;

 private:
  using Moments = SplitMoments;
  // Per cell (node * 8 + octant): its child node (0: a leaf) and which of its bins are learnt well enough to
  // be used (a lookup reads only these two while it descends); per bin (cell * kBins + bin) its moments and
  // what was learnt from them.
  std::uint32_t split(double weight);  // a new node, recursively split while weight / 8 stays past the threshold
  std::array<Moments, kBins> rebuild(std::uint32_t node);
  int depth(std::uint32_t node) const;

  Vec3 m_lower, m_scale;
  double m_leaf_samples;
  std::size_t m_max_nodes;
  std::vector<std::uint32_t> m_child;
  std::vector<std::uint16_t> m_valid;
  std::vector<Moments> m_training;
  std::vector<Learnt> m_learnt;
};

// What the samples of one tile record for the next iteration: the moments of their L_r estimates summed per
// cache bin (an open-addressing table, so that a tile's record stays as small as the bins it touched however
// much it splits; its slots are merged in their order, and a tile's samples run in a fixed order, so the sums
// are the same for any thread count), and each camera sample.
struct SplittingRecords {
  void add(std::uint32_t training, const Color& lr, float cost);
  template <typename F>
  void for_each_bin(F f) const {
    for (std::size_t i = 0; i < m_keys.size(); ++i)
      if (m_keys[i] != kEmpty) f(m_keys[i], m_moments[i]);
  }
  struct Sample {
    std::uint32_t pixel;
    Color value;
    float error2;  // relative squared error against the pixel estimate (negative: no estimate yet)
    float cost;
  };
  std::vector<Sample> samples;
  void clear();

 private:
  static constexpr std::uint32_t kEmpty = ~0u;
  void grow();
  std::vector<std::uint32_t> m_keys;
  std::vector<SplitMoments> m_moments;
  std::size_t m_used = 0;
};

// The learnt state of one iteration: the cache, the pixel estimates and the image's efficiency factor
// sqrt(C_I / V_I), all from earlier iterations; and what this iteration records.
class SplittingState {
 public:
  // From the previous iteration's state (null: the first), moved from.
  SplittingState(const Scene& scene, const SplittingParams& p, const PassSetup& setup, SplittingState* previous);
  bool active() const { return m_active; }
  bool recording() const { return m_recording; }
  const SplittingCache& cache() const { return m_cache; }
  const Color& pixel_estimate(std::size_t pixel) const { return m_estimate[pixel]; }
  bool estimated() const { return m_estimated; }  // false in the first iteration: no pixel estimates
  float image_factor() const { return m_image_factor; }
  void merge(SplittingRecords& r);
  json describe() const;

 private:
  SplittingCache m_cache;
  bool m_active, m_recording, m_estimated;
  std::vector<Color> m_estimate;  // I per pixel (0: none yet)
  float m_image_factor = 0.0f;
  // Accumulated over the training iterations (pixel sums) or over this one (image statistics).
  std::vector<std::array<double, 3>> m_sum;
  std::vector<std::uint32_t> m_count;
  double m_error2 = 0.0, m_cost = 0.0, m_samples = 0.0;
  std::vector<std::pair<float, float>> m_outliers;  // the largest (error2, cost), descending
};

// One camera sample's access to the state: its pixel's normalisation (1 / (I + 0.01), or 1 for the
// absolute error) and where it records.
struct SplittingPath {
  const SplittingState* state = nullptr;
  SplittingRecords* records = nullptr;
  Color inv_norm = Color::Ones();
};

// The learnt method's n for relative (or absolute) throughput t, clamped (header); nullopt where the bin
// knows no light (adrrs) or no second moment (ears).
std::optional<float> learnt_splitting_factor(const SplittingParams& p, const SplittingCache::Learnt& l, const Color& t,
                                             float image_factor);
// N = floor(n + xi): E[N] = n, N is floor(n) or floor(n) + 1 (the stochastic rounding of the header).
inline int split_count(float n, float xi) { return static_cast<int>(n + xi); }

// A camera sample's path: the state of its pass (null: none), where it records (null: nowhere), its pixel's
// normalisation.
SplittingPath splitting_path(const SplittingParams& p, const SplittingState* state, SplittingRecords* records,
                             std::size_t pixel);
// Records a finished camera sample (its value and its cost in rays, the camera ray included) when the path
// records.
void record_sample(const SplittingPath& path, std::size_t pixel, const Color& L, std::uint64_t cost);
// What an estimate costs (header): the luminaire samples and the rays traced after the camera ray.
inline std::uint64_t estimate_cost(const PathCounters& c) { return c.light_samples + c.indirect_rays; }

// n at a vertex (header): the learnt method's, or throughput roulette's q; 1 below rr_depth.
float splitting_factor(const SplittingParams& p, const Roulette& rr, const SplittingPath& path,
                       const SplittingCache::Lookup* at, int depth, const Color& beta, bool delta);

// (1 / n) sum_{i < N} estimate(beta / n) for the vertex at `depth` at point p reached along direction d with
// throughput beta (header); each estimate is recorded with its cost. Past the roulette's max_depth the path
// ends (counted as a cap hit).
template <typename Estimate>
Color split_reflected(PathContext& ctx, const SplittingParams& p, const Roulette& rr, const SplittingPath& path,
                      const Vec3& point, const Vec3& d, bool delta, int depth, const Color& beta, Estimate estimate) {
  if (depth >= rr.max_depth) {
    ++ctx.counters.depth_cap_hits;
    return Color::Zero();
  }
  std::optional<SplittingCache::Lookup> at;
  if (path.state) at = path.state->cache().lookup(point, d);
  const float n = splitting_factor(p, rr, path, at ? &*at : nullptr, depth, beta, delta);
  const int copies = split_count(n, ctx.sampler.next_1d());
  if (copies == 0) {
    ++ctx.counters.rr_terminations;
    return Color::Zero();
  }
  const float inv_n = 1.0f / n;
  Color sum = Color::Zero();
  for (int i = 0; i < copies; ++i) {
    const std::uint64_t before = estimate_cost(ctx.counters);
    const Color lr = estimate(beta * inv_n);
    sum += lr;
    if (path.records && at && is_finite(lr))
      path.records->add(at->training, lr, static_cast<float>(estimate_cost(ctx.counters) - before));
  }
  return sum * inv_n;
}

// The iteration weights of combine = "inverse_variance" (guided.cpp's header): iteration k weighs
// n_k / (V_{k-1} n_{k-1}), the previous iteration's mean variance of the mean predicted at this iteration's
// count, fixed before its own samples; 0 for the first and after an iteration of one sample per pixel.
double predicted_inverse_variance_weight(const Film* previous, std::uint32_t previous_spp, std::uint32_t spp,
                                         bool last);

}  // namespace pathlab::algorithms
