// The tiled parallel render loop (oneTBB). Pixel values depend only on (sampler, seed, pixel, sample index), so
// the image is bit-identical for any thread count; samples that are NaN, Inf or negative are excluded
// from the film and counted in the returned RenderStats.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <stdexcept>

#include "adaptive.h"
#include "algorithm.h"
#include "film.h"
#include "sampler.h"

namespace pathlab {

struct RenderSettings {
  std::uint32_t first_sample = 0;  // sample indices [first_sample, first_sample + spp): progressive rendering
  std::uint32_t spp = 16;
  std::uint64_t seed = 0;
  SamplerSpec sampler;  // validated by whoever read it (Samplers::validate)
  int threads = 0;      // 0: all hardware threads
  int tile_size = 16;
  // Box: camera rays jittered uniformly over the pixel (the pixel-area integral, antialiased). Point: every
  // ray through the pixel centre, so the image carries only light-transport noise and no pixel-coverage
  // noise (which is the same for every estimator and would dilute comparisons between them).
  enum class PixelFilter { Box, Point };
  PixelFilter filter = PixelFilter::Box;
  std::function<void(double)> progress;             // called with the finished fraction; may be empty
  std::vector<RecordedRay>* record_rays = nullptr;  // when set, receives every ray traced, in tile order
  std::vector<Film>* layers = nullptr;              // when set, receives one film per Algorithm::layers() entry
  // When set and it turns true, each worker stops before its next packet of samples and render() throws
  // RenderCancelled (the film is then incomplete).
  const std::atomic<bool>* cancel = nullptr;
  // A learning algorithm only (AlgorithmTraits::learns): when positive, its iterations fill this many
  // seconds (next_timed_iteration) and `spp` is not used.
  double time_budget = 0.0;
  // A learning algorithm only: when set, receives its last iteration's pass (tests inspect what it learnt).
  std::unique_ptr<RenderPass>* last_pass = nullptr;
  // Adaptive sampling (adaptive.h): `spp` is then each pixel's maximum, and first_sample must be 0. Not for a
  // learning algorithm, one that splats into other pixels (light tracing), or the stratified sampler.
  AdaptiveSettings adaptive;
  // Set by render() for adaptive sampling's calls, null otherwise: film pixel p renders only the samples
  // [first_sample, first_sample + min(spp, (*pixel_spp)[p])) of the call.
  const std::vector<std::uint32_t>* pixel_spp = nullptr;
};

// Thrown by render() when RenderSettings::cancel turned true before it finished.
struct RenderCancelled : std::runtime_error {
  RenderCancelled() : std::runtime_error("render cancelled") {}
};

// A film covering the scene's crop window (the whole image unless cropped).
Film make_film(const Scene& scene);

// Renders `settings.spp` samples per pixel into `film` (with adaptive sampling, each pixel's count as
// adaptive.h decides; RenderStats::adaptive then describes it). A learning algorithm renders them in iterations
// (next_iteration, or next_timed_iteration within a time budget), each into a film of its own with the pass
// prepared from the previous iteration's records, and the film receives the iterations' combination by
// the algorithm's weights (Algorithm::iteration_weight); RenderStats::iterations lists them.
RenderStats render(const Scene& scene, const Algorithm& algorithm, const RenderSettings& settings, Film& film);

// A learning algorithm's schedule. With a fixed budget, after `done` of `spp` samples per pixel in k
// iterations: iterations double the samples (1, 1, 2, 4, ...), and one takes the rest (and is the last)
// when doubling would leave less than twice its own size, so that the last is at least as large as the one
// before and a power-of-two budget ends on a power-of-two block; so does the max_iterations-th. Within a
// time budget, the same rule applied to the samples predicted to fit in the rest of it: after a preparation
// as long as the latest (`prepare_seconds`), at the latest iteration's rate of samples (`seconds_per_spp`,
// its preparation left out; 0: the average so far, preparations included).
struct IterationPlan {
  std::uint32_t spp;  // 0: no more
  bool last;
};
IterationPlan next_iteration(std::uint32_t done, std::uint32_t spp, int k, int max_iterations);
IterationPlan next_timed_iteration(std::uint32_t done, double seconds, double budget, int k, int max_iterations,
                                   double seconds_per_spp = 0.0, double prepare_seconds = 0.0);

// The equal-time schedule: after `done` spp in `seconds`, the spp of the next pass within `budget` seconds,
// or 0 to stop. Passes double the samples (1, 1, 2, 4, ...) while the doubled count is predicted to fit, at
// the rate measured so far; then one pass takes what is predicted to fit in the rest of the budget, if that
// is at least 1/16 of the samples done. At a steady rate a run so ends within 1/16 of its budget instead of
// anywhere in its second half, as pure doubling would.
std::uint32_t next_equal_time_pass(std::uint32_t done, double seconds, double budget);

// Flush-to-zero and denormals-are-zero for the calling thread (denormal arithmetic is slow and never
// matters at the precision of a radiance estimate).
void enable_flush_to_zero();

}  // namespace pathlab
