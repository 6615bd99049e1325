// `pathlab slurm CONFIG`: an experiment's jobs as Slurm job arrays. Writes, under OUT/slurm/:
//   references.sbatch   array task i runs reference job i (absent when every reference is analytic)
//   runs-K.sbatch       array task i runs job OFFSET_K + i: one array per scene's runs (they need one
//                       reference), split further when they exceed --max-array-size (Slurm's
//                       MaxArraySize, default 1001 tasks)
//   merge.sbatch        `pathlab merge OUT`
//   submit.sh           submits them in order: each run array with --dependency=afterok on its own
//                       reference task (JOBID_TASK; none for an analytic reference), so a scene's runs
//                       start when its reference is done, and the merge with afterok on every run array
//                       (--kill-on-invalid-dep=yes, so a failed task cancels what depends on it instead
//                       of leaving it pending forever),
//                       and records the job ids in OUT/slurm/submitted.txt
// Every path in the scripts is absolute (the binary, the config, OUT, the cache): compute nodes must see
// them under the same names (a shared file system), as Slurm sites provide.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "experiment_config.h"
#include "plan.h"

namespace pathlab::experiments {

struct SlurmOptions {
  std::filesystem::path out_dir, cache_dir;  // made absolute
  std::string partition;                     // empty: the cluster's default
  std::string time_limit;                    // empty: the partition's default
  int cpus = 1, reference_cpus = 1;          // --cpus-per-task of run and reference tasks
  std::size_t max_array_size = 1000;
};

struct SlurmScripts {
  std::filesystem::path dir, submit;
  std::vector<std::filesystem::path> files;
  std::size_t run_arrays = 0;
};

// Validates the options (ConfigError naming the option) and writes the scripts and OUT/plan.json.
SlurmScripts write_slurm_scripts(const ExperimentConfig& config, const ExperimentPlan& plan,
                                 const SlurmOptions& options);

// Runs submit.sh; returns its exit status. Raises when sbatch is not on PATH.
int submit_slurm_scripts(const SlurmScripts& scripts);

}  // namespace pathlab::experiments
