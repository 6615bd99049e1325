// The algorithm interface and its registry. Each algorithm lives in one file under algorithms/, reads its
// Params from JSON (parse), is constructed from them (construct), and registers itself with one line.
#pragma once

#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "config.h"
#include "film.h"
#include "registry.h"
#include "sample_sink.h"
#include "sampler.h"
#include "scene.h"
#include "stats.h"

namespace pathlab {

// What the samples of one tile add to their render pass (guided's records of incident radiance). render()
// gives each tile its own and hands them back to the pass in tile order (RenderPass::merge), so that what
// the pass sums runs in the same order for any thread count.
class TileRecord {
 public:
  virtual ~TileRecord() = default;
};

// What an algorithm builds once per render call (once per iteration of a learning algorithm), before the
// pixel loop, for every sample of that call to read (bdpt's photon map of the paths that no connection
// samples, guided's SD-tree). Null for the algorithms that need none.
class RenderPass {
 public:
  virtual ~RenderPass() = default;
  // A record for one tile's samples (null: the pass records nothing); render() reuses it for later tiles
  // after merge() has emptied it.
  virtual std::unique_ptr<TileRecord> make_tile_record() const { return nullptr; }
  // Adds a tile's record to the pass and empties it; called one tile at a time, in tile order.
  virtual void merge(TileRecord&) {}
  // Facts about the pass for the render's metadata (guided: its tree's size); null for none.
  virtual json describe() const { return nullptr; }
};

// The render call (or iteration) a RenderPass is built for.
struct PassSetup {
  std::uint64_t seed = 0;
  std::uint32_t first_sample = 0, spp = 1;  // the call's sample indices [first_sample, first_sample + spp)
  std::size_t film_pixels = 0;              // pixels of the rendered (cropped) film
  std::size_t film_width = 0;               // its rows' length
  // A learning algorithm's iteration: its index, whether no iteration follows (known in advance only
  // for a fixed sample count), and the previous iteration's pass with every tile merged into it, which
  // prepare() may move from (null for the first).
  int iteration = 0;
  bool last = true;
  RenderPass* previous = nullptr;
};

// A camera ray with its first hit: the render loop traces the camera rays of a pixel together, in one
// Embree packet, and hands each sample its own.
struct CameraSample {
  Ray ray;
  std::optional<SurfaceHit> hit;
  // The point pixel filter: the ray goes through the pixel centre, a delta in direction that light
  // tracing cannot hit (bdpt then leaves out its t = 1 strategies).
  bool pixel_centre = false;
  const RenderPass* pass = nullptr;  // the render call's prepare(); null when a sample is traced alone
  TileRecord* record = nullptr;      // the tile's record of that pass; null when it records nothing
  std::size_t pixel = 0;             // the sample's pixel in the (cropped) film, row by row
};

// A parameter an algorithm cannot default (v0's max_depth), with the value that algorithm-generic tools (the
// bench, the kernels, the catalog's listing) build the algorithm with when no configuration gives one.
struct RequiredParam {
  const char* key;
  int probe;
};

// What the algorithm-generic code (tests, the bench, the analysis) needs to know about an algorithm; each
// algorithm class declares `static constexpr AlgorithmTraits kTraits`.
struct AlgorithmTraits {
  bool unbiased = true;         // false: only a required parameter (max_depth) stops it, and the truncation is its bias
  bool samples_lights = false;  // next-event estimation: a luminaire sample at every non-delta vertex
  bool light_tracing = false;   // splats into other pixels: only the render loop gives its estimate
  // Learns from its own samples: render() renders each call in iterations of doubling sample counts, each
  // prepared from the records of the one before (render.h); no splats, no layers.
  bool learns = false;
  std::span<const RequiredParam> required{};  // parameters without a default
  // Its place on the ladder of path tracers (1 for v0 ... 6 for v1.1, the order of the README's table); 0 for
  // an algorithm off it. The plots order and colour algorithms by it.
  int rung = 0;
};

class Algorithm {
 public:
  virtual ~Algorithm() = default;
  // The registered class's kTraits (set by Algorithms::make).
  const AlgorithmTraits& traits() const { return m_traits; }
  // One sample of the radiance arriving along a camera ray, whose first hit is already traced (the
  // algorithm still counts the camera ray, through camera_hit in algorithms/common.h). What the sample
  // gives other pixels (light tracing) or auxiliary layers goes to `sink`; the ladder never uses it.
  virtual Color radiance(const CameraSample& camera, const Scene& scene, Sampler& sampler, PathCounters& counters,
                         SampleSink& sink) const = 0;
  // The same for a ray not yet traced (tests and benchmarks that trace one sample at a time; an algorithm
  // with light tracing then loses its splats, so such tests leave those algorithms out).
  Color radiance(const Ray& camera_ray, const Scene& scene, Sampler& sampler, PathCounters& counters) const {
    SampleSink discarded;
    return radiance(CameraSample{camera_ray, scene.intersect(camera_ray, /*coherent=*/true)}, scene, sampler, counters,
                    discarded);
  }
  // The state every sample of one render call shares (null: none). render() calls it before the pixel
  // loop, inside its task arena (it may run parallel loops, deterministic for any thread count), and
  // counts its rays, which `counters` receives, with the samples'.
  virtual std::unique_ptr<RenderPass> prepare(const Scene&, const PassSetup&, PathCounters&) const { return nullptr; }
  // False when samples share the prepared state, so that neither a pixel's samples nor different pixels
  // are independent: no per-pixel variance of the mean, no comparison that pairs pixels, no reference.
  virtual bool independent_samples() const { return true; }
  // A learning algorithm's weight for iteration k's film in the image (unnormalised; render() divides by
  // the weights' sum per pixel): the image is sum_k w_k I_k / sum_k w_k, its variance of the mean
  // sum_k w_k^2 V_k / (sum_k w_k)^2. The weight is fixed before the iteration's own samples: it sees only
  // the previous iteration's film (null for the first) and both iterations' samples per pixel.
  virtual double iteration_weight(const Film* /*previous*/, std::uint32_t /*previous_spp*/, std::uint32_t /*spp*/,
                                  bool /*last*/) const {
    return 1.0;
  }
  // A learning algorithm's largest number of iterations in one render call (next_iteration, render.h).
  virtual int max_iterations() const { return 1; }
  // Names of the auxiliary layers the algorithm writes into the sink (layer i + 1 is names[i]).
  virtual std::vector<std::string> layers() const { return {}; }
  // The effective parameters, echoed into every result's metadata and hashed into experiment fingerprints.
  virtual json describe() const = 0;
  // Every parameter with its value, for `pathlab algorithms --params`: describe() plus the keys it leaves out
  // at their defaults (so that adding a key keeps earlier runs' fingerprints).
  virtual json parameters() const { return describe(); }

