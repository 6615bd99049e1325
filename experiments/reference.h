// References: an analytic value, or a high-spp render cached under results/cache/ and keyed by a hash
// of everything that determines it (scene file content and the files it includes, resolution, reference
// algorithm and effective parameters, spp, seed, renderer version), so it is reused across experiments
// and never silently stale. Its per-pixel variance of the mean is kept, so its noise floor is known.
#pragma once

#include <atomic>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "experiment_config.h"
#include "hash.h"
#include "scene.h"

namespace pathlab::experiments {

struct Reference {
  std::string key;  // cache key (hex), or "analytic"
  bool analytic = false;
  bool from_cache = false;
  std::vector<float> mean, variance;  // RGB; variance empty for an analytic reference
  double mean_variance = 0.0;         // mean over pixels and channels of the variance of the mean
  // Where the rendered reference came from (its cache sidecar's): revision, renderer version, CPU, Embree's
  // ISA, spp, seed and time; null for an analytic one.
  json provenance;
};

// The seed space of references is disjoint from the trials' (its top bit is set).
inline std::uint64_t reference_seed(std::uint64_t seed) { return seed | (1ull << 63); }

std::string reference_key(const std::string& scene_hash, int width, int height, const std::array<float, 4>& crop,
                          bool point_filter, const ReferenceSpec& spec);

// The spec of the second reference (the first's with /reference/second_seed); only with a second_seed.
ReferenceSpec second_reference_spec(const ReferenceSpec& spec);

// Two independent references of one scene against their variance images: z = sum (R1 - R2)^2 / sum (V1 + V2)
// over the pixels and channels, 1 in expectation when each variance image describes its reference's error.
// Its standard error, sqrt(2 sum (V1 + V2)^2) / sum (V1 + V2), holds for Gaussian errors (heavy tails make it
// too small, so a heavy-tailed reference is flagged more, not less). They agree when |z - 1| <= 3 standard
// errors. Pixels where both variances are 0 (a directly seen light) must be equal to 1e-6 relative.
// Returns {z, z_se, agree, terms, zero_variance_mismatches}.
json reference_agreement(const Reference& a, const Reference& b);

// The grey value of an analytic reference: the config's, else the scene's own analytic_radiance unless
// the config says "use_analytic": false; nullopt when the reference must be rendered.
std::optional<double> analytic_reference_value(const ExperimentConfig& config, const SceneDesc& scene);

// Returns the reference of `scene` (already at the experiment's resolution): analytic if the config or
// scene says so, else loaded from `cache_dir` or rendered and stored there. With may_render false a
// reference missing from the cache is returned with `mean` empty (a sweep's run job waits for its
// reference job instead of rendering it again).
// Every file of a cache entry carries a checksum, verified when the entry is used: a damaged entry is
// reported through `warn` (one line naming the file) and rendered again. Processes sharing `cache_dir`
// lock an entry while they read or render it, so a reference two of them need is rendered once.
Reference obtain_reference(const ExperimentConfig& config, const std::string& scene_hash, const Scene& scene,
                           const std::filesystem::path& cache_dir, const std::function<void(double)>& progress,
                           bool may_render, const std::function<void(const std::string&)>& warn,
                           const std::atomic<bool>* cancel = nullptr);

}  // namespace pathlab::experiments
