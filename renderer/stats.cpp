#include "stats.h"

namespace pathlab {

void PathCounters::add(const PathCounters& o) {
  camera_rays += o.camera_rays;
  shadow_rays += o.shadow_rays;
  indirect_rays += o.indirect_rays;
  light_rays += o.light_rays;
  light_vertices += o.light_vertices;
  light_samples += o.light_samples;
  vertices += o.vertices;
  bounces += o.bounces;
  rr_terminations += o.rr_terminations;
  depth_cap_hits += o.depth_cap_hits;
}

void RenderStats::merge(const RenderStats& o) {
  paths.add(o.paths);
  samples += o.samples;
  nan_samples += o.nan_samples;
  inf_samples += o.inf_samples;
  negative_samples += o.negative_samples;
  invalid_splats += o.invalid_splats;
  for (std::size_t i = 0; i < kHistogramBins; ++i) path_length_histogram[i] += o.path_length_histogram[i];
  wall_seconds += o.wall_seconds;
  cpu_seconds += o.cpu_seconds;
  iterations.insert(iterations.end(), o.iterations.begin(), o.iterations.end());
  if (!o.pass.is_null()) pass = o.pass;
  if (!o.adaptive.is_null()) adaptive = o.adaptive;
}

double RenderStats::mean_path_length() const {
  return samples ? static_cast<double>(paths.vertices) / static_cast<double>(samples) : 0.0;
}

nlohmann::json RenderStats::to_json() const {
  const double n = samples ? static_cast<double>(samples) : 1.0;
  nlohmann::json j = {
      {"samples", samples},
      {"rays",
       {{"camera", paths.camera_rays},
        {"shadow", paths.shadow_rays},
        {"indirect", paths.indirect_rays},
        {"light", paths.light_rays},
        {"total", total_rays()}}},
      {"rays_per_sample", static_cast<double>(total_rays()) / n},
      {"light_samples", paths.light_samples},
      {"vertices", paths.vertices},
      {"light_vertices", paths.light_vertices},
      {"bounces", paths.bounces},
      {"rays_per_bounce", paths.bounces ? static_cast<double>(paths.light_samples + paths.indirect_rays) /
                                              static_cast<double>(paths.bounces)
                                        : 0.0},
      {"mean_path_length", mean_path_length()},
      {"rr_terminations", paths.rr_terminations},
      {"depth_cap_hits", paths.depth_cap_hits},
      {"invalid_samples", {{"nan", nan_samples}, {"inf", inf_samples}, {"negative", negative_samples}}},
      {"invalid_splats", invalid_splats},
      {"path_length_histogram", path_length_histogram},
      {"wall_seconds", wall_seconds},
      {"cpu_seconds", cpu_seconds},
      {"mrays_per_second", wall_seconds > 0.0 ? static_cast<double>(total_rays()) / wall_seconds * 1e-6 : 0.0},
  };
  if (!iterations.empty()) {
    nlohmann::json its = nlohmann::json::array();
    for (const Iteration& it : iterations)
      its.push_back({{"spp", it.spp},
                     {"wall_seconds", it.wall_seconds},
                     {"prepare_seconds", it.prepare_seconds},
                     {"weight", it.weight}});
    j["iterations"] = its;
  }
  if (!pass.is_null()) j["pass"] = pass;
  if (!adaptive.is_null()) j["adaptive"] = adaptive;
  return j;
}

}  // namespace pathlab