 private:
  template <typename T>
  friend std::unique_ptr<Algorithm> make_algorithm(JsonReader& r);
  AlgorithmTraits m_traits{};
};

// {key: probe} for every required parameter of an algorithm (an empty object for most).
inline json probe_params(const AlgorithmTraits& traits) {
  json p = json::object();
  for (const RequiredParam& r : traits.required) p[r.key] = r.probe;
  return p;
}

struct AlgorithmInfo {
  static constexpr const char* kKind = "algorithm";  // registry.h: error messages and JSON paths
  std::string name;
  std::string description;  // one line
  AlgorithmTraits traits;
  std::function<std::unique_ptr<Algorithm>(JsonReader&)> make;  // reads the Params; the caller calls finish()
};

// The registered algorithms. Algorithms::make(name, params, source, where) builds one; unknown names and
// parameters raise ConfigError naming `source` and the JSON path `where` (e.g. "/algorithms/2").
using Algorithms = Registry<AlgorithmInfo>;

// Self-registration, one line at the end of an algorithm file (the traits come from Type::kTraits):
//   PATHLAB_REGISTER_ALGORITHM(V11Shared, "v1.1", "one-line description");
template <typename T>
std::unique_ptr<Algorithm> make_algorithm(JsonReader& r) {
  auto t = std::make_unique<T>(T::Params::read(r));
  std::unique_ptr<Algorithm> a;
  // An algorithm whose parameters make it learn (v1.1 with a learnt roulette) says so per instance.
  if constexpr (requires(const T& x) { x.learns(); }) {
    const bool learns = t->learns();
    a = std::move(t);
    a->m_traits = T::kTraits;
    a->m_traits.learns = a->m_traits.learns || learns;
  } else {
    a = std::move(t);
    a->m_traits = T::kTraits;
  }
  return a;
}
#define PATHLAB_REGISTER_ALGORITHM(Type, name, description) \
  static const bool registered_##Type =                     \
      ::pathlab::Algorithms::add({name, description, Type::kTraits, &::pathlab::make_algorithm<Type>})

}  // namespace pathlab
