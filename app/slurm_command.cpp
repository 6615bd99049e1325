// `pathlab slurm`: writes, and with --submit submits, an experiment's sbatch scripts.
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <memory>

#include "commands.h"
#include "experiment_config.h"
#include "plan.h"
#include "slurm.h"

namespace pathlab {

namespace {
struct SlurmCommandOptions {
  std::string config, out, cache = "results/cache";
  experiments::SlurmOptions slurm;
  bool submit = false;
};
}  // namespace

void add_slurm_command(CLI::App& app) {
  auto so = std::make_shared<SlurmCommandOptions>();
  auto* slurm = app.add_subcommand(
      "slurm",
      "Write (and with --submit, submit) the sbatch scripts of an experiment: reference array, run arrays, merge");
  slurm->add_option("config", so->config, "Experiment file (JSON)")->required();
  slurm->add_option("--out", so->out,
                    "Output folder (default results/<experiment name>); the scripts go to OUT/slurm/");
  slurm->add_option("--cache", so->cache, "Reference cache folder (default results/cache)");
  slurm->add_option("--partition", so->slurm.partition, "Slurm partition (default: the cluster's default)");
  slurm->add_option("--time", so->slurm.time_limit, "Time limit per task (MINUTES, HH:MM:SS or D-HH:MM:SS)");
  slurm->add_option("--cpus", so->slurm.cpus, "CPUs per run task (default 1)");
  auto* ref_cpus =
      slurm->add_option("--reference-cpus", so->slurm.reference_cpus, "CPUs per reference task (default: --cpus)");
  slurm->add_option("--max-array-size", so->slurm.max_array_size,
                    "Largest array to submit (default 1000; Slurm's MaxArraySize is 1001)");
  slurm->add_flag("--submit", so->submit, "Submit the scripts with sbatch");
  slurm->callback([so, ref_cpus] {
    const auto config = experiments::load_experiment(so->config);
    experiments::SlurmOptions opt = so->slurm;
    if (ref_cpus->count() == 0) opt.reference_cpus = opt.cpus;
    opt.out_dir = so->out.empty() ? std::filesystem::path("results") / config.name : std::filesystem::path(so->out);
    opt.cache_dir = so->cache;
    const auto plan = experiments::plan_experiment(config);
    const auto scripts = experiments::write_slurm_scripts(config, plan, opt);
    std::cout << "slurm: " << plan.reference_jobs << " reference jobs, " << plan.run_jobs() << " run jobs in "
              << scripts.run_arrays << " array" << (scripts.run_arrays == 1 ? "" : "s")
              << ", then the merge; scripts in " << scripts.dir.string() << "/\n";
    if (!so->submit) {
      std::cout << "submit with: bash " << scripts.submit.string() << "\n";
      return;
    }
    std::cout.flush();
    const int status = experiments::submit_slurm_scripts(scripts);
    if (status != 0) {
      std::cerr << "pathlab slurm: " << scripts.submit.string() << " exited with " << status << "\n";
      std::exit(1);
    }
  });
}

}  // namespace pathlab
