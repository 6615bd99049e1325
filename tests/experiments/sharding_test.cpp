// The experiment as jobs: plan, `--job N` shards, `pathlab merge`, and the Slurm scripts (their text;
// tests/slurm/cluster_test.sh submits them to a real cluster).
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <filesystem>
#include <fstream>
#include <thread>
#include <vector>

#include "config.h"
#include "csv.h"
#include "driver.h"
#include "fileio.h"
#include "plan.h"
#include "slurm.h"
#include "test_util.h"

namespace pathlab::experiments {

namespace fs = std::filesystem;

namespace {
fs::path scratch(const std::string& name) { return test::scratch_dir("sharding_" + name); }

// One scene with a rendered reference, one analytic (the furnace): 1 reference job, 2 x 2 x 2 x 2 runs.
ExperimentConfig tiny_config(const fs::path& dir) {
  const json cfg = {
      {"name", "tiny"},
      {"scenes",
       {test::kSourceDir + "/configs/scenes/cornell-box.json", test::kSourceDir + "/configs/scenes/furnace.json"}},
      {"algorithms", {"v1.1", "v0.75"}},
      {"spp", {1, 4}},
      {"trials", 2},
      {"resolution", 8},
      {"reference", {{"spp", 64}}}};
  std::ofstream(dir / "exp.json") << cfg.dump(2);
  return load_experiment(dir / "exp.json");
}

DriverOptions options(const fs::path& out, const fs::path& cache) {
  DriverOptions o;
  o.out_dir = out;
  o.cache_dir = cache;
  return o;
}

// Every column except the timings (and what is derived from them).
std::vector<std::vector<std::string>> untimed(const Table& t) {
  std::vector<std::vector<std::string>> out;
  for (const auto& r : t.rows) {
    std::vector<std::string> kept;
    for (std::size_t i = 0; i < t.columns.size(); ++i) {
      const std::string& c = t.columns[i];
      bool timing = false;
      for (const char* s : {"wall_s", "cpu_s", "mrays_per_s", "msamples_per_s", "efficiency_time"})
        timing = timing || c.find(s) != std::string::npos;
      if (!timing) kept.push_back(r[i]);
    }
    out.push_back(kept);
  }
  return out;
}

std::string slurp(const fs::path& f) { return test::read_file_bytes(f.string()); }
}  // namespace

TEST(Plan, ReferencesFirstThenRunsEachNamingTheReferenceTheyNeed) {
  const fs::path dir = scratch("plan");
  const ExperimentPlan p = plan_experiment(tiny_config(dir));
  ASSERT_EQ(p.reference_jobs, 1u);
  ASSERT_EQ(p.jobs.size(), 17u);
  EXPECT_EQ(p.jobs[0].kind, Job::Kind::Reference);
  EXPECT_EQ(p.reference_keys[1], "analytic");
  for (std::size_t i = 1; i < 9; ++i) EXPECT_EQ(p.jobs[i].needs, std::optional<std::size_t>(0)) << i;
  for (std::size_t i = 9; i < 17; ++i) EXPECT_FALSE(p.jobs[i].needs.has_value()) << i;
  // The plan is a pure function of the config: planned twice, the same fingerprints.
  const ExperimentPlan q = plan_experiment(tiny_config(dir));
  for (std::size_t i = 0; i < p.jobs.size(); ++i) EXPECT_EQ(p.jobs[i].fingerprint, q.jobs[i].fingerprint);
}

// The tasks of a sweep start together (runs of an analytic scene wait for nothing) and each creates the
// shared output folders: the one that loses the race finds them made and must go on. Four threads released
// at once create the same fresh nested folder, 200 times (a racy create-then-check fails about a quarter of
// the 800 creations with "cannot create the output folder (Success)").
TEST(Sharding, TasksRacingToCreateTheSameFolderAllSucceed) {
  const fs::path dir = scratch("race");
  constexpr int kThreads = 4, kRounds = 200;
  std::atomic<int> failures{0};
  for (int round = 0; round < kRounds; ++round) {
    const fs::path target = dir / std::to_string(round) / "sharded" / "shards";
    std::atomic<int> waiting{kThreads};
    std::vector<std::thread> threads;
    for (int t = 0; t < kThreads; ++t)
      threads.emplace_back([&] {
        waiting.fetch_sub(1);
        while (waiting.load() > 0) std::this_thread::yield();
        try {
          ensure_writable_directory(target);
        } catch (const std::exception&) {
          failures.fetch_add(1);
        }
      });
    for (auto& th : threads) th.join();
    ASSERT_TRUE(fs::is_directory(target)) << target;
  }
  EXPECT_EQ(failures.load(), 0) << "of " << kThreads * kRounds << " creations";
  // A file in the way is still an error, and so is a folder that cannot be made.
  std::ofstream(dir / "a-file") << "x";
  EXPECT_THROW(ensure_writable_directory(dir / "a-file"), ConfigError);
  EXPECT_THROW(ensure_writable_directory(dir / "a-file" / "below"), ConfigError);
}

TEST(Sharding, JobsThenMergeEqualALocalRunOnEveryMetricColumn) {
  const fs::path dir = scratch("equal");
  const ExperimentConfig c = tiny_config(dir);
  // Separate caches: the sharded sweep renders its own reference.
  run_experiment(c, options(dir / "local", dir / "cache-local"));
  const DriverOptions o = options(dir / "sharded", dir / "cache-sharded");
  // Jobs in reverse order except the reference first, with another thread count: order and threads
  // must not matter.
  ExperimentConfig one_thread = c;
  one_thread.threads = 1;
  run_job(one_thread, o, 0);
  for (std::int64_t n = 16; n >= 1; --n) EXPECT_FALSE(run_job(one_thread, o, n).reused);
  const MergeResult m = merge_shards(dir / "sharded");
  EXPECT_TRUE(m.complete);
  EXPECT_EQ(m.runs_merged, 16u);
  for (const char* f : {"runs.csv", "summary.csv", "costs.csv"}) {
    const Table a = read_csv(dir / "local" / f), b = read_csv(dir / "sharded" / f);
    ASSERT_FALSE(a.rows.empty()) << f;
    EXPECT_EQ(a.columns, b.columns) << f;
    EXPECT_EQ(untimed(a), untimed(b)) << f;
  }
  const json manifest = load_json_file(dir / "sharded/manifest.json");
  EXPECT_TRUE(manifest["complete"].get<bool>());
  EXPECT_EQ(manifest["references"]["furnace"]["key"], "analytic");
  EXPECT_EQ(manifest["references"]["cornell-box"]["key"],
            load_json_file(dir / "local/manifest.json")["references"]["cornell-box"]["key"]);
  // A rerun of a finished job keeps its shard.
  EXPECT_TRUE(run_job(c, o, 3).reused);
}

// An agreement experiment's region means (region_means.csv) come out of jobs and a merge exactly as out of
// a local run.
TEST(Sharding, JobsThenMergeEqualALocalRunOnTheRegionMeans) {
  const fs::path dir = scratch("region_means");
  const json cfg = {{"name", "agree"},
                    {"scenes", {test::kSourceDir + "/configs/scenes/cornell-box.json"}},
                    {"algorithms", {"v1.1", "v0.75"}},
                    {"spp", {4}},
                    {"trials", 2},
                    {"resolution", 32},
                    {"pixel_filter", "point"},
                    {"reference", {{"spp", 64}}},
                    {"agreement", {{"alpha", 0.01}}}};
  std::ofstream(dir / "exp.json") << cfg.dump(2);
  const ExperimentConfig c = load_experiment(dir / "exp.json");
  run_experiment(c, options(dir / "local", dir / "cache"));
  const DriverOptions o = options(dir / "sharded", dir / "cache");
  for (std::int64_t n = 4; n >= 0; --n) run_job(c, o, n);
  EXPECT_TRUE(merge_shards(dir / "sharded").complete);
  const std::string local = slurp(dir / "local/region_means.csv");
  EXPECT_GT(std::count(local.begin(), local.end(), '\n'), 8);
  EXPECT_EQ(slurp(dir / "sharded/region_means.csv"), local);
}

TEST(Sharding, ARunJobWaitsForItsReferenceAndMergeNamesTheMissingJobs) {
  const fs::path dir = scratch("missing");
  const ExperimentConfig c = tiny_config(dir);
  const DriverOptions o = options(dir / "out", dir / "cache");
  try {
    run_job(c, o, 2);
    ADD_FAILURE() << "a run job rendered without its reference";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("run its reference job 0 first"), std::string::npos) << e.what();
  }
  EXPECT_THROW(run_job(c, o, 17), ConfigError);
  EXPECT_THROW(run_job(c, o, -1), ConfigError);
  // Runs of the analytic scene need no reference.
  run_job(c, o, 9);
  run_job(c, o, 12);
  const MergeResult m = merge_shards(dir / "out");
  EXPECT_FALSE(m.complete);
  EXPECT_EQ(m.runs_merged, 2u);
  EXPECT_EQ(m.missing_runs.size(), 14u);
  EXPECT_EQ(m.missing_references, std::vector<std::size_t>{0});
  EXPECT_EQ(read_csv(dir / "out/runs.csv").rows.size(), 2u);
  EXPECT_FALSE(fs::exists(dir / "out/summary.csv"));
  // A shard from an earlier algorithm of the config (other fingerprint) does not count.
  json shard = load_json_file(shard_path(dir / "out", 9));
  shard["fingerprint"] = "stale";
  std::ofstream(shard_path(dir / "out", 9)) << shard.dump();
  EXPECT_EQ(merge_shards(dir / "out").runs_merged, 1u);
  EXPECT_THROW(merge_shards(dir / "nothing-here"), ConfigError);
}

