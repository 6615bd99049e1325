// `pathlab experiment`: runs an experiment locally, lists its jobs, or runs one job of a sharded run.
#include <algorithm>
#include <iostream>
#include <memory>

#include "commands.h"
#include "csv.h"
#include "driver.h"
#include "plan.h"

namespace pathlab {

namespace {
struct ExperimentOptions {
  std::string config, out, cache = "results/cache", committed = "results";
  bool fresh = false, list_jobs = false, report = false, post_hoc = false;
  std::int64_t max_runs = -1, job = -1;
  int threads = -1;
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
      else if (k == "spp" && config.time_to_error && j["kind"] == "run")
        r.push_back("relMSE<=" + experiments::fmt(j["target_relmse"].get<double>()));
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
  std::cout << "# " << plan["reference_jobs"].get<std::size_t>() << " reference jobs, "
            << plan["run_jobs"].get<std::size_t>() << " run jobs; run one with --job N\n";
}

}  // namespace

void add_experiment_command(CLI::App& app) {
  auto o = std::make_shared<ExperimentOptions>();
  auto* cmd = app.add_subcommand("experiment", "Run an experiment: spp sweeps against cached references, CSV out");
  cmd->add_option("config", o->config, "Experiment file (JSON)")->required();
  cmd->add_option("--out", o->out, "Output folder (default results/<experiment name>)");
  cmd->add_option("--cache", o->cache, "Reference cache folder (default results/cache)");
  cmd->add_flag("--fresh", o->fresh, "Start over instead of skipping the finished runs");
  cmd->add_flag("--post-hoc", o->post_hoc,
                "Render expectations changed after runs of the experiment's seed existed (this folder's, or a "
                "committed folder's of the same experiment); the check reports every changed one post hoc");
  cmd->add_option("--committed", o->committed,
                  "The committed output folders a registration is held against (default results)");
  cmd->add_flag("--report", o->report,
                "When complete, also write the plots and OUT/report.html (pathlab plot, report)");
  auto* max_runs = cmd->add_option("--max-runs", o->max_runs, "Stop after this many new runs (resumable; for tests)");
  cmd->add_option("--threads", o->threads, "Render threads (overrides the config's threads; 0: all)")
      ->check(CLI::NonNegativeNumber);
  auto* list = cmd->add_flag("--list-jobs", o->list_jobs,
                             "Print the experiment's jobs (index, kind, scene, algorithm, spp, trial) and exit");
  auto* job =
      cmd->add_option("--job", o->job, "Run only job N of --list-jobs and write its shard OUT/shards/job-N.json")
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
    opt.post_hoc = o->post_hoc;
    opt.committed_dir = o->committed;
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
    if (o->report && r.complete) {
      const std::string dir = r.out_dir.string();
      if (run_analysis("plot", {dir}) != 0 || run_analysis("report", {dir}) != 0)
        throw std::runtime_error("the plots or the report of " + dir + " could not be written");
    }
  });
}

}  // namespace pathlab
