#include "splitting.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace pathlab::algorithms {

std::optional<SplittingParams> SplittingParams::read(JsonReader& r, const Roulette& rr, bool iteration_keys) {
  if (!rr.learnt()) {
    std::vector<std::string> keys = {"rr_depth",        "split_min",    "split_max", "pretraining",
                                     "rr_leaf_samples", "rr_memory_mb", "rr_error"};
    if (iteration_keys) keys.insert(keys.end(), {"combine", "max_iterations"});
    for (const std::string& key : keys)
      if (r.has(key)) r.fail(key, "expected no \"" + key + "\" unless \"rr\" is \"adrrs\" or \"ears\"");
    return std::nullopt;
  }
  SplittingParams p;
  p.method = rr.mode == Roulette::Mode::Adrrs ? Method::Adrrs : Method::Ears;
  p.rr_depth = static_cast<int>(r.integer("rr_depth", p.method == Method::Ears ? 0 : 1, 0, 1000));
  p.split_min = r.in_range("split_min", p.split_min, 1e-6, 1.0);
  p.split_max = r.in_range("split_max", p.split_max, 1.0, 64.0);
  p.pretraining = static_cast<int>(r.integer("pretraining", p.pretraining, 0, 31));
  p.leaf_samples = r.in_range("rr_leaf_samples", p.leaf_samples, 1.0, 1e12);
  p.memory_mb = r.in_range("rr_memory_mb", p.memory_mb, 0.1, 4096.0);
  p.relative = p.method == Method::Adrrs || r.choice("rr_error", "absolute", {"absolute", "relative"}) == "relative";
  if (p.method == Method::Adrrs && r.has("rr_error"))
    r.fail("rr_error", "expected no \"rr_error\" with \"rr\" \"adrrs\" (its weight window is relative to the pixel)");
  if (iteration_keys) {
    p.last_only = r.choice("combine", "inverse_variance", {"inverse_variance", "last"}) == "last";
    p.max_iterations = static_cast<int>(r.integer("max_iterations", p.max_iterations, 1, 32));
  }
  return p;
}

void SplittingParams::describe(json& j, bool iteration_keys) const {
  j["rr_depth"] = rr_depth;
  if (method == Method::Ears) j["rr_error"] = relative ? "relative" : "absolute";
  j["split_min"] = split_min;
  j["split_max"] = split_max;
  j["pretraining"] = pretraining;
  j["rr_leaf_samples"] = leaf_samples;
  j["rr_memory_mb"] = memory_mb;
  if (!iteration_keys) return;
  j["combine"] = last_only ? "last" : "inverse_variance";
  j["max_iterations"] = max_iterations;
}

// ---- the cache

void SplitMoments::add(const SplitMoments& o) {
  weight += o.weight;
  cost += o.cost;
  for (int c = 0; c < 3; ++c) {
    first[c] += o.first[c];
    second[c] += o.second[c];
  }
}

SplittingCache::SplittingCache(const Vec3& lower, const Vec3& upper, double leaf_samples, std::size_t max_bytes)
    : m_lower(lower), m_leaf_samples(leaf_samples), m_max_nodes(std::max<std::size_t>(1, max_bytes / kNodeBytes)) {
  const Vec3 extent = (upper - lower).cwiseMax(Vec3::Constant(1e-6f));
  m_scale = extent.cwiseInverse();
  split(std::numeric_limits<double>::infinity());  // the root (then its children, below)
  // The authors' initial tree: split as if each of the root's children had recorded 8 times the sampling
  // threshold, so three levels (8 cells per axis, 73 nodes) before anything is recorded.
  for (std::uint32_t c = 0; c < 8; ++c) {
    const std::uint32_t child = split(16.0 * m_leaf_samples);
    m_child[c] = child;
  }
}

std::uint32_t SplittingCache::split(double weight) {
  const bool root = m_child.empty();
  if (!root && (weight < m_leaf_samples || nodes() >= m_max_nodes)) return 0;
  const auto index = static_cast<std::uint32_t>(nodes());
  m_child.resize(m_child.size() + 8, 0);
  m_valid.resize(m_valid.size() + 8, root ? 0xffff : 0);
  m_training.resize(m_training.size() + 8 * kBins);
  m_learnt.resize(m_learnt.size() + 8 * kBins);
  if (root) return index;
  for (std::uint32_t c = 0; c < 8; ++c) {
    const std::uint32_t child = split(weight / 8.0);
    m_child[index * 8 + c] = child;
  }
  return index;
}