// A run job reads its reference from the cache's raw copy (KEY.ref) without loading the image module:
// with the module made unloadable (PATHLAB_IMAGE_MODULE pointing nowhere) it still succeeds, and
// without the raw copy it cannot. A damaged copy falls back to the EXRs and is rewritten.
TEST(Sharding, RunJobsReadTheReferenceWithoutTheImageModule) {
  const fs::path dir = scratch("raw_reference");
  tiny_config(dir);
  const std::string exp = (dir / "exp.json").string(), out = (dir / "o").string(), cache = (dir / "cache").string();
  const std::string job = test::kBinary + " experiment " + exp + " --out " + out + " --cache " + cache + " --job ";
  const std::string no_module = "PATHLAB_IMAGE_MODULE=/nonexistent/libpathlab_imageio.so ";
  std::string log;
  ASSERT_EQ(test::run_command(job + "0", &log), 0) << log;  // the reference: EXRs, JSON and the raw copy
  fs::path raw;
  for (const auto& e : fs::directory_iterator(dir / "cache"))
    if (e.path().extension() == ".ref") raw = e.path();
  ASSERT_FALSE(raw.empty());
  const std::string bytes = slurp(raw);
  EXPECT_EQ(bytes.size(), 20 + 12 + 2 * 3 * 8 * 8 * sizeof(float));  // header, then mean and variance of 8 x 8
  EXPECT_EQ(test::run_command(no_module + job + "1", &log), 0) << log;
  fs::remove(raw);
  EXPECT_NE(test::run_command(no_module + job + "2", &log), 0) << log;  // the EXRs need the module
  EXPECT_EQ(test::run_command(job + "2", &log), 0) << log;              // which rewrites the raw copy
  EXPECT_EQ(slurp(raw), bytes);
  std::ofstream(raw, std::ios::binary) << bytes.substr(0, bytes.size() / 2);  // truncated
  EXPECT_EQ(test::run_command(job + "3", &log), 0) << log;
  EXPECT_EQ(slurp(raw), bytes);
  // Every run of the box agrees with a local run whose reference never left memory.
  const ExperimentConfig c = tiny_config(dir);
  run_experiment(c, options(dir / "local", dir / "cache-local"));
  for (int n = 4; n <= 8; ++n) EXPECT_EQ(test::run_command(no_module + job + std::to_string(n), &log), 0) << log;
  const Table local = read_csv(dir / "local/runs.csv");
  const auto column = [&](const std::string& name) {
    return static_cast<std::size_t>(std::find(local.columns.begin(), local.columns.end(), name) -
                                    local.columns.begin());
  };
  const std::size_t fp = column("fingerprint"), mse = column("mse"), bias = column("bias");
  ASSERT_LT(std::max({fp, mse, bias}), local.columns.size());
  std::size_t compared = 0;
  for (int n = 1; n <= 8; ++n) {
    const json row = load_json_file(dir / "o/shards" / ("job-" + std::to_string(n) + ".json"))["row"];
    for (const auto& r : local.rows)
      if (r[fp] == row["fingerprint"].get<std::string>()) {
        EXPECT_EQ(r[mse], row["mse"].get<std::string>()) << "job " << n;
        EXPECT_EQ(r[bias], row["bias"].get<std::string>()) << "job " << n;
        ++compared;
      }
  }
  EXPECT_EQ(compared, 8u);
}

