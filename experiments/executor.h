// The job executor: the one code path that renders a job of a plan, for a local run and for `--job N`.
#pragma once

#include <cstddef>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "driver_options.h"
#include "experiment_config.h"
#include "plan.h"
#include "reference.h"
#include "region_means.h"
#include "scene.h"

namespace pathlab::experiments {

// The output folder: --out, else results/<name>.
std::filesystem::path output_dir(const ExperimentConfig& c, const DriverOptions& opt);

// Executes the jobs of one plan. Each scene is built once per process from the plan's parsed
// description, and its reference obtained once.
class JobExecutor {
 public:
  JobExecutor(const ExperimentConfig& c, const ExperimentPlan& p, const DriverOptions& opt);

  const std::filesystem::path& out_dir() const { return m_out; }

  // Job n's result as a shard: {job, kind, scene, fingerprint, reference, row (runs)}; `line` gets one
  // line for the log. A run needs its scene's reference: rendered here if may_render_reference, else it
  // must be in the cache.
  json execute(std::size_t n, bool may_render_reference, std::string* line);

 private:
  const Scene& scene(std::size_t si);
  const ShapeRegions& shape_regions_of(std::size_t si);
  const Reference& reference(std::size_t si, bool may_render);
  json run_shard(const Job& j, const Reference& ref, json shard, std::string* line);

  const ExperimentConfig& m_c;
  const ExperimentPlan& m_p;
  const DriverOptions& m_opt;
  std::filesystem::path m_out;
  std::vector<std::optional<Scene>> m_scenes;
  std::vector<std::optional<Reference>> m_refs;
  std::map<std::size_t, json> m_second;  // by scene: the second reference's record
  std::vector<std::optional<ShapeRegions>> m_shape_regions;
};

}  // namespace pathlab::experiments
