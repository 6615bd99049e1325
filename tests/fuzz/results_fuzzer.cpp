// libFuzzer target for the files the program reads back from an output folder or a cache: the input's
// first byte chooses a file of a real (tiny) experiment — its plan.json, a run's shard or the reference's
// cache sidecar — and the rest replaces that file's content. Then `pathlab merge` (plan, shard), the job
// that owns the shard, or the reference job (sidecar) must succeed or raise ConfigError: a hand-edited or
// damaged results folder gives one line, never a crash.
#include "driver.h"
#include "experiment_config.h"
#include "fuzz_util.h"

namespace {
namespace fs = std::filesystem;
using namespace pathlab;

struct Template {
  fs::path config, out, cache, plan, shard, sidecar;
  std::string plan_bytes, shard_bytes, sidecar_bytes;
};

std::string slurp(const fs::path& f) {
  std::ifstream in(f, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

experiments::DriverOptions options(const Template& t) {
  experiments::DriverOptions o;
  o.out_dir = t.out;
  o.cache_dir = t.cache;
  return o;
}

const Template& folder() {
  static const Template t = [] {
    Template t;
    const fs::path d = fuzz::scratch() / "results";
    t.config = d / "exp.json";
    t.out = d / "out";
    t.cache = d / "cache";
    fs::create_directories(d);
    std::ofstream(t.config) << R"({"name": "tiny", "scenes": [")" << (fuzz::scratch() / "cornell-box.json").string()
                            << R"("], "algorithms": ["v1.1"], "spp": [1], "trials": 1, "resolution": 4,
                                  "reference": {"spp": 16}})";
    const auto c = experiments::load_experiment(t.config);
    experiments::run_job(c, options(t), 0);
    experiments::run_job(c, options(t), 1);
    experiments::merge_shards(t.out);
    t.plan = t.out / "plan.json";
    t.shard = t.out / "shards/job-1.json";
    for (const auto& e : fs::directory_iterator(t.cache))
      if (e.path().extension() == ".json") t.sidecar = e.path();
    t.plan_bytes = slurp(t.plan);
    t.shard_bytes = slurp(t.shard);
    t.sidecar_bytes = slurp(t.sidecar);
    return t;
  }();
  return t;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const Template& t = folder();
  const int kind = data[0] % 3;
  const fs::path& file = kind == 0 ? t.plan : kind == 1 ? t.shard : t.sidecar;
  fuzz::write_file(file, data + 1, size - 1);
  fuzz::expect_loads_or_config_error([&] {
    const auto c = experiments::load_experiment(t.config);
    if (kind == 2) {
      experiments::DriverOptions o = options(t);
      o.fresh = true;
      experiments::run_job(c, o, 0);  // verifies the sidecar; renders the reference again if it is damaged
    } else {
      experiments::merge_shards(t.out);
      if (kind == 1) experiments::run_job(c, options(t), 1);  // keeps the shard or replaces it
    }
  });
  std::ofstream(t.plan, std::ios::binary) << t.plan_bytes;
  std::ofstream(t.shard, std::ios::binary) << t.shard_bytes;
  std::ofstream(t.sidecar, std::ios::binary) << t.sidecar_bytes;
  return 0;
}
