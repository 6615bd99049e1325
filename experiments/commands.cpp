// `pathlab experiment`, `merge`, `slurm`, `plot` and `check`.
#include "commands.h"

#include <unistd.h>

#include <iostream>

#include "csv.h"
#include "driver.h"
#include "plan.h"
#include "progress.h"
#include "slurm.h"

#include <algorithm>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <stdexcept>

namespace pathlab {

namespace {
struct ExperimentOptions {
  std::string config, out, cache = "results/cache";
  bool fresh = false, list_jobs = false;
  std::int64_t max_runs = -1, job = -1;
  int threads = -1;
};

struct SlurmCommandOptions {
  std::string config, out, cache = "results/cache";
  experiments::SlurmOptions slurm;
  bool submit = false;
};

experiments::ExperimentConfig load_with_threads(const std::string& file, int threads) {
  auto config = experiments::load_experiment(file);
  if (threads >= 0) config.threads = threads;
  return config;
}

std::string column(std::string s, std::size_t width) {
  if (s.size() < width) s.append(width - s.size(), ' ');
  return s;
}

// `--list-jobs`: one line per job, aligned columns.
void print_jobs(const experiments::ExperimentConfig& config) {
  const json plan = experiments::plan_to_json(config, experiments::plan_experiment(config));
  const std::vector<std::string> keys = {"job", "kind", "scene", "algorithm", "label", "spp", "trial", "needs"};
  std::vector<std::vector<std::string>> rows{keys};
  for (const json& j : plan["jobs"]) {
    std::vector<std::string> r;
    for (const auto& k : keys) {
      const json& v = j[k];
      if (k == "spp" && config.equal_time && j["kind"] == "run")
        r.push_back(experiments::fmt(j["budget_s"].get<double>()) + "s");
      else
        r.push_back(v.is_null() ? "-" : v.is_string() ? v.get<std::string>() : v.dump());
    }
    rows.push_back(r);
  }
  std::vector<std::size_t> width(keys.size(), 0);
  for (const auto& r : rows)
    for (std::size_t k = 0; k < r.size(); ++k) width[k] = std::max(width[k], r[k].size());
  for (const auto& r : rows) {
    std::string line;
    for (std::size_t k = 0; k < r.size(); ++k) line += k + 1 < r.size() ? column(r[k], width[k] + 2) : r[k];
    std::cout << line << "\n";
  }
  std::cout << "# " << plan["reference_jobs"].get<std::size_t>() << " reference jobs, " << plan["run_jobs"].get<std::size_t>()
            << " run jobs; run one with --job N\n";
}

// plot and check are Python programs under analysis/ that read only the result files; the binary hands
// over to Debian's interpreter (which has numpy and matplotlib), keeping one command-line interface.
[[noreturn]] void exec_analysis(const std::string& script, const std::string& dir) {
  const std::string path = std::string(PATHLAB_ANALYSIS_DIR) + "/" + script;
  const char* python = "/usr/bin/python3";
  execl(python, python, path.c_str(), dir.c_str(), static_cast<char*>(nullptr));
  throw std::runtime_error(std::string("cannot run ") + python + " " + path + ": " + std::strerror(errno));
}

// plot and check: the analysis scripts, given the experiment's output folder.
void add_analysis_commands(CLI::App& app) {
  auto dir = std::make_shared<std::string>();
  auto* plot = app.add_subcommand("plot", "Regenerate an experiment's plots and cost tables from its CSV files (DIR/plots/)");
  plot->add_option("dir", *dir, "Experiment output folder")->required();
  plot->callback([dir] { exec_analysis("plot.py", *dir); });
  auto* check = app.add_subcommand("check", "Regression check: paired tests of each scene's expectations (Holm, alpha 0.01); exit 0 when all hold");
  check->add_option("dir", *dir, "Experiment output folder")->required();
  check->callback([dir] { exec_analysis("check.py", *dir); });
}

void add_run_command(CLI::App& app) {
  auto o = std::make_shared<ExperimentOptions>();
  auto* cmd = app.add_subcommand("experiment", "Run an experiment: spp sweeps against cached references, CSV out");
  cmd->add_option("config", o->config, "Experiment file (JSON)")->required();
  cmd->add_option("--out", o->out, "Output folder (default results/<experiment name>)");
  cmd->add_option("--cache", o->cache, "Reference cache folder (default results/cache)");
  cmd->add_flag("--fresh", o->fresh, "Start over instead of skipping the finished runs");
  auto* max_runs = cmd->add_option("--max-runs", o->max_runs, "Stop after this many new runs (resumable; for tests)");
  cmd->add_option("--threads", o->threads, "Render threads (overrides the config's threads; 0: all)")->check(CLI::NonNegativeNumber);
  auto* list = cmd->add_flag("--list-jobs", o->list_jobs, "Print the experiment's jobs (index, kind, scene, algorithm, spp, trial) and exit");
  auto* job = cmd->add_option("--job", o->job, "Run only job N of --list-jobs and write its shard OUT/shards/job-N.json")
      ->excludes(list)
      ->excludes(max_runs);
  cmd->callback([o, job] {
    const auto config = load_with_threads(o->config, o->threads);
    if (o->list_jobs) {
      print_jobs(config);
      return;
    }
    experiments::DriverOptions opt;
    opt.out_dir = o->out;
    opt.cache_dir = o->cache;
    opt.fresh = o->fresh;
    opt.max_runs = o->max_runs;
    opt.log = &std::cerr;
    if (job->count() > 0) {
      const auto r = experiments::run_job(config, opt, o->job);
      std::cout << "job " << o->job << ": " << (r.reused ? "already done" : r.description) << "; shard "
                << r.shard.string() << "\n";
      return;
    }
    const auto r = experiments::run_experiment(config, opt);
    std::cout << "experiment " << config.name << ": " << r.runs_done_now << " runs rendered, " << r.runs_reused
              << " reused, " << (r.complete ? "complete" : "incomplete (rerun to continue)") << "; outputs in "
              << r.out_dir.string() << "/\n";
  });
}

void add_merge_command(CLI::App& app) {
  auto dir = std::make_shared<std::string>();
  auto* merge = app.add_subcommand("merge", "Assemble the shards of a sharded experiment (--job, Slurm) into runs.csv, summary.csv, costs.csv");
  merge->add_option("dir", *dir, "Experiment output folder (with plan.json and shards/)")->required();
  merge->callback([dir] {
    const auto r = experiments::merge_shards(*dir);
    if (!r.complete) {
      std::string missing;
      for (std::size_t i = 0; i < r.missing_runs.size() && i < 20; ++i) missing += (i ? " " : "") + std::to_string(r.missing_runs[i]);
      if (r.missing_runs.size() > 20) missing += " ...";
      std::cerr << "pathlab merge: " << *dir << ": " << r.missing_runs.size() << " of " << r.runs_total
                << " run jobs have no current shard (jobs " << missing << "); runs.csv holds the other "
                << r.runs_merged << "\n";
      std::exit(1);
    }
    std::cout << "merge: " << r.runs_merged << " runs; runs.csv, summary.csv, costs.csv in " << *dir << "/\n";
  });
}

void add_slurm_command(CLI::App& app) {
  auto so = std::make_shared<SlurmCommandOptions>();
  auto* slurm = app.add_subcommand("slurm", "Write (and with --submit, submit) the sbatch scripts of an experiment: reference array, run arrays, merge");
  slurm->add_option("config", so->config, "Experiment file (JSON)")->required();
  slurm->add_option("--out", so->out, "Output folder (default results/<experiment name>); the scripts go to OUT/slurm/");
  slurm->add_option("--cache", so->cache, "Reference cache folder (default results/cache)");
  slurm->add_option("--partition", so->slurm.partition, "Slurm partition (default: the cluster's default)");
  slurm->add_option("--time", so->slurm.time_limit, "Time limit per task (MINUTES, HH:MM:SS or D-HH:MM:SS)");
  slurm->add_option("--cpus", so->slurm.cpus, "CPUs per run task (default 1)");
  auto* ref_cpus = slurm->add_option("--reference-cpus", so->slurm.reference_cpus, "CPUs per reference task (default: --cpus)");
  slurm->add_option("--max-array-size", so->slurm.max_array_size, "Largest array to submit (default 1000; Slurm's MaxArraySize is 1001)");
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
              << scripts.run_arrays << " array" << (scripts.run_arrays == 1 ? "" : "s") << ", then the merge; scripts in "
              << scripts.dir.string() << "/\n";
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

}  // namespace

void add_experiment_commands(CLI::App& app) {
  add_analysis_commands(app);
  add_run_command(app);
  add_merge_command(app);
  add_slurm_command(app);
}

}  // namespace pathlab
