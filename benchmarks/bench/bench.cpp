#include "bench.h"

#include <filesystem>

#include "algorithm.h"
#include "config.h"
#include "fileio.h"
#include "report.h"
#include "scene_loader.h"
#include "timing.h"

namespace pathlab::bench {

namespace fs = std::filesystem;

std::string run_bench(const BenchOptions& o) {
  require_in_range("--width", o.width, 8, 16384);
  require_in_range("--memory-width", o.memory_width, 8, 16384);
  require_in_range("--spp", o.spp, 1, 1 << 24);
  require_in_range("--threads", o.threads, 1, 1024);
  require_in_range("--repeats", o.repeats, 1, 100);
  Algorithms::make(o.algorithm, json::object(), "--algorithm");  // an unknown name: one line, exit 2
  // The scene is read (and a bad one reported in one line) before the memory-measuring child renders it.
  SceneDesc d = load_scene_desc(o.scene);
  ensure_writable_directory(o.out);
  const BenchResults res = measure(o, std::move(d));
  const std::string md = bench_md(o, res);
  write_text_atomically(fs::path(o.out) / "bench.csv", bench_csv(o, res));
  write_text_atomically(fs::path(o.out) / "bench.md", md);
  return md;
}

}  // namespace pathlab::bench
