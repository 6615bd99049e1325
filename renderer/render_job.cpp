#include "render_job.h"

#include <algorithm>
#include <cmath>

namespace pathlab {

void set_resolution(SceneDesc& scene, int width, int height) {
  if (width > 0 && height <= 0)  // the scene's aspect ratio, rounded, at least one pixel
    height = std::max(1, static_cast<int>(std::lround(static_cast<double>(width) * scene.height / scene.width)));
  if (width > 0) scene.width = width;
  if (height > 0) scene.height = height;
}

std::unique_ptr<Algorithm> prepare_render(const RenderJob& job, const RenderJobNames& names) {
  auto algorithm = Algorithms::make(job.algorithm, job.params, names.params, "");
  validate_sampler(job.sampler, names.sampler);
  // The per-pixel sample variance / N is the variance of the mean only for independent samples.
  if (job.variance && !algorithm->independent_samples())
    throw ConfigError(names.variance + ": the per-pixel variance of the mean needs independent samples; these " +
                      "parameters of " + job.algorithm + " share per-render state between samples (render several " +
                      names.seed + " values instead)");
  if (job.variance && !Samplers::info(job.sampler.name).independence.within_pixel)
    throw ConfigError(names.variance + ": the per-pixel variance of the mean needs independent samples; sampler \"" +
                      job.sampler.name + "\" correlates a pixel's samples (render several " + names.seed +
                      " values and take the variance across them)");
  if (job.adaptive.enabled()) {
    const AlgorithmTraits& t = algorithm->traits();
    if (t.learns || t.light_tracing)
      throw ConfigError(names.adaptive + ": adaptive sampling needs a pixel's samples to be its own; " + job.algorithm +
                        (t.learns ? " with these parameters learns from its samples across pixels"
                                  : " splats light-tracing samples into other pixels"));
    if (job.sampler.name == "stratified")
      throw ConfigError(names.adaptive + ": adaptive sampling cannot use the stratified sampler, whose strata need " +
                        "each pixel's sample count before its first sample (use independent or sobol)");
  }
  return algorithm;
}

RenderedImage render_job(const RenderJob& job, const Algorithm& algorithm, const std::function<void(double)>& progress,
                         const std::atomic<bool>* cancel) {
  const Scene scene{SceneDesc(job.scene)};
  RenderedImage out{make_film(scene), {}, algorithm.layers(), RenderStats()};
  RenderSettings st;
  st.spp = job.spp;
  st.seed = job.seed;
  st.threads = job.threads;
  st.sampler = job.sampler;
  st.filter = job.filter;
  st.progress = progress;
  st.cancel = cancel;
  st.adaptive = job.adaptive;
  if (!out.layer_names.empty()) st.layers = &out.layers;
  out.stats = render(scene, algorithm, st, out.film);
  return out;
}

}  // namespace pathlab
