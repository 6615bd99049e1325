// The whole-render benchmark behind `pathlab bench`: the renderer's throughput against raw Embree for the same ray
// mix, thread scaling and peak memory, measured in one run on one scene (these machines are shared: only ratios
// measured together are meaningful). Writes bench.csv and bench.md to --out. The timing is timing.cpp's, the
// probes of child processes probes.cpp's, the files report.cpp's.
#pragma once

#include <string>

namespace pathlab::bench {

struct BenchOptions {
  // The headline algorithm: the one the performance targets are about (the ladder's top rung).
  std::string scene = "configs/scenes/cornell-box.json", out = "results/perf", algorithm = "v1.1";
  int width = 256, spp = 64, threads = 2, memory_width = 512, repeats = 3;
};

// Checks the options (a bad one raises ConfigError naming it), measures, writes OUT/bench.csv and
// OUT/bench.md, and returns bench.md's text.
std::string run_bench(const BenchOptions& o);

}  // namespace pathlab::bench
