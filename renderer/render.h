// The tiled parallel render loop (oneTBB). Pixel values depend only on (sampler, seed, pixel, sample index), so
// the image is bit-identical for any thread count; samples that are NaN, Inf or negative are excluded
// from the film and counted in the returned RenderStats.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <stdexcept>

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
};

// Thrown by render() when RenderSettings::cancel turned true before it finished.
struct RenderCancelled : std::runtime_error {
  RenderCancelled() : std::runtime_error("render cancelled") {}
};

// A film covering the scene's crop window (the whole image unless cropped).
Film make_film(const Scene& scene);

RenderStats render(const Scene& scene, const Algorithm& algorithm, const RenderSettings& settings, Film& film);

// Flush-to-zero and denormals-are-zero for the calling thread (denormal arithmetic is slow and never
// matters at the precision of a radiance estimate).
void enable_flush_to_zero();

}  // namespace pathlab