TEST(Slurm, ScriptsChainTheReferenceArrayTheRunArraysAndTheMerge) {
  const fs::path dir = scratch("scripts");
  const ExperimentConfig c = tiny_config(dir);
  SlurmOptions o;
  o.out_dir = dir / "out";
  o.cache_dir = dir / "cache";
  o.partition = "gpu-long";
  o.time_limit = "1-02:00:00";
  o.cpus = 4;
  o.reference_cpus = 8;
  o.max_array_size =
      6;  // 8 runs per scene: the box's in arrays of 6 and 2 (after its reference), the furnace's in 6 and 2
  const SlurmScripts s = write_slurm_scripts(c, plan_experiment(c), o);
  EXPECT_EQ(s.run_arrays, 4u);
  const std::string refs = slurp(s.dir / "references.sbatch"), runs0 = slurp(s.dir / "runs-0.sbatch"),
                    runs1 = slurp(s.dir / "runs-1.sbatch"), runs2 = slurp(s.dir / "runs-2.sbatch"),
                    merge = slurp(s.dir / "merge.sbatch"), submit = slurp(s.submit);
  EXPECT_NE(refs.find("#SBATCH --array=0-0\n"), std::string::npos) << refs;
  EXPECT_NE(refs.find("#SBATCH --cpus-per-task=8\n"), std::string::npos) << refs;
  EXPECT_NE(refs.find("--job \"$((0 + SLURM_ARRAY_TASK_ID))\""), std::string::npos) << refs;
  EXPECT_NE(runs0.find("#SBATCH --array=0-5\n"), std::string::npos) << runs0;
  EXPECT_NE(runs0.find("--job \"$((1 + SLURM_ARRAY_TASK_ID))\""), std::string::npos) << runs0;
  EXPECT_NE(runs1.find("#SBATCH --array=0-1\n"), std::string::npos) << runs1;
  EXPECT_NE(runs1.find("--job \"$((7 + SLURM_ARRAY_TASK_ID))\""), std::string::npos) << runs1;
  EXPECT_NE(runs2.find("#SBATCH --array=0-5\n"), std::string::npos) << runs2;  // the furnace: a new array
  EXPECT_NE(runs2.find("--job \"$((9 + SLURM_ARRAY_TASK_ID))\""), std::string::npos) << runs2;
  EXPECT_NE(runs1.find("#SBATCH --partition=gpu-long\n#SBATCH --time=1-02:00:00\n"), std::string::npos) << runs1;
  EXPECT_NE(
      runs0.find("#SBATCH --output=" + (fs::absolute(dir) / "out/slurm/logs/%x-%A_%a.out").lexically_normal().string()),
      std::string::npos)
      << runs0;
  EXPECT_NE(merge.find(" merge '" + fs::absolute(dir / "out").lexically_normal().string() + "'"), std::string::npos)
      << merge;
  // The box's runs wait for task 0 of the reference array; the furnace's (analytic reference) for nothing.
  EXPECT_NE(submit.find("runs0=$(submit --dependency=afterok:${refs}_0 --kill-on-invalid-dep=yes runs-0.sbatch)"),
            std::string::npos)
      << submit;
  EXPECT_NE(submit.find("runs1=$(submit --dependency=afterok:${refs}_0 --kill-on-invalid-dep=yes runs-1.sbatch)"),
            std::string::npos)
      << submit;
  EXPECT_NE(submit.find("runs2=$(submit runs-2.sbatch)"), std::string::npos) << submit;
  EXPECT_NE(submit.find("runs3=$(submit runs-3.sbatch)"), std::string::npos) << submit;
  EXPECT_NE(submit.find("--dependency=afterok:$runs0:$runs1:$runs2:$runs3 --kill-on-invalid-dep=yes merge.sbatch"),
            std::string::npos)
      << submit;
  EXPECT_TRUE(fs::exists(dir / "out/plan.json"));
  // Bad options: one-line ConfigErrors naming the option.
  for (const char* good : {"90", "10:00", "2:00:00", "1-12", "1-02:00", "1-02:00:00", "UNLIMITED"}) {
    SlurmOptions g = o;
    g.time_limit = good;
    EXPECT_NO_THROW(write_slurm_scripts(c, plan_experiment(c), g)) << good;
  }
  for (auto bad : {std::pair<std::string, std::string>{"time", "two hours"},
                   {"time", "1:2:3:4"},
                   {"time", "1-"},
                   {"time", "-5"},
                   {"time", "1:"},
                   {"time", "1-2:3:4:5"},
                   {"partition", "a b"},
                   {"partition", "a\nb"}}) {
    SlurmOptions b = o;
    (bad.first == "time" ? b.time_limit : b.partition) = bad.second;
    try {
      write_slurm_scripts(c, plan_experiment(c), b);
      ADD_FAILURE() << bad.second;
    } catch (const ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find("--" + bad.first), std::string::npos) << e.what();
    }
  }
}