SplittingCache::Lookup SplittingCache::lookup(const Vec3& p, const Vec3& d) const {
  Vec3 u = ((p - m_lower).cwiseProduct(m_scale)).cwiseMax(Vec3::Zero()).cwiseMin(Vec3::Constant(0.99999994f));
  const int band = (d.z() >= -0.5f) + (d.z() >= 0.0f) + (d.z() >= 0.5f);
  const int quadrant = d.y() >= 0.0f ? (d.x() >= 0.0f ? 0 : 1) : (d.x() < 0.0f ? 2 : 3);
  const auto bin = static_cast<std::uint32_t>(band + 4 * quadrant);
  std::uint32_t node = 0, used = 0;
  for (;;) {
    std::uint32_t c = 0;
    for (int k = 0; k < 3; ++k) {
      const bool high = u[k] >= 0.5f;
      c |= static_cast<std::uint32_t>(high) << k;
      u[k] = u[k] * 2.0f - (high ? 1.0f : 0.0f);
    }
    const std::uint32_t cell = node * 8 + c;
    if (node == 0 || (m_valid[cell] >> bin & 1u)) used = cell;
    if (m_child[cell] == 0) return {cell * kBins + bin, &m_learnt[used * kBins + bin]};
    node = m_child[cell];
  }
}

std::array<SplittingCache::Moments, SplittingCache::kBins> SplittingCache::rebuild(std::uint32_t node) {
  std::array<Moments, kBins> sum{};
  for (std::uint32_t c = 0; c < 8; ++c) {
    const std::uint32_t cell = node * 8 + c;
    // A leaf splits by what it recorded; an inner cell's moments are its subtree's.
    if (m_child[cell] == 0) {
      double most = 0.0;
      for (std::uint32_t b = 0; b < kBins; ++b) most = std::max(most, m_training[cell * kBins + b].weight);
      const std::uint32_t child = split(most);
      m_child[cell] = child;
    } else {
      const auto below = rebuild(m_child[cell]);
      std::copy(below.begin(), below.end(), m_training.begin() + cell * kBins);
    }
    std::uint16_t valid = node == 0 ? 0xffff : 0;
    for (std::uint32_t b = 0; b < kBins; ++b) {
      const Moments& m = m_training[cell * kBins + b];
      sum[b].add(m);
      Learnt& l = m_learnt[cell * kBins + b];
      l = Learnt{};
      if (!(m.weight > 0.0)) continue;
      if (m.weight >= 2.0 * m_leaf_samples) valid |= static_cast<std::uint16_t>(1u << b);
      l.weight = static_cast<float>(m.weight);
      const double cost = m.cost / m.weight;
      for (int k = 0; k < 3; ++k) {
        const double mean = m.first[k] / m.weight, second = m.second[k] / m.weight;
        l.lr[k] = static_cast<float>(mean);
        if (cost > 0.0) {
          l.factor_r[k] = static_cast<float>(second / cost);
          l.factor_s[k] = static_cast<float>(std::max(second - mean * mean, 0.0) / cost);
        }
      }
    }
    m_valid[cell] = valid;
  }
  return sum;
}

void SplittingCache::rebuild() { rebuild(0); }

int SplittingCache::depth(std::uint32_t node) const {
  int d = 0;
  for (std::uint32_t c = 0; c < 8; ++c)
    if (m_child[node * 8 + c]) d = std::max(d, depth(m_child[node * 8 + c]));
  return d + 1;
}
int SplittingCache::depth() const { return depth(0); }

// ---- a tile's records

void SplittingRecords::add(std::uint32_t training, const Color& lr, float cost) {
  if (2 * (m_used + 1) > m_keys.size()) grow();
  const std::size_t mask = m_keys.size() - 1;
  for (std::size_t i = (training * 0x9E3779B1u) & mask;; i = (i + 1) & mask) {
    if (m_keys[i] == training) {
      m_moments[i].add(lr, cost);
      return;
    }
    if (m_keys[i] == kEmpty) {
      m_keys[i] = training;
      m_moments[i] = SplitMoments{};
      m_moments[i].add(lr, cost);
      ++m_used;
      return;
    }
  }
}

