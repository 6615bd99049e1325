// One render as a front end asks for it: the `pathlab render` command and the Python module both go through
// here, so the same request renders the same pixels. prepare_render() builds and validates the algorithm and
// the sampler (a ConfigError names the front end's own argument); render_job() renders the scene at the
// request's resolution and crop, with the algorithm's layer images, and can be cancelled.
#pragma once

#include <atomic>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "algorithm.h"
#include "film.h"
#include "render.h"
#include "scene.h"
#include "stats.h"

namespace pathlab {

struct RenderJob {
  SceneDesc scene;  // its width, height and crop are the ones rendered
  std::string algorithm;
  json params = json::object();
  SamplerSpec sampler;
  std::uint32_t spp = 16;
  std::uint64_t seed = 0;
  int threads = 0;  // 0: all hardware threads
  RenderSettings::PixelFilter filter = RenderSettings::PixelFilter::Box;
  bool variance = false;      // the per-pixel variance of the mean is wanted
  AdaptiveSettings adaptive;  // adaptive sampling (adaptive.h), validated by the front end; spp is the maximum
};

// A front end's resolution override: width and height in pixels, 0 keeping the scene's; a width alone sets the
// height by the scene's aspect ratio (rounded, at least 1), and a height alone keeps the scene's width.
void set_resolution(SceneDesc& scene, int width, int height);

// What the front end calls the job's fields, for its one-line messages.
struct RenderJobNames {
  std::string params = "--set", sampler = "--sampler", variance = "--variance", seed = "--seed",
              adaptive = "--adaptive-mode";
};

// Builds the algorithm with its parameters and validates the sampler; a variance wanted of samples that are
// not independent (a correlated sampler, or an algorithm whose samples share per-render state) is refused, and
// so is adaptive sampling with a learning or light-tracing algorithm or the stratified sampler.
std::unique_ptr<Algorithm> prepare_render(const RenderJob& job, const RenderJobNames& names);

struct RenderedImage {
  Film film;
  std::vector<Film> layers;  // one per Algorithm::layers() entry
  std::vector<std::string> layer_names;
  RenderStats stats;
};

// Renders the job with the algorithm prepare_render() made for it. progress gets the finished fraction; when
// *cancel becomes true, render() stops and throws RenderCancelled.
RenderedImage render_job(const RenderJob& job, const Algorithm& algorithm,
                         const std::function<void(double)>& progress = {}, const std::atomic<bool>* cancel = nullptr);

}  // namespace pathlab
