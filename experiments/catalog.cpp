#include "catalog.h"

#include <algorithm>
#include <filesystem>
#include <vector>

#include "algorithm.h"
#include "check_config.h"
#include "columns.h"
#include "experiment_config.h"
#include "region_means.h"
#include "sampler.h"
#include "scene_loader.h"
#include "version.h"

namespace pathlab::experiments {

namespace fs = std::filesystem;

namespace {

// An algorithm's effective parameters with every default filled in; a required parameter
// (AlgorithmTraits::required) has no default and is shown as "required".
json default_params(const AlgorithmInfo& info) {
  json p = Algorithms::make(info.name, probe_params(info.traits), "defaults")->parameters();
  for (const RequiredParam& r : info.traits.required) p[r.key] = "required";
  return p;
}

json traits_json(const std::string& name, const AlgorithmInfo& info) {
  return {{"name", name},
          {"description", info.description},
          {"unbiased", info.traits.unbiased},
          {"samples_lights", info.traits.samples_lights},
          {"light_tracing", info.traits.light_tracing},
          {"rung", info.traits.rung},
          {"required", probe_params(info.traits)}};
}

json check_defaults() {
  json d = check_settings(json());
  d["expectations"] = default_expectations();
  d["slope_margin"] = kSlopeMargin;
  return d;
}

// What the plots and tables assume where a folder says nothing: the sampler of a run without one (the
// experiment's default, SamplerSpec's), and the algorithm costs.md normalises efficiencies to (the ladder's
// BRDF-sampling rung, the best estimator without luminaire samples).
json analysis_defaults() { return {{"sampler", SamplerSpec().name}, {"efficiency_baseline", "v0.75"}}; }

json agreement_defaults() {
  json d = agreement_settings(json());
  d["tolerance_max"] = kAgreementToleranceMax;
  return d;
}

}  // namespace

json algorithms_json() {
  json out = json::array();
  for (const auto& [name, info] : Algorithms::entries()) {
    json a = traits_json(name, info);
    a["params"] = default_params(info);
    out.push_back(std::move(a));
  }
  return out;
}

json samplers_json() {
  json out = json::array();
  for (const auto& [name, info] : Samplers::entries())
    out.push_back({{"name", name},
                   {"description", info.description},
                   {"independent", info.independence.within_pixel},
                   {"independent_pixels", info.independence.across_pixels}});
  return out;
}

json catalog_facts() {
  json algorithms = json::array();
  for (const auto& [name, info] : Algorithms::entries()) algorithms.push_back(traits_json(name, info));
  return {{"renderer_version", kRendererVersion}, {"algorithms", std::move(algorithms)},
          {"samplers", samplers_json()},          {"pixel_groups", kRegionGroups},
          {"check_defaults", check_defaults()},   {"agreement_defaults", agreement_defaults()},
          {"defaults", analysis_defaults()}};
}

json scenes_json(const std::string& dir, const std::string& key) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw ConfigError(dir + ": " + key + ": expected a folder of scene files");
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().extension() == ".json") files.push_back(e.path());
  // By name (the file's stem: "cornell-many-lights" before "cornell-many-lights-1024").
  std::sort(files.begin(), files.end(), [](const fs::path& a, const fs::path& b) { return a.stem() < b.stem(); });
  json out = json::array();
  for (const auto& f : files) {
    const SceneDesc d = load_scene_desc(f);
    out.push_back({{"name", f.stem().string()},
                   {"path", f.string()},
                   {"width", d.width},
                   {"height", d.height},
                   {"purpose", d.purpose}});
  }
  return out;
}

json catalog_json() {
  json c = catalog_facts();
  c["algorithms"] = algorithms_json();
  c["columns"] = columns_json();
  return c;
}

}  // namespace pathlab::experiments
