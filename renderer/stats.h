// Ray and path accounting. PathCounters travel with one sample through an estimator; RenderStats is
// their sum over a render plus the invalid-sample counts and timings, returned by render() (no globals).
#pragma once

#include <chrono>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <vector>

namespace pathlab {

// A ray as traced, for replaying the renderer's exact ray mix through Embree alone (pathlab bench).
struct RecordedRay {
  enum class Kind : std::uint8_t { Camera, Indirect, Shadow };
  float o[3], d[3], tmax;
  Kind kind;
};

struct PathCounters {
  std::vector<RecordedRay>* recorder = nullptr;  // when set, every traced ray is appended
  std::uint64_t camera_rays = 0;
  std::uint64_t shadow_rays = 0;      // rtcOccluded queries actually traced (bdpt: its connections)
  std::uint64_t indirect_rays = 0;    // rtcIntersect queries after the camera ray (BRDF-sampled rays)
  std::uint64_t light_rays = 0;       // rtcIntersect queries of light subpaths (bdpt)
  std::uint64_t light_vertices = 0;   // vertices of light subpaths, the point on the light included (bdpt)
  std::uint64_t light_samples = 0;    // luminaire samples drawn (a shadow ray is skipped when it cannot contribute)
  std::uint64_t vertices = 0;         // surface hits of the path (its length in vertices)
  std::uint64_t bounces = 0;          // vertices at which the estimator sampled reflected light
  std::uint64_t rr_terminations = 0;  // paths ended by Russian roulette
  std::uint64_t depth_cap_hits = 0;   // paths cut by a depth cap: each one is truncation bias
  void add(const PathCounters& o);
};

struct RenderStats {
  PathCounters paths;  // the samples' counters summed: rays by kind, vertices, bounces, path ends
  std::uint64_t samples = 0;
  std::uint64_t nan_samples = 0, inf_samples = 0, negative_samples = 0;  // excluded from the image
  std::vector<std::uint64_t> path_length_histogram;  // [k] = samples with k vertices; the last bin is "or more"
  double wall_seconds = 0.0, cpu_seconds = 0.0;
  // A learning algorithm's iterations (render.h), in order, and its last pass's facts (RenderPass::describe).
  struct Iteration {
    std::uint32_t spp;
    double wall_seconds;
    double prepare_seconds;  // of that, in Algorithm::prepare (guided: rebuilding its tree)
    double weight;           // its share of the image: w_k / sum w (Algorithm::iteration_weight)
  };
  std::vector<Iteration> iterations;
  nlohmann::json pass;
  // Adaptive sampling's settings and outcome (render.cpp): mode, threshold, min_spp, step, max_spp, the
  // checks made, the pilot's samples (two_stage; counted in `samples` and the rays too) and the rendered
  // samples per pixel (min, mean, max). Null without adaptive sampling.
  nlohmann::json adaptive;

  static constexpr std::size_t kHistogramBins = 65;
  RenderStats() : path_length_histogram(kHistogramBins, 0) {}
  void merge(const RenderStats& o);
  std::uint64_t invalid_splats = 0;  // light-tracing splats that were NaN, Inf or negative (excluded)
  std::uint64_t invalid_samples() const { return nan_samples + inf_samples + negative_samples; }
  double mean_path_length() const;
  std::uint64_t total_rays() const {
    return paths.camera_rays + paths.shadow_rays + paths.indirect_rays + paths.light_rays;
  }
  nlohmann::json to_json() const;
};

// Seconds of the steady clock since t0.
inline double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace pathlab
