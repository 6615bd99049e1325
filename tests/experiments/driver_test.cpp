// The experiment driver end to end on tiny configs: convergence slope, reference caching, resuming.
#include "driver.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>

#include "config.h"
#include "csv.h"
#include "image_io/image_io.h"
#include "region_means.h"
#include "test_util.h"

namespace pathlab::experiments {

namespace fs = std::filesystem;

namespace {
fs::path scratch(const std::string& name) { return test::scratch_dir("driver_" + name); }

fs::path write_config(const fs::path& dir, const json& j) {
  const fs::path f = dir / "exp.json";
  std::ofstream(f) << j.dump(2);
  return f;
}

DriverResult run(const fs::path& config, const fs::path& out, const fs::path& cache, bool fresh = false,
                 std::int64_t max_runs = -1) {
  DriverOptions o;
  o.out_dir = out;
  o.cache_dir = cache;
  o.fresh = fresh;
  o.max_runs = max_runs;
  return run_experiment(load_experiment(config), o);
}

// The metric columns of runs.csv (timings and throughput left out: they differ run to run).
std::vector<std::vector<std::string>> metric_columns(const Table& t) {
  std::vector<std::vector<std::string>> out;
  for (const auto& r : t.rows) {
    std::vector<std::string> m;
    for (const char* c : {"scene", "label", "spp", "trial", "seed", "mse", "rmse", "relmse", "mae", "bias",
                          "mse_corrected", "samples", "rays_pp", "efficiency_rays", "fingerprint"})
      m.push_back(r[t.column(c)]);
    out.push_back(m);
  }
  return out;
}
}  // namespace

TEST(Driver, RmseFallsAtSlopeMinusOneHalfForAnUnbiasedAlgorithm) {
  // The furnace has an analytic reference, so the fit sees the estimator's error alone.
  const fs::path dir = scratch("slope");
  const json cfg = {{"scenes", {test::kSourceDir + "/configs/scenes/furnace.json"}},
                    {"algorithms", {"v1.1"}},
                    {"spp", {1, 2, 4, 8, 16, 32, 64, 128}},
                    {"trials", 3},
                    {"resolution", 16}};
  const auto r = run(write_config(dir, cfg), dir / "out", dir / "cache");
  ASSERT_TRUE(r.complete);
  const Table s = read_csv(dir / "out/summary.csv");
  ASSERT_EQ(s.rows.size(), 8u);
  // Least-squares slope of log RMSE (from the trial-mean MSE) against log spp.
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (const auto& row : s.rows) {
    const double x = std::log(std::stod(row[s.column("point_spp")]));
    const double y = 0.5 * std::log(std::stod(row[s.column("mse_mean")]));
    sx += x, sy += y, sxx += x * x, sxy += x * y;
  }
  const double n = static_cast<double>(s.rows.size());
  const double slope = (n * sxy - sx * sy) / (n * sxx - sx * sx);
  EXPECT_NEAR(slope, -0.5, 0.1);
  const Table runs = read_csv(dir / "out/runs.csv");
  EXPECT_EQ(runs.rows.size(), 24u);
  EXPECT_EQ(runs.rows[0][runs.column("reference_noise")], "0");
  const json manifest = load_json_file(dir / "out/manifest.json");
  EXPECT_EQ(manifest["references"]["furnace"]["key"], "analytic");
}

TEST(Driver, ReferenceIsCachedAndInvalidatedWhenTheSceneChanges) {
  const fs::path dir = scratch("cache");
  fs::copy_file(test::kSourceDir + "/configs/scenes/cornell-box.json", dir / "box.json");
  const json cfg = {{"scenes", {"box.json"}}, {"algorithms", {"v1.1"}},    {"spp", {1, 2}}, {"trials", 1},
                    {"resolution", 8},        {"reference", {{"spp", 64}}}};
  const fs::path config = write_config(dir, cfg);
  run(config, dir / "out", dir / "cache");
  const json m1 = load_json_file(dir / "out/manifest.json");
  EXPECT_FALSE(m1["references"]["box"]["from_cache"].get<bool>());
  run(config, dir / "out", dir / "cache", /*fresh=*/true);
  const json m2 = load_json_file(dir / "out/manifest.json");
  EXPECT_TRUE(m2["references"]["box"]["from_cache"].get<bool>());
  EXPECT_EQ(m1["references"]["box"]["key"], m2["references"]["box"]["key"]);
  // Change one albedo: a new key, rendered afresh.
  json scene = load_json_file(dir / "box.json");
  scene["materials"]["white"]["albedo"] = {0.7, 0.7, 0.7};
  std::ofstream(dir / "box.json") << scene.dump();
  run(config, dir / "out", dir / "cache", /*fresh=*/true);
  const json m3 = load_json_file(dir / "out/manifest.json");
  EXPECT_FALSE(m3["references"]["box"]["from_cache"].get<bool>());
  EXPECT_NE(m3["references"]["box"]["key"], m1["references"]["box"]["key"]);
  // A changed scene also invalidates the finished runs: a plain rerun renders them again.
  scene["materials"]["white"]["albedo"] = {0.6, 0.6, 0.6};
  std::ofstream(dir / "box.json") << scene.dump();
  const auto r4 = run(config, dir / "out", dir / "cache");
  EXPECT_EQ(r4.runs_reused, 0u);
  EXPECT_EQ(r4.runs_done_now, 2u);
}

// "reference": {"second_seed"}: a second reference of another seed is rendered with the first and compared
// with it (z of their difference against their variance images, 1 in expectation); the manifest and the
// check report it. The runs, scored against the first, keep their fingerprints.
TEST(Driver, ASecondReferenceIsRenderedAndComparedWithTheFirst) {
  const fs::path dir = scratch("second_reference");
  json cfg = {{"scenes", {test::kSourceDir + "/configs/scenes/cornell-box.json"}},
              {"algorithms", {"v1.1"}},
              {"spp", {1, 4}},
              {"trials", 2},
              {"resolution", 16},
              {"reference", {{"spp", 256}}}};
  run(write_config(dir, cfg), dir / "one", dir / "cache");
  cfg["reference"]["second_seed"] = 2;
  run(write_config(dir, cfg), dir / "two", dir / "cache");
  const json one = load_json_file(dir / "one/manifest.json")["references"]["cornell-box"];
  const json two = load_json_file(dir / "two/manifest.json")["references"]["cornell-box"];
  EXPECT_EQ(one["key"], two["key"]);
  EXPECT_FALSE(one.contains("second"));
  ASSERT_TRUE(two.contains("second")) << two.dump();
  const json& s = two["second"];
  EXPECT_NE(s["key"], two["key"]);
  EXPECT_EQ(s["seed"].get<int>(), 2);
  // Two independent 256-spp references of 16 x 16 pixels: z is 1 within 3 of its standard errors.
  EXPECT_TRUE(s["agree"].get<bool>()) << s.dump();
  EXPECT_NEAR(s["z"].get<double>(), 1.0, 3.0 * s["z_se"].get<double>());
  EXPECT_GT(s["terms"].get<int>(), 600);  // of 768: the light's directly seen pixels have no variance
  EXPECT_EQ(s["zero_variance_mismatches"].get<int>(), 0);
  EXPECT_EQ(metric_columns(read_csv(dir / "one/runs.csv")), metric_columns(read_csv(dir / "two/runs.csv")));
  std::string log;
  test::run_command(test::kBinary + " check " + (dir / "two").string(), &log);
  EXPECT_NE(log.find("cornell-box: seed 2: z = "), std::string::npos) << log;
}

TEST(Driver, InterruptedAndResumedEqualsUninterrupted) {
  const fs::path dir = scratch("resume");
  const json cfg = {
      {"scenes",
       {test::kSourceDir + "/configs/scenes/cornell-box.json", test::kSourceDir + "/configs/scenes/furnace.json"}},
      {"algorithms",
       {"v1.0", {{"algorithm", "v0.5"}, {"params", {{"rr", "constant"}, {"q", 0.7}}}, {"label", "rr07"}}}},
      {"spp", {1, 4}},
      {"trials", 2},
      {"resolution", 8},
      {"reference", {{"spp", 64}}}};
  const fs::path config = write_config(dir, cfg);
  const auto whole = run(config, dir / "whole", dir / "cache");
  ASSERT_TRUE(whole.complete);
  ASSERT_EQ(whole.runs_total, 16u);
  // Interrupted after 5 runs, then resumed twice.
  const auto first = run(config, dir / "parts", dir / "cache", false, 5);
  EXPECT_FALSE(first.complete);
  EXPECT_EQ(read_csv(dir / "parts/runs.csv").rows.size(), 5u);
  EXPECT_FALSE(fs::exists(dir / "parts/summary.csv"));
  const auto second = run(config, dir / "parts", dir / "cache", false, 6);
  EXPECT_EQ(second.runs_reused, 5u);
  const auto third = run(config, dir / "parts", dir / "cache");
  EXPECT_TRUE(third.complete);
  EXPECT_EQ(third.runs_reused, 11u);
  EXPECT_EQ(third.runs_done_now, 5u);
  EXPECT_EQ(metric_columns(read_csv(dir / "whole/runs.csv")), metric_columns(read_csv(dir / "parts/runs.csv")));
  const Table a = read_csv(dir / "whole/summary.csv"), b = read_csv(dir / "parts/summary.csv");
  EXPECT_EQ(a.rows.size(), b.rows.size());
  for (std::size_t i = 0; i < a.rows.size(); ++i)
    EXPECT_EQ(a.rows[i][a.column("mse_mean")], b.rows[i][b.column("mse_mean")]);
}

TEST(Driver, KilledProcessLosesOnlyItsLastRuns) {
  // A real SIGKILL at an arbitrary moment, then a rerun: the CSV is never truncated and the result
  // equals an uninterrupted run's (timings aside).
  const fs::path dir = scratch("kill");
  const json cfg = {{"scenes", {test::kSourceDir + "/configs/scenes/cornell-box.json"}},
                    {"algorithms", {"v1.1", "v0.75"}},
                    {"spp", {1, 2, 4, 8, 16, 32, 64}},
                    {"trials", 3},
                    {"resolution", 24},
                    {"reference", {{"spp", 1024}}}};
  const fs::path config = write_config(dir, cfg);
  const std::string cmd = test::kBinary + " experiment " + config.string() + " --cache " + (dir / "cache").string();
  ASSERT_EQ(test::run_command(cmd + " --out " + (dir / "whole").string()), 0);
  // Kill after 0.3 s, then 0.6 s: each restart resumes from the rows already written.
  for (const char* t : {"0.3", "0.6"}) {
    test::run_command("timeout -s KILL " + std::string(t) + " " + cmd + " --out " + (dir / "killed").string());
    const Table partial = read_csv(dir / "killed/runs.csv");
    if (fs::exists(dir / "killed/runs.csv")) {
      EXPECT_FALSE(partial.columns.empty()) << "runs.csv unreadable after a kill";
    }
  }
  ASSERT_EQ(test::run_command(cmd + " --out " + (dir / "killed").string()), 0);
  EXPECT_EQ(metric_columns(read_csv(dir / "whole/runs.csv")), metric_columns(read_csv(dir / "killed/runs.csv")));
  for (const auto& e : fs::directory_iterator(dir / "killed"))
    EXPECT_EQ(e.path().filename().string().find(".tmp"), std::string::npos) << e.path();
}

// The equal-time schedule at a steady rate r seconds per spp, with a fixed cost per pass: it never plans
// past the budget, ends within 1/16 of it plus one pass's cost, and takes at most log2(spp) + 3 passes.
TEST(Driver, EqualTimeScheduleFillsItsBudget) {
  for (double rate : {1e-5, 3.7e-4, 0.01, 0.09})
    for (double budget : {0.05, 0.5, 1.0, 2.0, 7.3})
      for (double per_pass : {0.0, 0.002}) {
        std::uint32_t done = 0;
        double seconds = 0.0;
        int passes = 0;
        for (std::uint32_t pass = 1; pass > 0; pass = next_equal_time_pass(done, seconds, budget)) {
          done += pass;
          seconds += pass * rate + per_pass;
          ++passes;
        }
        SCOPED_TRACE(testing::Message() << "rate " << rate << " budget " << budget << " per pass " << per_pass);
        if (rate + per_pass > budget) {  // the first pass alone overruns
          EXPECT_EQ(done, 1u);
          continue;
        }
        EXPECT_LE(seconds, budget + passes * per_pass);
        EXPECT_GE(seconds, budget * (1.0 - 1.0 / 16.0) - rate - per_pass);
        EXPECT_LE(passes, std::log2(done) + 3);
      }
  EXPECT_EQ(next_equal_time_pass(1u << 24, 0.1, 100.0), 0u);  // the spp cap
}

TEST(Driver, EqualTimeModeReportsTheSppReached) {
  const fs::path dir = scratch("equal_time");
  const json cfg = {{"scenes", {test::kSourceDir + "/configs/scenes/furnace.json"}},
                    {"algorithms", {"v1.1", "v1.0m"}},
                    {"mode", "equal-time"},
                    {"time_budgets", {0.05, 0.2}},
                    {"trials", 1},
                    {"resolution", 16}};
  // The labels of one (budget, trial) run back to back: the first two runs are both labels at 0.05 s.
  run(write_config(dir, cfg), dir / "out", dir / "cache", false, 2);
  const Table first = read_csv(dir / "out/runs.csv");
  ASSERT_EQ(first.rows.size(), 2u);
  for (const auto& r : first.rows) EXPECT_EQ(std::stod(r[first.column("budget_s")]), 0.05);
  EXPECT_NE(first.rows[0][first.column("label")], first.rows[1][first.column("label")]);
  run(write_config(dir, cfg), dir / "out", dir / "cache");
  const Table runs = read_csv(dir / "out/runs.csv");
  ASSERT_EQ(runs.rows.size(), 4u);
  for (const auto& r : runs.rows) {
    EXPECT_EQ(r[runs.column("mode")], "equal-time");
    EXPECT_GE(std::stoi(r[runs.column("spp")]), 1);
    EXPECT_LE(std::stod(r[runs.column("wall_s")]), std::stod(r[runs.column("budget_s")]) * 2.0 + 0.05);
  }
  // A four times larger budget reaches more samples.
  EXPECT_GT(std::stoi(runs.rows[1][runs.column("spp")]), std::stoi(runs.rows[0][runs.column("spp")]));
}

// A region's metrics are those of its window: over the whole film they equal the image's; over the left
// half they are the mean of the left pixels' errors, so the left and right halves' region MSEs average to
// the image's (equal pixel counts).
TEST(Driver, RegionMetricsAreThoseOfTheirWindow) {
  const fs::path dir = scratch("regions");
  auto region_mse = [&](const std::array<float, 4>& window, const std::string& name) {
    const json cfg = {{"scenes", {test::kSourceDir + "/configs/scenes/furnace.json"}},
                      {"algorithms", {"v1.1"}},
                      {"spp", {4}},
                      {"trials", 2},
                      {"resolution", 16},
                      {"regions", {{"furnace", {{"name", name}, {"window", window}}}}}};
    const fs::path out = dir / name;
    run(write_config(dir, cfg), out, dir / "cache");
    const Table runs = read_csv(out / "runs.csv");
    std::vector<std::pair<double, double>> v;
    for (const auto& r : runs.rows) {
      EXPECT_EQ(r[runs.column("region")], name);
      v.push_back({std::stod(r[runs.column("region_mse")]), std::stod(r[runs.column("mse")])});
    }
    return v;
  };
  const auto whole = region_mse({0.0f, 1.0f, 0.0f, 1.0f}, "whole");
  const auto left = region_mse({0.0f, 0.5f, 0.0f, 1.0f}, "left");
  const auto right = region_mse({0.5f, 1.0f, 0.0f, 1.0f}, "right");
  ASSERT_EQ(whole.size(), 2u);
  for (std::size_t i = 0; i < whole.size(); ++i) {
    EXPECT_NEAR(whole[i].first, whole[i].second, 1e-6 * whole[i].second);
    EXPECT_NEAR(0.5 * (left[i].first + right[i].first), whole[i].second, 1e-5 * whole[i].second);
    EXPECT_GT(left[i].first, 0.0);
  }
}

// A region's window is part of its runs' fingerprints: changing it renders them again (their region_*
// columns would be stale otherwise); an unchanged rerun reuses every run.
TEST(Driver, ChangingARegionRendersItsRunsAgain) {
  const fs::path dir = scratch("region_change");
  json cfg = {{"scenes", {test::kSourceDir + "/configs/scenes/furnace.json"}},
              {"algorithms", {"v1.1"}},
              {"spp", {4}},
              {"trials", 2},
              {"resolution", 16},
              {"regions", {{"furnace", {{"name", "left"}, {"window", {0.0, 0.5, 0.0, 1.0}}}}}}};
  const fs::path config = write_config(dir, cfg);
  run(config, dir / "out", dir / "cache");
  EXPECT_EQ(run(config, dir / "out", dir / "cache").runs_reused, 2u);
  cfg["regions"]["furnace"]["window"] = {0.0, 0.25, 0.0, 1.0};
  write_config(dir, cfg);
  const DriverResult changed = run(config, dir / "out", dir / "cache");
  EXPECT_EQ(changed.runs_reused, 0u);
  EXPECT_EQ(changed.runs_done_now, 2u);
}

// A scene's free text is not what it renders from: a variant that changes only its comments (at any level) and
// its purpose reuses every run and the reference; one that changes a value renders them again.
TEST(Driver, SceneCommentsDoNotInvalidateRuns) {
  const fs::path dir = scratch("scene_comments");
  fs::create_directories(dir);
  const auto write_scene = [&](const json& changes) {
    json scene = {{"extends", test::kSourceDir + "/configs/scenes/furnace.json"}};
    if (changes.is_object()) scene.update(changes);
    std::ofstream(dir / "scene.json") << scene.dump(1);
  };
  write_scene(json::object());
  const json cfg = {{"scenes", {(dir / "scene.json").string()}},
                    {"algorithms", {"v1.1"}},
                    {"spp", {4}},
                    {"trials", 2},
                    {"resolution", 8}};
  const fs::path config = write_config(dir, cfg);
  run(config, dir / "out", dir / "cache");
  write_scene({{"comment", "another comment"},
               {"purpose", "another purpose"},
               {"camera", {{"comment", "a comment inside an object"}}}});
  EXPECT_EQ(run(config, dir / "out", dir / "cache").runs_reused, 2u);
  write_scene({{"camera", {{"fov_y", 60}}}});
  EXPECT_EQ(run(config, dir / "out", dir / "cache").runs_reused, 0u);
}

// spp_scale multiplies one scene's sweep: its runs render k x each point's spp with the seeds they had,
// and the other scenes' runs keep their fingerprints, so adding it reuses them.
TEST(Driver, SppScaleRendersOneSceneAtMoreSamples) {
  const fs::path dir = scratch("spp_scale");
  json cfg = {
      {"scenes",
       {test::kSourceDir + "/configs/scenes/furnace.json", test::kSourceDir + "/configs/scenes/cornell-box.json"}},
      {"algorithms", {"v1.1"}},
      {"spp", {2, 4}},
      {"trials", 2},
      {"resolution", 8},
      {"reference", {{"spp", 256}}}};
  const fs::path config = write_config(dir, cfg);
  run(config, dir / "out", dir / "cache");
  const Table before = read_csv(dir / "out" / "runs.csv");
  cfg["spp_scale"] = {{"furnace", 3}};
  write_config(dir, cfg);
  const DriverResult scaled = run(config, dir / "out", dir / "cache");
  EXPECT_EQ(scaled.runs_reused, 4u);  // cornell-box's
  EXPECT_EQ(scaled.runs_done_now, 4u);
  const Table after = read_csv(dir / "out" / "runs.csv");
  ASSERT_EQ(after.rows.size(), before.rows.size());
  const std::size_t pixels = 8 * 8;
  for (std::size_t i = 0; i < after.rows.size(); ++i) {
    const auto& a = after.rows[i];
    const auto& b = before.rows[i];
    EXPECT_EQ(a[after.column("seed")], b[before.column("seed")]);
    const int k = a[after.column("scene")] == "furnace" ? 3 : 1;
    EXPECT_EQ(std::stoi(a[after.column("spp")]), k * std::stoi(b[before.column("spp")]));
    EXPECT_EQ(std::stoull(a[after.column("samples")]), k * pixels * std::stoull(b[before.column("spp")]));
    EXPECT_EQ(a[after.column("fingerprint")] == b[before.column("fingerprint")], k == 1);
  }
}

namespace {
// The box at 8 x 8 with v1.1 and an entry "adaptive" (Cycles' criterion, minimum 8, step 8) at `spp`.
json adaptive_box(const json& spp, int trials, int reference_spp) {
  return {{"scenes", {test::kSourceDir + "/configs/scenes/cornell-box.json"}},
          {"algorithms",
           {"v1.1",
            {{"algorithm", "v1.1"},
             {"label", "adaptive"},
             {"adaptive", {{"mode", "cycles"}, {"threshold", 0.05}, {"min_spp", 8}, {"step", 8}}}}}},
          {"spp", spp},
          {"trials", trials},
          {"resolution", 8},
          {"reference", {{"spp", reference_spp}}}};
}
}  // namespace

// An entry with adaptive sampling renders each pixel up to the run's spp and counts what it took (samples between
// pixels x the minimum and pixels x spp), and its settings are part of the runs' fingerprints: changing them renders
// those runs again and leaves the others.
TEST(Driver, AdaptiveEntriesRenderUpToTheirSppAndAreFingerprinted) {
  const fs::path dir = scratch("adaptive");
  json cfg = adaptive_box({16, 64}, 2, 1024);
  const fs::path config = write_config(dir, cfg);
  run(config, dir / "out", dir / "cache");
  const Table before = read_csv(dir / "out" / "runs.csv");
  ASSERT_EQ(before.rows.size(), 8u);
  const std::size_t pixels = 8 * 8;
  for (const auto& r : before.rows) {
    const std::uint64_t samples = std::stoull(r[before.column("samples")]), spp = std::stoull(r[before.column("spp")]);
    if (r[before.column("label")] == "adaptive") {
      EXPECT_GE(samples, 8 * pixels);
      EXPECT_LE(samples, spp * pixels);
    } else {
      EXPECT_EQ(samples, spp * pixels);
    }
  }
  cfg["algorithms"][1]["adaptive"]["threshold"] = 0.1;
  write_config(dir, cfg);
  const DriverResult changed = run(config, dir / "out", dir / "cache");
  EXPECT_EQ(changed.runs_reused, 4u);  // v1.1's
  EXPECT_EQ(changed.runs_done_now, 4u);
}

// With write_images, an adaptive run's spp map (each pixel's samples, the report's view of it) is written beside
// its image, and only an adaptive run's.
TEST(Driver, AdaptiveRunsWriteTheirSppMapBesideTheirImage) {
  const fs::path dir = scratch("adaptive_images");
  json cfg = adaptive_box({32}, 1, 512);
  cfg["write_images"] = true;
  run(write_config(dir, cfg), dir / "out", dir / "cache");
  const fs::path images = dir / "out" / "images" / "cornell-box";
  EXPECT_FALSE(fs::exists(images / "v1.1-spp32-trial0-spp.exr"));
  const fs::path map = images / "adaptive-spp32-trial0-spp.exr";
  ASSERT_TRUE(fs::exists(map));
  int w = 0, h = 0;
  const std::vector<float> spp = read_image(map, w, h);
  ASSERT_EQ(spp.size(), 3u * 8 * 8);
  for (const float n : spp) {
    EXPECT_GE(n, 8.0f);
    EXPECT_LE(n, 32.0f);
  }
}

// Time to a target error: every run that reached its target ends with a relMSE at most that target, at a spp the
// pass schedule reaches (1, 2, 3, ..., then an eighth more each pass), and summary.csv gives each target's
// medians; a target no render meets stops at max_seconds, reported as not reached.
TEST(Driver, TimeToErrorStopsAtTheFirstPassBelowItsTarget) {
  const fs::path dir = scratch("time_to_error");
  json cfg = {{"scenes", {test::kSourceDir + "/configs/scenes/furnace.json"}},
              {"algorithms", {"v1.1", "v0.75"}},
              {"mode", "time-to-error"},
              {"targets", {0.01, 0.002}},
              {"trials", 3},
              {"resolution", 8}};
  run(write_config(dir, cfg), dir / "out", dir / "cache");
  const Table runs = read_csv(dir / "out" / "runs.csv");
  ASSERT_EQ(runs.rows.size(), 2u * 2u * 3u);
  std::set<std::uint32_t> schedule;
  for (std::uint32_t n = 0; n < (1u << 20);) schedule.insert(n += std::max<std::uint32_t>(1, n / 8));
  for (const auto& r : runs.rows) {
    EXPECT_EQ(r[runs.column("mode")], "time-to-error");
    EXPECT_EQ(r[runs.column("reached")], "1");
    EXPECT_LE(std::stod(r[runs.column("relmse")]), std::stod(r[runs.column("target_relmse")]));
    EXPECT_TRUE(schedule.count(static_cast<std::uint32_t>(std::stoul(r[runs.column("spp")])))) << r[runs.column("spp")];
  }
  const Table summary = read_csv(dir / "out" / "summary.csv");
  ASSERT_EQ(summary.rows.size(), 4u);
  for (const auto& r : summary.rows) {
    EXPECT_EQ(r[summary.column("reached")], "3");
    EXPECT_LE(std::stod(r[summary.column("wall_s_median_lo")]), std::stod(r[summary.column("wall_s_median")]));
    EXPECT_LE(std::stod(r[summary.column("wall_s_median")]), std::stod(r[summary.column("wall_s_median_hi")]));
  }
  cfg["targets"] = {1e-12};
  cfg["max_seconds"] = 0.05;
  cfg["trials"] = 1;
  run(write_config(dir, cfg), dir / "capped", dir / "cache");
  const Table capped = read_csv(dir / "capped" / "runs.csv");
  for (const auto& r : capped.rows) {
    EXPECT_EQ(r[capped.column("reached")], "0");
    EXPECT_GE(std::stod(r[capped.column("wall_s")]), 0.05);
  }
}

// The region means of an agreement experiment: the image's mean less the reference's is the run's bias;
// the group means, weighted by their pixels, average to the region's mean; the pixels whose primary
// ray hits the light hold its emission; the named window is measured; a rerun reuses every row.
TEST(Driver, RegionMeansAreThoseOfTheirPixels) {
  const fs::path dir = scratch("region_means");
  const json cfg = {{"scenes", {test::kSourceDir + "/configs/scenes/cornell-box.json"}},
                    {"algorithms", {"v1.1", "v0.75"}},
                    {"spp", {4}},
                    {"trials", 2},
                    {"resolution", 64},
                    {"pixel_filter", "point"},
                    {"reference", {{"spp", 64}}},
                    {"regions", {{"cornell-box", {{"name", "top"}, {"window", {0.0, 1.0, 0.0, 0.5}}}}}},
                    {"agreement", {{"alpha", 0.01}}}};
  const fs::path config = write_config(dir, cfg);
  run(config, dir / "out", dir / "cache");
  const Table runs = read_csv(dir / "out/runs.csv");
  const Table means = read_csv(dir / "out/region_means.csv");
  ASSERT_EQ(runs.rows.size(), 4u);
  std::map<std::string, std::map<std::string, std::vector<std::string>>> by_run;  // fingerprint -> region -> row
  for (const auto& r : means.rows) by_run[r[means.column("fingerprint")]][r[means.column("region")]] = r;
  ASSERT_EQ(by_run.size(), 4u);
  auto num = [&](const std::vector<std::string>& r, const std::string& c) { return std::stod(r[means.column(c)]); };
  for (const auto& run_row : runs.rows) {
    const auto& regions = by_run[run_row[runs.column("fingerprint")]];
    for (const char* name : {"image", "light", "floor", "back-wall", "left-wall", "top"})
      ASSERT_TRUE(regions.count(name)) << name;
    const auto& image = regions.at("image");
    EXPECT_EQ(num(image, "pixels"), 4096.0);
    EXPECT_NEAR(num(image, "mean") - num(image, "reference_mean"), std::stod(run_row[runs.column("bias")]), 1e-7);
    EXPECT_EQ(num(regions.at("top"), "pixels"), 2048.0);
    for (const auto& [name, r] : regions) {
      // Group g holds the region's pixels k = g, g + 16, ...: ceil((n - g) / 16) of them.
      const auto n = static_cast<std::size_t>(num(r, "pixels"));
      double sum = 0;
      for (std::size_t g = 0; g < kRegionGroups; ++g)
        sum += static_cast<double>((n + kRegionGroups - 1 - g) / kRegionGroups) * num(r, "group" + std::to_string(g));
      EXPECT_NEAR(sum / static_cast<double>(n), num(r, "mean"), 1e-6 * num(r, "mean") + 1e-9) << name;
    }
    // The light's pixels see its emission (17, 12, 4), 11 over channels, plus the little it reflects
    // (albedo 0.78) of the box below it.
    EXPECT_GT(num(regions.at("light"), "reference_mean"), 11.0);
    EXPECT_LT(num(regions.at("light"), "reference_mean"), 11.3);
  }
  const std::string before = test::read_file_bytes((dir / "out/region_means.csv").string());
  const DriverResult again = run(config, dir / "out", dir / "cache");
  EXPECT_EQ(again.runs_reused, 4u);
  EXPECT_EQ(test::read_file_bytes((dir / "out/region_means.csv").string()), before);
}

TEST(ExperimentConfig, RejectsEveryFileOfTheMalformedCorpus) {
  const std::string dir = test::kSourceDir + "/tests/data/bad";
  const auto n = test::expect_corpus_rejected(dir + "/experiments", dir + "/expected-experiments.json",
                                              [](const std::string& f) { load_experiment(f); });
  EXPECT_GE(n, 20u);
}

TEST(ExperimentConfig, CommandLineExitsTwoAndLeavesResultsUntouched) {
  const fs::path dir = scratch("bad_cli");
  std::ofstream(dir / "runs.csv") << "keep,me\n1,2\n";
  const fs::path bad = fs::path(test::kSourceDir) / "tests/data/bad/experiments/unknown-algorithm.json";
  std::string out;
  EXPECT_EQ(test::run_command(test::kBinary + " experiment " + bad.string() + " --out " + dir.string(), &out), 2);
  EXPECT_EQ(std::count(out.begin(), out.end(), '\n'), 1) << out;
  std::ifstream in(dir / "runs.csv");
  std::string content((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_EQ(content, "keep,me\n1,2\n");
  // An output folder that is a file.
  std::ofstream(dir / "file") << "x";
  const std::string good = test::kSourceDir + "/configs/experiments/demo.json";
  EXPECT_EQ(test::run_command(test::kBinary + " experiment " + good + " --out " + (dir / "file").string(), &out), 2);
  EXPECT_NE(out.find("expected an output folder, got a file"), std::string::npos) << out;
}

}  // namespace pathlab::experiments

namespace pathlab::experiments {

// The schema is written once: the docs' table is what `pathlab columns --format markdown` prints, and an
// experiment's columns.json lists the CSV header's columns in order.
namespace {
// The block of `doc` between "<!-- NAME: begin -->" and "<!-- NAME: end -->" is what `pathlab ARGS` prints.
void expect_doc_block_is_command(const std::string& doc, const std::string& name, const std::string& args) {
  std::string out;
  ASSERT_EQ(test::run_command(test::kBinary + " " + args + " 2>/dev/null", &out), 0) << args;
  const std::string text = test::read_file_bytes(test::kSourceDir + "/" + doc);
  const std::string begin = "<!-- " + name + ": begin -->\n", end = "<!-- " + name + ": end -->";
  const auto a = text.find(begin), b = text.find(end);
  ASSERT_NE(a, std::string::npos) << doc << ": " << begin;
  ASSERT_NE(b, std::string::npos) << doc << ": " << end;
  EXPECT_EQ(text.substr(a + begin.size(), b - a - begin.size()), out)
      << "regenerate " << doc << "'s table with `pathlab " << args << "`";
}
}  // namespace

TEST(Columns, DocsTableIsTheSchema) {
  expect_doc_block_is_command("docs/experiments.md", "columns", "columns --format markdown");
  const json cols = columns_json();
  ASSERT_EQ(cols.size(), run_columns().size());
  for (std::size_t i = 0; i < cols.size(); ++i) EXPECT_EQ(cols[i]["name"], run_columns()[i].name);
}

// The scene and experiment keys are described once, by their readers (scene_keys(), experiment_keys()); the
// docs quote those tables (docs.formats checks the tables against the keys the readers read).
TEST(Keys, DocsTablesAreTheReaders) {
  expect_doc_block_is_command("docs/scenes.md", "keys scene", "keys scene --format markdown");
  expect_doc_block_is_command("docs/experiments.md", "keys experiment", "keys experiment --format markdown");
}

}  // namespace pathlab::experiments
