// Damaged or hostile inputs and shared folders: JSON nested 10^5 levels deep at every entry point, one
// flipped byte in each kind of cache file, and two experiment processes started together on one output
// folder or one cache.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>

#include "config.h"
#include "csv.h"
#include "scene_loader.h"
#include "test_util.h"

namespace pathlab::experiments {

namespace fs = std::filesystem;

namespace {
constexpr std::size_t kDeep = 100000;

std::string deep_array(std::size_t n) { return std::string(n, '[') + std::string(n, ']'); }
std::string deep_object(std::size_t n) {
  std::string s;
  for (std::size_t i = 0; i < n; ++i) s += "{\"a\":";
  return s + "1" + std::string(n, '}');
}
// The path of the first container nested too deep in deep_array / deep_object, after `prefix`.
std::string too_deep_path(const std::string& prefix, const std::string& step, std::size_t levels_above) {
  std::string p = prefix;
  for (std::size_t i = levels_above; i < kMaxJsonDepth; ++i) p += "/" + step;
  return p;
}

void write(const fs::path& f, const std::string& text) { std::ofstream(f, std::ios::binary) << text; }

// Exit status 2 and exactly one line, which names `file` and contains `fragment`.
void expect_one_line(const std::string& command, const std::string& file, const std::string& fragment) {
  std::string out;
  EXPECT_EQ(test::run_command(command, &out), 2) << command.substr(0, 200) << ": " << out.substr(0, 400);
  EXPECT_EQ(std::count(out.begin(), out.end(), '\n'), 1) << out.substr(0, 400);
  EXPECT_NE(out.find(file), std::string::npos) << out.substr(0, 400);
  EXPECT_NE(out.find(fragment), std::string::npos) << fragment << " in " << out.substr(0, 400);
}

const std::string kBox = test::kSourceDir + "/configs/scenes/cornell-box.json";

std::string experiment_cmd(const fs::path& config, const fs::path& out, const fs::path& cache) {
  return test::kBinary + " experiment " + config.string() + " --out " + out.string() + " --cache " + cache.string();
}

// The metric columns of runs.csv, timings left out.
std::vector<std::vector<std::string>> metrics(const fs::path& runs) {
  const Table t = read_csv(runs);
  std::vector<std::vector<std::string>> out;
  for (const auto& r : t.rows) {
    std::vector<std::string> m;
    for (const char* c : {"scene", "label", "spp", "trial", "seed", "mse", "bias", "mse_corrected", "fingerprint"})
      m.push_back(r[t.column(c)]);
    out.push_back(m);
  }
  return out;
}

fs::path small_experiment(const fs::path& dir, int reference_spp, int resolution = 16) {
  const json cfg = {{"name", "small"},
                    {"scenes", {kBox}},
                    {"algorithms", {"v1.1"}},
                    {"spp", {1, 4}},
                    {"trials", 2},
                    {"resolution", resolution},
                    {"reference", {{"spp", reference_spp}}}};
  write(dir / "exp.json", cfg.dump(2));
  return dir / "exp.json";
}
}  // namespace

// Scene files, their extends chains, experiment files and --set values: one line naming the file (or
// the option) and the JSON path, status 2. The 10^5-deep documents are each 200 kB or more.
TEST(DeepNesting, InputFilesAndOptionsAreRejectedWithTheJsonPath) {
  const fs::path dir = test::scratch_dir("deep_inputs");
  for (const bool object : {false, true}) {
    const std::string doc = object ? deep_object(kDeep) : deep_array(kDeep), step = object ? "a" : "0";
    const fs::path scene = dir / "scene.json", base = dir / "base.json", child = dir / "child.json",
                   exp = dir / "exp.json", exp_scene = dir / "exp-scene.json";
    write(scene, doc);
    write(base, "{\"extends\": \"" + kBox + "\", \"x\": " + doc + "}");
    write(child, "{\"extends\": \"base.json\"}");
    write(exp, doc);
    write(exp_scene, json{{"scenes", {scene.string()}}, {"algorithms", {"v1.1"}}, {"spp", {1}}}.dump());
    const std::string render = test::kBinary + " render --algorithm v1.1 --spp 1 --out " + (dir / "x.exr").string();
    const std::string path = too_deep_path("", step, 0), under_x = too_deep_path("/x", step, 1);
    expect_one_line(render + " --scene " + scene.string(), scene.string() + ": " + path, "levels of nesting");
    expect_one_line(render + " --scene " + child.string(), base.string() + ": " + under_x, "levels of nesting");
    const std::string exp_cmd = " --out " + (dir / "o").string() + " --cache " + (dir / "c").string();
    expect_one_line(test::kBinary + " experiment " + exp.string() + exp_cmd, exp.string() + ": " + path,
                    "expected at most 64 levels of nesting");
    expect_one_line(test::kBinary + " experiment " + exp_scene.string() + exp_cmd, scene.string() + ": " + path,
                    "levels of nesting");
    // A command-line argument holds at most 128 kB (Linux's MAX_ARG_STRLEN): 2 x 10^4 levels there, 10^5
    // through the same function in this process.
    const std::string arg = object ? deep_object(20000) : deep_array(20000);
    expect_one_line(render + " --scene " + kBox + " --set 'q=" + arg + "'", "--set q: " + path, "levels of nesting");
    expect_one_line(render + " --scene " + kBox + " --sampler sobol --sampler-set 'scramble=" + arg + "'",
                    "--sampler-set scramble: " + path, "levels of nesting");
    EXPECT_THROW(parse_overrides({"q=" + doc}), ConfigError);
    // Parsed elsewhere (a fuzzer, a binding), a document is checked before extends is resolved.
    const json parsed = json::parse(doc);
    EXPECT_THROW(resolve_scene_json(parsed, scene), ConfigError);
    EXPECT_THROW(require_json_depth(parsed, "doc"), ConfigError);
  }
  // 64 levels are accepted, 65 are not.
  EXPECT_NO_THROW(require_json_depth(json::parse(deep_array(64)), "doc"));
  EXPECT_THROW(require_json_depth(json::parse(deep_array(65)), "doc"), ConfigError);
}

// What the program reads back from an output folder or a cache: shards, the plan, the manifest, the
// column schema and a cache sidecar. A damaged result file gives one line (or, in the cache, a line and
// a new render), never a crash.
TEST(DeepNesting, ResultFilesAreRejectedInOneLine) {
  const fs::path dir = test::scratch_dir("deep_results");
  const fs::path exp = small_experiment(dir, 64, 8);
  const std::string job = experiment_cmd(exp, dir / "o", dir / "c") + " --job ";
  for (int n = 0; n < 5; ++n) ASSERT_EQ(test::run_command(job + std::to_string(n)), 0);
  ASSERT_EQ(test::run_command(test::kBinary + " merge " + (dir / "o").string()), 0);
  const std::string doc = deep_array(kDeep), path = too_deep_path("", "0", 0);
  const fs::path shard = dir / "o/shards/job-1.json", plan = dir / "o/plan.json";
  const std::string shard_bytes = test::read_file_bytes(shard.string());
  write(shard, doc);
  expect_one_line(test::kBinary + " merge " + (dir / "o").string(), shard.string() + ": " + path, "levels of nesting");
  // --job replaces a shard it cannot read.
  EXPECT_EQ(test::run_command(job + "1"), 0);
  EXPECT_EQ(load_json_file(shard)["row"]["mse"], json::parse(shard_bytes)["row"]["mse"]);
  const std::string plan_bytes = test::read_file_bytes(plan.string());
  write(plan, doc);
  expect_one_line(test::kBinary + " merge " + (dir / "o").string(), plan.string() + ": " + path, "levels of nesting");
  write(plan, "{\"jobs\": [1]}");  // valid JSON, not a plan
  expect_one_line(test::kBinary + " merge " + (dir / "o").string(), plan.string() + ": /jobs/0", "expected a job");
  write(plan, plan_bytes);
  // A shard whose number is not one: the run counts as missing (status 1), and its job renders it again.
  std::string bad_number = shard_bytes;
  bad_number.replace(bad_number.find("\"mse\": \"") + 8, 1, "x");
  write(shard, bad_number);
  std::string out;
  EXPECT_EQ(test::run_command(test::kBinary + " merge " + (dir / "o").string(), &out), 1) << out;
  EXPECT_NE(out.find("no current shard (jobs 1)"), std::string::npos) << out;
  EXPECT_EQ(test::run_command(job + "1"), 0);
  ASSERT_EQ(test::run_command(test::kBinary + " merge " + (dir / "o").string()), 0);
  for (const char* name : {"manifest.json", "columns.json"}) {
    const fs::path f = dir / "o" / name;
    const std::string bytes = test::read_file_bytes(f.string());
    write(f, doc);
    for (const char* command : {"check", "plot"})
      expect_one_line(test::kBinary + " " + command + " " + (dir / "o").string(), f.string() + ": " + path,
                      "levels of nesting");
    write(f, bytes);
  }
  // The cache sidecar: reported, and the reference rendered again.
  fs::path sidecar;
  for (const auto& e : fs::directory_iterator(dir / "c"))
    if (e.path().extension() == ".json") sidecar = e.path();
  ASSERT_FALSE(sidecar.empty());
  write(sidecar, doc);
  EXPECT_EQ(test::run_command(experiment_cmd(exp, dir / "local", dir / "c"), &out), 0) << out;
  EXPECT_NE(out.find(sidecar.string() + ": " + path), std::string::npos) << out.substr(0, 400);
  EXPECT_EQ(metrics(dir / "local/runs.csv"), metrics(dir / "o/runs.csv"));
}

// One flipped byte in the reference EXR, the variance EXR, the raw copy or the sidecar: one line naming
// the file, the file made again, and results identical to a clean run's.
TEST(VerifiedCache, AFlippedByteInAnyCacheFileIsReportedAndRegenerated) {
  const fs::path dir = test::scratch_dir("verified_cache");
  const fs::path exp = small_experiment(dir, 64);
  ASSERT_EQ(test::run_command(experiment_cmd(exp, dir / "clean", dir / "c")), 0);
  const auto clean = metrics(dir / "clean/runs.csv");
  std::map<std::string, fs::path> files;
  for (const auto& e : fs::directory_iterator(dir / "c")) {
    const std::string name = e.path().filename().string();
    const std::string kind = name.substr(name.find('.'));
    if (kind != ".lock") files[kind] = e.path();
  }
  ASSERT_EQ(files.size(), 4u);  // .exr, .variance.exr, .ref, .json
  std::map<std::string, std::string> bytes;
  for (const auto& [kind, f] : files) bytes[kind] = test::read_file_bytes(f.string());
  for (const auto& [kind, f] : files) {
    std::string damaged = bytes[kind];
    // The middle byte; in the sidecar, a digit of its "spp", so that the JSON stays valid.
    const std::size_t at = kind == ".json" ? damaged.find("\"spp\": ") + 7 : damaged.size() / 2;
    damaged[at] = static_cast<char>(damaged[at] ^ (kind == ".json" ? 0x01 : 0x10));
    write(f, damaged);
    std::string out;
    ASSERT_EQ(test::run_command(experiment_cmd(exp, dir / "out", dir / "c") + " --fresh", &out), 0) << out;
    const std::string line = f.string() + ": checksum mismatch";
    EXPECT_NE(out.find(line), std::string::npos) << kind << ": " << out;
    EXPECT_EQ(out.find("checksum"), out.rfind("checksum")) << "one line: " << out;
    EXPECT_EQ(metrics(dir / "out/runs.csv"), clean) << kind;
    // Every file is again what the clean run wrote (the sidecar's provenance time aside).
    for (const auto& [k, g] : files)
      if (k != ".json") {
        EXPECT_EQ(test::read_file_bytes(g.string()), bytes[k]) << "after " << kind << ": " << k;
      }
    // Intact now: the next run uses the entry and says nothing about it.
    ASSERT_EQ(test::run_command(experiment_cmd(exp, dir / "out", dir / "c") + " --fresh", &out), 0) << out;
    EXPECT_EQ(out.find("checksum"), std::string::npos) << out;
    EXPECT_NE(out.find("(cached)"), std::string::npos) << out;
  }
}

// Two local runs on one output folder, started together: the one that comes second refuses in one line
// (status 2) and touches nothing; the other's runs.csv equals a clean run's. A job of a sweep and a local
// run also exclude each other.
TEST(ConcurrentRuns, TheSecondRunOnOneOutputFolderRefusesInOneLine) {
  const fs::path dir = test::scratch_dir("concurrent_out");
  // A reference of about 0.4 s (several under ASan), so that the two processes overlap.
  const fs::path exp = small_experiment(dir, 1024, 32);
  ASSERT_EQ(test::run_command(experiment_cmd(exp, dir / "clean", dir / "c-clean")), 0);
  const std::string cmd = experiment_cmd(exp, dir / "out", dir / "c");
  const std::string both = "(" + cmd + " > " + (dir / "a.log").string() + " 2>&1; echo $? > " +
                           (dir / "a.status").string() + ") & (" + cmd + " > " + (dir / "b.log").string() +
                           " 2>&1; echo $? > " + (dir / "b.status").string() + ") & wait";
  ASSERT_EQ(test::run_command("bash -c '" + both + "'"), 0);
  const std::string a = test::read_file_bytes((dir / "a.status").string()),
                    b = test::read_file_bytes((dir / "b.status").string());
  ASSERT_TRUE((a == "0\n" && b == "2\n") || (a == "2\n" && b == "0\n")) << a << b;
  const std::string refused = test::read_file_bytes((dir / (a == "2\n" ? "a.log" : "b.log")).string());
  EXPECT_EQ(std::count(refused.begin(), refused.end(), '\n'), 1) << refused;
  EXPECT_NE(refused.find((dir / "out").string() + ": another pathlab process"), std::string::npos) << refused;
  EXPECT_EQ(metrics(dir / "out/runs.csv"), metrics(dir / "clean/runs.csv"));
  // A job while a local run holds the folder: refused; the local run then completes as before.
  const std::string local = experiment_cmd(exp, dir / "out", dir / "c-new");  // renders its reference
  const std::string job = "(" + local + " --fresh > /dev/null 2>&1) & sleep 0.15; " + cmd + " --job 1";
  expect_one_line("bash -c '" + job + "; status=$?; wait; exit $status'", (dir / "out").string(),
                  "is running the whole experiment in this output folder");
  EXPECT_EQ(metrics(dir / "out/runs.csv"), metrics(dir / "clean/runs.csv"));
}

// Two experiments on different output folders sharing one cache, started together: the second waits for
// the reference the first renders and finds it cached, so it is rendered once, and both have the same runs.
TEST(ConcurrentRuns, ProcessesSharingACacheRenderAReferenceOnce) {
  const fs::path dir = test::scratch_dir("concurrent_cache");
  const fs::path exp = small_experiment(dir, 1024, 32);
  const std::string a = experiment_cmd(exp, dir / "a", dir / "c"), b = experiment_cmd(exp, dir / "b", dir / "c");
  std::string log;
  ASSERT_EQ(test::run_command("bash -c '(" + a + ") & pa=$!; (" + b + ") & pb=$!; wait $pa && wait $pb'", &log), 0)
      << log;
  int rendered = 0;
  for (const char* out : {"a", "b"}) {
    const json m = load_json_file(dir / out / "manifest.json");
    rendered += m["references"]["cornell-box"]["from_cache"].get<bool>() ? 0 : 1;
  }
  EXPECT_EQ(rendered, 1) << log;
  // The one that rendered the reference is a clean run; the other, which read it, has the same runs.
  EXPECT_EQ(metrics(dir / "a/runs.csv"), metrics(dir / "b/runs.csv"));
}

}  // namespace pathlab::experiments