void SplittingRecords::grow() {
  std::vector<std::uint32_t> keys(std::max<std::size_t>(1024, 2 * m_keys.size()), kEmpty);
  std::vector<SplitMoments> moments(keys.size());
  const std::size_t mask = keys.size() - 1;
  for (std::size_t j = 0; j < m_keys.size(); ++j) {
    if (m_keys[j] == kEmpty) continue;
    std::size_t i = (m_keys[j] * 0x9E3779B1u) & mask;
    while (keys[i] != kEmpty) i = (i + 1) & mask;
    keys[i] = m_keys[j];
    moments[i] = m_moments[j];
  }
  m_keys = std::move(keys);
  m_moments = std::move(moments);
}

void SplittingRecords::clear() {
  std::fill(m_keys.begin(), m_keys.end(), kEmpty);
  m_used = 0;
  samples.clear();
}

// ---- the state of an iteration

namespace {
// The authors' image statistics leave out the 10 largest squared errors of each pass of one sample per pixel
// over their 1280 x 720 images: this share of the samples. A fixed 10 would, at 64 x 64 and a few samples
// per pixel, leave out most of a heavy-tailed scene's error and so split far past the optimum.
constexpr double kOutlierShare = 10.0 / (1280.0 * 720.0);
constexpr std::size_t kOutliers = 256;  // the most left out (the share of 23.6 million samples)
constexpr float kNormOffset = 0.01f;
}  // namespace

SplittingState::SplittingState(const Scene& scene, const SplittingParams& p, const PassSetup& setup,
                               SplittingState* previous)
    : m_cache(previous ? std::move(previous->m_cache)
                       : SplittingCache(scene.bounds_lower(), scene.bounds_upper(), p.leaf_samples,
                                        static_cast<std::size_t>(p.memory_mb * 1024.0 * 1024.0))),
      m_active(setup.iteration >= p.pretraining),
      m_recording(!setup.last),
      m_estimated(previous != nullptr) {
  const std::size_t n = setup.film_pixels;
  m_estimate.assign(n, Color::Zero());
  m_sum.assign(n, {0.0, 0.0, 0.0});
  m_count.assign(n, 0);
  if (!previous) return;
  m_cache.rebuild();
  if (previous->m_sum.size() == n) {
    m_sum = std::move(previous->m_sum);
    m_count = std::move(previous->m_count);
  }
  // I: the pixel means.
  for (std::size_t q = 0; q < n; ++q)
    if (m_count[q])
      for (int c = 0; c < 3; ++c) m_estimate[q][c] = static_cast<float>(m_sum[q][c] / m_count[q]);
  // sqrt(C_I / V_I) from the previous iteration's samples, its largest errors left out.
  double error2 = previous->m_error2, cost = previous->m_cost, samples = previous->m_samples;
  const auto left_out = std::min(previous->m_outliers.size(), static_cast<std::size_t>(kOutlierShare * samples));
  for (std::size_t i = 0; i < left_out; ++i) {
    error2 -= previous->m_outliers[i].first;
    cost -= previous->m_outliers[i].second;
    samples -= 1.0;
  }
  if (samples > 0.0 && error2 > 0.0 && cost > 0.0) m_image_factor = static_cast<float>(std::sqrt(cost / error2));
}

void SplittingState::merge(SplittingRecords& r) {
  r.for_each_bin([&](std::uint32_t training, const SplitMoments& m) { m_cache.add(training, m); });
  for (const SplittingRecords::Sample& s : r.samples) {
    if (s.pixel < m_sum.size()) {
      for (int c = 0; c < 3; ++c) m_sum[s.pixel][c] += s.value[c];
      ++m_count[s.pixel];
    }
    if (!(s.error2 >= 0.0f) || !std::isfinite(s.error2)) continue;  // no estimate yet
    m_error2 += s.error2;
    m_cost += s.cost;
    m_samples += 1.0;
    // The largest kOutliers errors, descending; ties keep the earlier sample (tile order).
    if (m_outliers.size() < kOutliers || s.error2 > m_outliers.back().first) {
      auto at = std::upper_bound(m_outliers.begin(), m_outliers.end(), s.error2,
                                 [](float e, const std::pair<float, float>& o) { return e > o.first; });
      m_outliers.insert(at, {s.error2, s.cost});
      if (m_outliers.size() > kOutliers) m_outliers.pop_back();
    }
  }
  r.clear();
}

