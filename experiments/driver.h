// The experiment driver: renders every (scene, algorithm, spp or time budget, trial) of a config against
// its scene's reference, and writes runs.csv, summary.csv, costs.csv and manifest.json to the output
// folder. There is one way to run a job and one way to assemble the outputs: a local run executes the
// plan's jobs in this process and assembles their results as they come, a sharded run executes one job
// per process into a shard file, and `merge` assembles the shards; both go through the same code.
// Every write is atomic and runs.csv is rewritten after a run when a second has passed since it was last
// written, so a killed experiment loses at most the runs of its last second; rerunning the config skips
// the finished runs.
#pragma once

#include <atomic>
#include <filesystem>
#include <functional>
#include <iosfwd>
#include <string>
#include <vector>

#include "columns.h"
#include "driver_options.h"
#include "experiment_config.h"
#include "plan.h"

namespace pathlab::experiments {

struct DriverResult {
  std::size_t runs_total = 0, runs_done_now = 0, runs_reused = 0;
  std::filesystem::path out_dir;
  bool complete = false;
};

// Runs every job of the plan in this process, references first (a local run).
DriverResult run_experiment(const ExperimentConfig& config, const DriverOptions& options);

// One job of a sharded sweep (`pathlab experiment CONFIG --job N`, one Slurm array task): writes the
// plan to OUT/plan.json and the job's result to its shard OUT/shards/job-N.json. A reference job renders
// into the cache (or finds it there); a run job needs its reference in the cache and raises ConfigError
// naming the reference job otherwise. A shard whose fingerprint matches is kept unless options.fresh.
struct JobResult {
  std::filesystem::path out_dir, shard;
  bool reused = false;
  std::string description;  // one line for the log
};
JobResult run_job(const ExperimentConfig& config, const DriverOptions& options, std::int64_t job);

// `pathlab merge DIR`: assembles the shards of DIR/plan.json into the runs.csv, summary.csv, costs.csv
// and manifest.json a local run writes (the same rows, made by the same code, in the same order). A
// shard that is missing or whose fingerprint no longer matches the plan counts as missing; then only
// runs.csv (the runs present) and manifest.json are written.
struct MergeResult {
  std::size_t runs_total = 0, runs_merged = 0;
  std::vector<std::size_t> missing_runs, missing_references;
  bool complete = false;
};
MergeResult merge_shards(const std::filesystem::path& dir);

}  // namespace pathlab::experiments