TEST(Slurm, CommandLineErrorsExitTwoWithOneLine) {
  const fs::path dir = scratch("cli");
  tiny_config(dir);
  const std::string exp = (dir / "exp.json").string();
  std::string out;
  EXPECT_EQ(test::run_command(test::kBinary + " experiment " + exp + " --job 40 --out " + (dir / "o").string(), &out),
            2);
  EXPECT_NE(out.find("--job 40: expected a job index from 0 to 16"), std::string::npos) << out;
  EXPECT_EQ(test::run_command(test::kBinary + " experiment " + exp + " --job 1 --list-jobs", &out), 2);
  EXPECT_EQ(test::run_command(test::kBinary + " slurm " + exp + " --time soon --out " + (dir / "o").string(), &out), 2);
  EXPECT_EQ(std::count(out.begin(), out.end(), '\n'), 1) << out;
  EXPECT_EQ(test::run_command(test::kBinary + " merge " + (dir / "absent").string(), &out), 2);
  EXPECT_EQ(std::count(out.begin(), out.end(), '\n'), 1) << out;
  // --list-jobs prints a header, 17 jobs and a footer.
  EXPECT_EQ(test::run_command(test::kBinary + " experiment " + exp + " --list-jobs", &out), 0);
  EXPECT_EQ(std::count(out.begin(), out.end(), '\n'), 19) << out;
  EXPECT_NE(out.find("0    reference  cornell-box"), std::string::npos) << out;
}

}  // namespace pathlab::experiments