json SplittingState::describe() const {
  return {{"splitting_cache",
           {{"nodes", m_cache.nodes()},
            {"depth", m_cache.depth()},
            {"bytes", m_cache.bytes()},
            {"image_factor", m_image_factor},
            {"learnt", m_active}}}};
}

// ---- the factor

std::optional<float> learnt_splitting_factor(const SplittingParams& p, const SplittingCache::Learnt& l, const Color& t,
                                             float image_factor) {
  float n;
  if (p.method == SplittingParams::Method::Adrrs) {
    const float s = (t * l.lr).mean();
    if (!(s > 0.0f)) return std::nullopt;
    constexpr float lo = 2.0f / (1.0f + 5.0f), hi = 5.0f * lo;
    n = s < lo ? s / lo : s > hi ? s / hi : 1.0f;
  } else {
    const float r = std::sqrt((t * t * l.factor_r).mean()) * image_factor;
    const float s = std::sqrt((t * t * l.factor_s).mean()) * image_factor;
    if (!(r > 0.0f)) return std::nullopt;
    n = r > 1.0f ? (s < 1.0f ? 1.0f : s) : r;
  }
  if (!std::isfinite(n)) n = static_cast<float>(p.split_max);
  return std::clamp(n, static_cast<float>(p.split_min), static_cast<float>(p.split_max));
}

float splitting_factor(const SplittingParams& p, const Roulette& rr, const SplittingPath& path,
                       const SplittingCache::Lookup* at, int depth, const Color& beta, bool delta) {
  if (path.state && path.state->active() && !delta) {
    if (depth < p.rr_depth) return 1.0f;
    if (at && at->learnt && at->learnt->weight > 0.0f && path.state->image_factor() > 0.0f)
      if (const auto n = learnt_splitting_factor(p, *at->learnt, beta * path.inv_norm, path.state->image_factor()))
        return *n;
  }
  // Throughput roulette (common.h), the first hit always shaded.
  if (depth == 0) return 1.0f;
  return static_cast<float>(std::clamp(static_cast<double>(beta.maxCoeff()), rr.q_min, rr.q_max));
}

SplittingPath splitting_path(const SplittingParams& p, const SplittingState* state, SplittingRecords* records,
                             std::size_t pixel) {
  SplittingPath path{state, state ? records : nullptr, Color::Ones()};
  if (state && p.relative) path.inv_norm = (state->pixel_estimate(pixel) + kNormOffset).inverse();
  return path;
}

void record_sample(const SplittingPath& path, std::size_t pixel, const Color& L, std::uint64_t cost) {
  if (!path.records || !is_finite(L)) return;
  // The relative (or absolute) squared error against the pixel estimate; none in the first iteration.
  const Color e = (L - path.state->pixel_estimate(pixel)) * path.inv_norm;
  path.records->samples.push_back({static_cast<std::uint32_t>(pixel), L,
                                   path.state->estimated() ? (e * e).mean() : -1.0f, static_cast<float>(cost)});
}

double predicted_inverse_variance_weight(const Film* previous, std::uint32_t previous_spp, std::uint32_t spp,
                                         bool last) {
  if (!previous) return last ? 1.0 : 0.0;
  double v = 0.0;
  for (std::size_t p = 0; p < previous->pixel_count(); ++p) v += previous->variance_of_mean(p).mean();
  v /= static_cast<double>(std::max<std::size_t>(1, previous->pixel_count()));
  // V^_k = V_{k-1} n_{k-1} / n_k: the previous iteration's variance of the mean at this iteration's count.
  if (v > 0.0) return static_cast<double>(spp) / (v * static_cast<double>(previous_spp));
  return last ? 1.0 : 0.0;
}

}  // namespace pathlab::algorithms
