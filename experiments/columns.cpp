#include "columns.h"

#include "csv.h"

namespace pathlab::experiments {

const std::vector<Column>& run_columns() {
  using R = const RunContext&;
  static const std::vector<Column> cols = {
      {"experiment", "experiment name", Column::Kind::Text, [](R r) { return r.config.name; }},
      {"scene", "scene file stem", Column::Kind::Text, [](R r) { return r.scene; }},
      {"algorithm", "registered algorithm name", Column::Kind::Text, [](R r) { return r.algorithm.algorithm; }},
      {"label", "the algorithm entry's label (unique per experiment; names the sampler unless only the default)",
       Column::Kind::Text, [](R r) { return r.algorithm.label; }},
      {"sampler", "registered sampler name (pathlab samplers)", Column::Kind::Text,
       [](R r) { return r.algorithm.sampler.name; }},
      {"mode", "equal-spp, equal-time or time-to-error", Column::Kind::Text,
       [](R r) {
         return std::string(r.config.time_to_error ? "time-to-error"
                            : r.config.equal_time  ? "equal-time"
                                                   : "equal-spp");
       }},
      {"budget_s", "time budget in seconds (equal-time), 0 otherwise", Column::Kind::Number,
       [](R r) { return fmt(r.point.budget); }},
      {"target_relmse", "the relMSE the run rendered to (time-to-error), 0 otherwise", Column::Kind::Number,
       [](R r) { return fmt(r.point.target); }},
      {"reached", "time-to-error: 1 when the run reached its target, 0 when it stopped at max_seconds; 0 otherwise",
       Column::Kind::Integer, [](R r) { return std::string(r.reached ? "1" : "0"); }},
      {"spp",
       "samples per pixel rendered (reached, in equal-time and time-to-error mode; the maximum with adaptive sampling)",
       Column::Kind::Integer, [](R r) { return fmt(static_cast<std::uint64_t>(r.spp)); }},
      {"trial", "trial index, 0-based", Column::Kind::Integer, [](R r) { return std::to_string(r.trial); }},
      {"seed", "seed of the trial's random streams", Column::Kind::Integer, [](R r) { return fmt(r.seed); }},
      {"width", "image width", Column::Kind::Integer, [](R r) { return std::to_string(r.film.width()); }},
      {"height", "image height", Column::Kind::Integer, [](R r) { return std::to_string(r.film.height()); }},
      {"mse", "mean squared error over pixels and channels", Column::Kind::Number,
       [](R r) { return fmt(r.metrics.mse); }},
      {"rmse", "sqrt(mse)", Column::Kind::Number, [](R r) { return fmt(r.metrics.rmse); }},
      {"relmse", "mean (x - r)^2 / (r + 0.01)^2", Column::Kind::Number, [](R r) { return fmt(r.metrics.relmse); }},
      {"mae", "mean absolute error", Column::Kind::Number, [](R r) { return fmt(r.metrics.mae); }},
      {"bias", "mean signed error x - r (a bias estimate)", Column::Kind::Number,
       [](R r) { return fmt(r.metrics.bias); }},
      {"mse_corrected", "mse minus the reference's mean per-pixel variance of its mean", Column::Kind::Number,
       [](R r) { return fmt(r.metrics.mse_corrected); }},
      {"region", "the scene's measured region (the experiment's regions), empty without one", Column::Kind::Text,
       [](R r) { return r.region; }},
      {"region_mse", "mse over the region's pixels (0 without one)", Column::Kind::Number,
       [](R r) { return fmt(r.region_metrics.mse); }},
      {"region_mse_corrected", "region_mse minus the reference's mean variance there", Column::Kind::Number,
       [](R r) { return fmt(r.region_metrics.mse_corrected); }},
      {"reference_noise", "the reference's mean per-pixel variance of its mean (0 when analytic)", Column::Kind::Number,
       [](R r) { return fmt(r.reference.mean_variance); }},
      {"wall_s", "wall-clock seconds of the render", Column::Kind::Number,
       [](R r) { return fmt(r.stats.wall_seconds); }},
      {"cpu_s", "process CPU seconds of the render", Column::Kind::Number,
       [](R r) { return fmt(r.stats.cpu_seconds); }},
      {"samples", "camera samples traced", Column::Kind::Integer, [](R r) { return fmt(r.stats.samples); }},
      {"camera_rays_pp", "camera rays per pixel", Column::Kind::Number,
       [](R r) { return fmt(static_cast<double>(r.stats.paths.camera_rays) / r.pixels()); }},
      {"shadow_rays_pp", "shadow rays per pixel", Column::Kind::Number,
       [](R r) { return fmt(static_cast<double>(r.stats.paths.shadow_rays) / r.pixels()); }},
      {"indirect_rays_pp", "indirect (BRDF-sampled) rays per pixel", Column::Kind::Number,
       [](R r) { return fmt(static_cast<double>(r.stats.paths.indirect_rays) / r.pixels()); }},
      {"light_rays_pp", "light-subpath rays per pixel (bdpt; its connections count as shadow rays)",
       Column::Kind::Number, [](R r) { return fmt(static_cast<double>(r.stats.paths.light_rays) / r.pixels()); }},
      {"rays_pp", "all rays per pixel", Column::Kind::Number, [](R r) { return fmt(r.rays_pp()); }},
      {"rays_per_bounce", "(luminaire samples + indirect rays) per bounce: the design figure (2 for v1.1, 3 for v1.0m)",
       Column::Kind::Number,
       [](R r) { return fmt(r.per_bounce(r.stats.paths.light_samples + r.stats.paths.indirect_rays)); }},
      {"shadow_rays_per_bounce",
       "shadow rays actually traced per bounce (a light sample that cannot contribute traces none)",
       Column::Kind::Number, [](R r) { return fmt(r.per_bounce(r.stats.paths.shadow_rays)); }},
      {"mean_path_length", "surface hits per camera sample", Column::Kind::Number,
       [](R r) { return fmt(r.stats.mean_path_length()); }},
      {"light_path_length", "light-subpath vertices per camera sample, the light point included (bdpt)",
       Column::Kind::Number,
       [](R r) {
         return fmt(r.stats.samples ? static_cast<double>(r.stats.paths.light_vertices) / r.stats.samples : 0.0);
       }},
      {"mrays_per_s", "million rays per wall-clock second", Column::Kind::Number,
       [](R r) {
         const RenderStats& s = r.stats;
         return fmt(s.wall_seconds > 0 ? static_cast<double>(s.total_rays()) / s.wall_seconds * 1e-6 : 0.0);
       }},
      {"invalid_samples", "NaN, Inf or negative samples (excluded from the image)", Column::Kind::Integer,
       [](R r) { return fmt(r.stats.invalid_samples()); }},
      {"depth_cap_hits", "paths cut by a depth cap (truncation bias)", Column::Kind::Integer,
       [](R r) { return fmt(r.stats.paths.depth_cap_hits); }},
      {"efficiency_time", "1 / (mse x wall_s): what a user waits for", Column::Kind::Number,
       [](R r) {
         const double mse = r.metrics.mse, t = r.stats.wall_seconds;
         return fmt(mse > 0 && t > 0 ? 1.0 / (mse * t) : 0.0);
       }},
      {"efficiency_rays", "1 / (mse x rays_pp): deterministic for fixed seeds", Column::Kind::Number,
       [](R r) {
         const double mse = r.metrics.mse, rays = r.rays_pp();
         return fmt(mse > 0 && rays > 0 ? 1.0 / (mse * rays) : 0.0);
       }},
      {"fingerprint", "hash of everything that determines the run's metrics (for resuming)", Column::Kind::Text,
       [](R r) { return r.fingerprint; }},
  };
  return cols;
}

json columns_json() {
  json out = json::array();
  for (const auto& c : run_columns())
    out.push_back({{"name", c.name}, {"meaning", c.meaning}, {"kind", kind_name(c.kind)}});
  return out;
}

const char* kind_name(Column::Kind k) {
  return k == Column::Kind::Text ? "text" : k == Column::Kind::Integer ? "integer" : "number";
}

}  // namespace pathlab::experiments
