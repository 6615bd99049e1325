// An experiment as a list of independent jobs, the unit of both the local driver and a Slurm sweep.
// Jobs 0..R-1 render the references (one per scene whose reference is not analytic); jobs R.. are the
// runs, one per (scene, algorithm, spp or time budget, trial) in that nesting order. A run job names the
// reference job it waits for. The plan is a pure function of the config and the scene files' bytes, so
// every array task of a sweep computes the same plan and `--job N` means the same job everywhere.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "config.h"
#include "experiment_config.h"
#include "scene.h"

namespace pathlab::experiments {

// One point of the sweep: an spp count (equal-spp mode), a time budget in seconds (equal-time mode) or a relMSE
// target (time-to-error mode).
struct SweepPoint {
  std::uint32_t spp = 0;
  double budget = 0.0;
  double target = 0.0;
};

struct Job {
  enum class Kind { Reference, Run };
  Kind kind = Kind::Run;
  std::size_t scene = 0;
  std::size_t algorithm = 0, point = 0;  // runs only
  int trial = 0;                         // runs only
  std::uint64_t seed = 0;                // the random streams' seed
  std::string fingerprint;               // runs: everything that determines the metrics; references: cache key
  std::optional<std::size_t> needs;      // runs: the reference job this one waits for
};

struct ExperimentPlan {
  std::vector<SweepPoint> points;
  std::vector<std::string> scene_names;     // file stems
  std::vector<SceneDesc> scenes;            // parsed once, at the experiment's resolution and crop
  std::vector<std::string> scene_hashes;    // of the scene file and the files it includes
  std::vector<std::string> reference_keys;  // per scene: cache key, or "analytic"
  std::vector<std::uint32_t> spp_scale;     // per scene: its factor on every swept spp (spp_scale), 1 if none
  std::vector<Job> jobs;
  std::size_t reference_jobs = 0;  // jobs [0, reference_jobs) are references

  std::size_t run_jobs() const { return jobs.size() - reference_jobs; }
  // The sweep point a run job renders: its point, with the spp scaled for its scene.
  SweepPoint point_of(const Job& j) const {
    SweepPoint pt = points[j.point];
    pt.spp *= spp_scale[j.scene];
    return pt;
  }
};

ExperimentPlan plan_experiment(const ExperimentConfig& config);

// The scene of `file` at the experiment's resolution and crop.
SceneDesc load_at_resolution(const ExperimentConfig& config, const std::filesystem::path& file);

// The plan as JSON (plan.json of a sharded output folder; `--list-jobs` prints the same facts).
json plan_to_json(const ExperimentConfig& config, const ExperimentPlan& plan);

// OUT/shards/job-N.json, where a sharded run keeps job N's result.
std::filesystem::path shard_path(const std::filesystem::path& out_dir, std::size_t job);
// Writes OUT/plan.json unless it already holds this plan.
void write_plan(const ExperimentConfig& config, const ExperimentPlan& plan, const std::filesystem::path& out_dir);

}  // namespace pathlab::experiments
