#include "driver.h"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <iostream>
#include <map>
#include <tuple>

#include "assembly.h"
#include "columns.h"
#include "csv.h"
#include "executor.h"
#include "fileio.h"
#include "hash.h"
#include "metadata.h"
#include "progress.h"
#include "registration.h"
#include "render.h"
#include "stats.h"

namespace pathlab::experiments {

namespace fs = std::filesystem;

namespace {

// The output folder's lock: a local run holds it alone, the jobs of a sweep and merges share it. A second
// process that would write the folder at the same time refuses at once rather than wait: two local runs
// of one folder would render the same runs twice, or, from different configs, overwrite each other.
FileLock lock_output_dir(const fs::path& out, FileLock::Mode mode) {
  const fs::path file = out / ".pathlab.lock";
  if (auto lock = FileLock::try_lock(file, mode)) return std::move(*lock);
  const std::string holder = FileLock::holder(file);
  throw ConfigError(out.string() + ": another pathlab process" + (holder.empty() ? "" : " (" + holder + ")") +
                    (mode == FileLock::Mode::Exclusive ? " is writing this output folder"
                                                       : " is running the whole experiment in this output folder") +
                    "; wait for it to finish, or give another --out");
}

// Columns added to runs.csv after earlier files were written, with the value every run of such a file has:
// those files' rows are reused with it (an equal-spp or equal-time run has no relMSE target).
const std::map<std::string, std::string>& added_columns() {
  static const std::map<std::string, std::string> added = {{"target_relmse", "0"}, {"reached", "0"}};
  return added;
}

// The finished runs of an earlier run of this folder, as shards by job index: the rows of runs.csv whose
// fingerprint the plan still has. Its columns must be today's, but for added_columns() it may lack. A run of an
// agreement experiment is reused only with its region means (region_means.csv).
std::map<std::size_t, json> reusable_shards(const ExperimentPlan& plan, const json& plan_json, const fs::path& out) {
  std::map<std::size_t, json> shards;
  const Table old = read_csv(out / "runs.csv");
  std::vector<std::string> names;
  for (const auto& col : run_columns()) names.push_back(col.name);
  std::vector<int> source;  // per column, its index in the old file (-1: an added column it lacks)
  std::size_t found = 0;
  for (const std::string& name : names) {
    const auto at = std::find(old.columns.begin(), old.columns.end(), name);
    if (at == old.columns.end() && !added_columns().count(name)) return shards;
    source.push_back(at == old.columns.end() ? -1 : static_cast<int>(at - old.columns.begin()));
    found += at != old.columns.end();
  }
  if (found != old.columns.size() || old.columns.empty() || old.columns.back() != "fingerprint") return shards;
  const bool with_means = records_region_means(plan_json);
  std::map<std::string, json> means_of;
  if (with_means) {
    const Table old_means = read_csv(out / "region_means.csv");
    if (old_means.columns == region_mean_columns()) {
      for (const auto& r : old_means.rows) {
        json m = json::object();
        for (std::size_t k = region_mean_first_field(); k + 1 < r.size(); ++k) m[old_means.columns[k]] = r[k];
        means_of[r.back()].push_back(m);
      }
    }
  }
  std::map<std::string, const std::vector<std::string>*> by_fingerprint;
  for (const auto& r : old.rows) by_fingerprint[r.back()] = &r;
  for (std::size_t i = plan.reference_jobs; i < plan.jobs.size(); ++i)
    if (const auto it = by_fingerprint.find(plan.jobs[i].fingerprint); it != by_fingerprint.end()) {
      if (with_means && !means_of.count(it->first)) continue;
      json row = json::object();
      for (std::size_t k = 0; k < names.size(); ++k)
        row[names[k]] =
            source[k] >= 0 ? (*it->second)[static_cast<std::size_t>(source[k])] : added_columns().at(names[k]);
      shards[i] = {{"fingerprint", plan.jobs[i].fingerprint}, {"row", row}};
      if (with_means) shards[i]["region_means"] = means_of[it->first];
    }
  return shards;
}

// References first, for the scenes that still have runs to do; then the runs, in plan order, except that
// an equal-time or time-to-error experiment runs each (scene, budget, trial) of all its labels back to back: a run's
// samples depend on the machine's speed while it runs, and on a shared machine that drifts, so the runs
// a comparison pairs are rendered close together in time (the outputs are assembled in plan order).
std::vector<std::size_t> job_order(const ExperimentConfig& c, const ExperimentPlan& plan) {
  std::vector<std::size_t> order(plan.jobs.size());
  for (std::size_t n = 0; n < order.size(); ++n) order[n] = n;
  if (c.timed())
    std::stable_sort(order.begin() + static_cast<std::ptrdiff_t>(plan.reference_jobs), order.end(),
                     [&](std::size_t a, std::size_t b) {
                       const Job &x = plan.jobs[a], &y = plan.jobs[b];
                       return std::tie(x.scene, x.point, x.trial) < std::tie(y.scene, y.point, y.trial);
                     });
  return order;
}

// Whether reference job `j` is still needed: a run of its scene is not done.
bool reference_needed(const ExperimentPlan& plan, const Job& j, const std::map<std::size_t, json>& shards) {
  for (std::size_t i = plan.reference_jobs; i < plan.jobs.size(); ++i)
    if (plan.jobs[i].scene == j.scene && !shards.count(i)) return true;
  return false;
}

// The runs so far, rewritten at most once a second: assembling and writing are linear in the runs, so after
// every run they would be quadratic in a sweep of thousands of short runs.
void write_runs_so_far(const fs::path& out, const json& plan_json,
                       const std::function<const json*(std::size_t)>& shard_of,
                       std::chrono::steady_clock::time_point& last_write) {
  if (seconds_since(last_write) < 1.0) return;
  const Assembly so_far = assemble(plan_json, shard_of);
  write_csv(out / "runs.csv", so_far.runs);
  if (records_region_means(plan_json)) write_csv(out / "region_means.csv", so_far.region_means);
  last_write = std::chrono::steady_clock::now();
}

}  // namespace

DriverResult run_experiment(const ExperimentConfig& c, const DriverOptions& opt) {
  const auto t0 = std::chrono::steady_clock::now();
  const ExperimentPlan plan = plan_experiment(c);
  const json plan_json = plan_to_json(c, plan);
  JobExecutor exec(c, plan, opt);
  DriverResult result;
  result.out_dir = exec.out_dir();
  ensure_writable_directory(result.out_dir);
  const FileLock lock = lock_output_dir(result.out_dir, FileLock::Mode::Exclusive);
  // The shards of this run, in memory: the finished rows of an earlier run and the jobs executed now.
  std::map<std::size_t, json> shards;
  if (!opt.fresh) shards = reusable_shards(plan, plan_json, result.out_dir);
  // Registered before any run renders; the runs it keeps are the finished ones this plan still has.
  register_expectations(c, result.out_dir, !shards.empty(), {opt.post_hoc, opt.committed_dir});
  result.runs_total = plan.run_jobs();
  result.runs_reused = shards.size();
  auto shard_of = [&](std::size_t n) -> const json* {
    const auto it = shards.find(n);
    return it == shards.end() ? nullptr : &it->second;
  };
  auto counts = [&] { return json{{"runs_rendered_now", result.runs_done_now}, {"runs_reused", result.runs_reused}}; };

  ProgressBar bar("experiment " + c.name, opt.progress_bars && ProgressBar::stderr_is_terminal());
  const bool log = opt.log && !bar.enabled();
  auto last_write = std::chrono::steady_clock::time_point{};
  for (const std::size_t n : job_order(c, plan)) {
    const Job& j = plan.jobs[n];
    if (shards.count(n) || (j.kind == Job::Kind::Reference && !reference_needed(plan, j, shards))) continue;
    if (j.kind == Job::Kind::Run && opt.max_runs >= 0 &&
        static_cast<std::int64_t>(result.runs_done_now) >= opt.max_runs)
      break;
    if (opt.cancel && opt.cancel->load()) break;
    std::string line;
    try {
      shards[n] = exec.execute(n, /*may_render_reference=*/true, &line);
    } catch (const RenderCancelled&) {
      break;  // nothing of the abandoned job was written
    }
    if (j.kind == Job::Kind::Reference) {
      if (log) *opt.log << line << std::endl;
      continue;
    }
    ++result.runs_done_now;
    write_runs_so_far(result.out_dir, plan_json, shard_of, last_write);
    const std::size_t finished = result.runs_reused + result.runs_done_now;
    bar.update(static_cast<double>(finished) / static_cast<double>(result.runs_total));
    if (log) *opt.log << "[" << finished << "/" << result.runs_total << "] " << line << std::endl;
  }
  bar.finish();
  const Assembly a = assemble(plan_json, shard_of);
  result.complete = a.complete();
  write_outputs(result.out_dir, plan_json, a, counts(), seconds_since(t0));
  return result;
}

JobResult run_job(const ExperimentConfig& c, const DriverOptions& opt, std::int64_t index) {
  const auto t0 = std::chrono::steady_clock::now();
  const ExperimentPlan plan = plan_experiment(c);
  if (index < 0 || static_cast<std::size_t>(index) >= plan.jobs.size())
    throw ConfigError(c.file.string() + ": --job " + std::to_string(index) + ": expected a job index from 0 to " +
                      std::to_string(plan.jobs.size() - 1) + " (see --list-jobs)");
  const auto n = static_cast<std::size_t>(index);
  JobExecutor exec(c, plan, opt);
  JobResult result;
  result.out_dir = exec.out_dir();
  result.shard = shard_path(result.out_dir, n);
  ensure_writable_directory(result.out_dir);
  const FileLock lock = lock_output_dir(result.out_dir, FileLock::Mode::Shared);
  register_expectations(c, result.out_dir, !opt.fresh && has_runs(result.out_dir), {opt.post_hoc, opt.committed_dir});
  write_plan(c, plan, result.out_dir);
  ensure_writable_directory(result.shard.parent_path());
  if (!opt.fresh && fs::exists(result.shard)) {
    try {
      const json shard = load_json_file(result.shard);
      if (string_member(shard, "fingerprint") == plan.jobs[n].fingerprint &&
          (plan.jobs[n].kind == Job::Kind::Reference || shard_row(shard))) {
        result.reused = true;
        return result;
      }
    } catch (const ConfigError&) {
      // an unreadable shard is replaced
    }
  }
  json shard = exec.execute(n, /*may_render_reference=*/false, &result.description);
  shard["wall_seconds"] = seconds_since(t0);
  shard["provenance"] = provenance();
  write_text_atomically(result.shard, shard.dump(1) + "\n");
  return result;
}

MergeResult merge_shards(const fs::path& dir) {
  const auto t0 = std::chrono::steady_clock::now();
  const fs::path plan_file = dir / "plan.json";
  std::error_code ec;
  if (!fs::is_regular_file(plan_file, ec))
    throw ConfigError(dir.string() +
                      ": expected the output folder of a sharded experiment, with a plan.json "
                      "(written by pathlab experiment CONFIG --job N and by pathlab slurm)");
  const FileLock lock = lock_output_dir(dir, FileLock::Mode::Shared);
  const json plan = load_json_file(plan_file);
  require_job_list(plan, plan_file);
  std::map<std::size_t, json> loaded;
  const Assembly a = assemble(plan, [&](std::size_t n) -> const json* {
    const fs::path file = shard_path(dir, n);
    std::error_code e;
    if (!fs::exists(file, e)) return nullptr;
    return &(loaded[n] = load_json_file(file));
  });
  MergeResult result;
  result.runs_total = a.runs_total;
  result.runs_merged = a.runs.rows.size();
  result.missing_runs = a.missing_runs;
  result.missing_references = a.missing_references;
  result.complete = a.complete();
  write_outputs(dir, plan, a, json{{"runs_merged_from_shards", result.runs_merged}}, seconds_since(t0));
  return result;
}

}  // namespace pathlab::experiments
