// The sampler interface every algorithm draws its random numbers from, and the registry of samplers.
//
// The render loop starts a sampler at (pixel, sample index); the values are then drawn in order, one
// dimension per call: next_1d() takes one, next_2d() one pair (stratified and quasi-Monte Carlo samplers
// stratify the two values of a pair jointly). The order is fixed and documented once, here:
//   1. the pixel position (2D), drawn by the render loop for every filter, so the streams stay aligned;
//   2. then per shaded vertex, in the order the algorithm's code draws them (algorithms/common.h):
//      the luminaire sample (2D) when the algorithm samples luminaires (none at a delta vertex); the BRDF
//      direction (2D), or the projected-solid-angle direction (2D); the roulette (1D) at the next vertex
//      (with a learnt roulette, algorithms/splitting.h: the count of its estimates, at every vertex, the first
//      hit's included, before them);
//      v1.0m draws its second BRDF sample after the first.
//      bdpt draws its camera subpath (per vertex after the first: roulette 1D, BRDF 2D), then
//      (light_paths < 1 only) whether to trace a light subpath (1D), (inner_connections < 1 only, when
//      one is traced) whether to evaluate its inner connections (1D), then its light subpath (position
//      2D, direction 2D, then per vertex as the camera's), then its connections (camera vertex outer,
//      light vertex inner): one luminaire sample (2D) per camera vertex for its s = 1 strategy and, with
//      connection_rr, one roulette value (1D) per stage a connection is rouletted in.
//   A discrete choice takes no dimension of its own: it reuses the first value of the pair that follows
//   it (pbrt-v3's SampleDiscrete). The light is chosen with the luminaire (or light-position) pair's
//   first value, a glossy BRDF's lobe with its direction pair's, a parallelogram light's spherical
//   triangle with its pair's; each value, rescaled to the chosen entry's interval of the CDF, goes on as
//   that entry's own sample, so a stratified or low-discrepancy pair stays so within every choice.
// bdpt's photon paths (sds_photons) draw from independent streams of their own, keyed by the path's index.
// Because a path's length and branches depend on earlier values, the same dimension can serve different
// purposes in different samples; every sampler here pads (its dimensions are independent of each other
// within a sample), so each sample is still a uniform point of [0,1)^n and every estimator stays unbiased.
//
// Independence is a registered trait (SamplerIndependence): `independent` gives i.i.d. samples within a
// pixel, so a pixel's sample variance / N is the variance of its mean. The others give samples of one pixel
// that are dependent by design; their per-pixel variance is not that of the mean, and nothing reports it as
// such. Every sampler registered here keys its scrambles by (seed, pixel), so its pixels and seeds are
// independent of each other (a test checks each one that says so).
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "config.h"
#include "math.h"
#include "registry.h"

namespace pathlab {

// What a sampler is constructed for: one render call's seed and its sample indices
// [first_sample, first_sample + spp) of every pixel.
struct SamplerSetup {
  std::uint64_t seed = 0;
  std::uint32_t first_sample = 0;
  std::uint32_t spp = 1;
};

class Sampler {
 public:
  virtual ~Sampler() = default;
  // Begins sample `index` of image pixel `pixel` at dimension 0.
  virtual void start_pixel_sample(std::uint64_t pixel, std::uint32_t index) = 0;
  virtual float next_1d() = 0;  // uniform in [0, 1)
  virtual Vec2 next_2d() = 0;   // uniform in [0, 1)^2
  virtual std::unique_ptr<Sampler> clone() const = 0;
};

// What a sampler's values are independent of; it decides which variance figures a run may report.
struct SamplerIndependence {
  bool within_pixel;   // one pixel's samples are i.i.d.: its sample variance / N is the variance of its mean
  bool across_pixels;  // different pixels' values are independent: disjoint pixel groups are independent
};
inline constexpr SamplerIndependence kIidSamples{true, true};
inline constexpr SamplerIndependence kIndependentPixels{false, true};  // correlated within a pixel only

struct SamplerInfo {
  static constexpr const char* kKind = "sampler";  // registry.h: error messages and JSON paths
  std::string name;
  std::string description;  // one line
  SamplerIndependence independence;
  // Reads the parameters (the caller calls finish()) and returns what constructs the sampler per render.
  std::function<std::function<std::unique_ptr<Sampler>(const SamplerSetup&)>(JsonReader&)> make;
};

// The registered samplers (registry.h).
using Samplers = Registry<SamplerInfo>;

// A sampler chosen by name with its parameters, validated when it is read.
struct SamplerSpec {
  std::string name = "independent";
  json params = json::object();
  json describe() const;  // {"sampler": name, "params": {...}}
};

// Checks the name and parameters; errors raise ConfigError naming `source` and the JSON path `where`
// ("FILE: /samplers/1/sampler: unknown sampler ...").
void validate_sampler(const SamplerSpec& spec, const std::string& source, const std::string& where = "");
// The sampler of one render call (the spec is valid: validate_sampler() has accepted it).
std::unique_ptr<Sampler> create_sampler(const SamplerSpec& spec, const SamplerSetup& setup);

// Self-registration, one line at the end of a sampler file:
//   PATHLAB_REGISTER_SAMPLER(SobolSampler, "sobol", kIndependentPixels, "one-line description");
template <typename T>
std::function<std::unique_ptr<Sampler>(const SamplerSetup&)> sampler_factory(JsonReader& r) {
  const typename T::Params p = T::Params::read(r);
  return [p](const SamplerSetup& s) -> std::unique_ptr<Sampler> { return std::make_unique<T>(p, s); };
}
#define PATHLAB_REGISTER_SAMPLER(Type, name, independence, description) \
  static const bool registered_##Type =                                 \
      ::pathlab::Samplers::add({name, description, independence, &::pathlab::sampler_factory<Type>})

}  // namespace pathlab
