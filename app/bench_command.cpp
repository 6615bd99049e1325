// `pathlab bench`: the renderer's throughput against raw Embree for the same ray mix, thread scaling and
// peak memory, measured in one run on one scene (these machines are shared: only ratios measured
// together are meaningful). Writes bench.csv and bench.md to --out
// (benchmarks/bench/bench.h).
#include <iostream>
#include <memory>

#include "bench.h"
#include "commands.h"

namespace pathlab {

void add_bench_command(CLI::App& app) {
  auto o = std::make_shared<bench::BenchOptions>();
  auto* cmd =
      app.add_subcommand("bench", "Throughput against raw Embree for the same ray mix, thread scaling, peak memory");
  cmd->add_option("--scene", o->scene, "Scene (default configs/scenes/cornell-box.json)");
  cmd->add_option("--algorithm", o->algorithm, "The headline algorithm the targets judge (default v1.1)");
  cmd->add_option("--width", o->width, "Square image size (default 256)");
  cmd->add_option("--spp", o->spp, "Samples per pixel (default 64)");
  cmd->add_option("--threads", o->threads, "Threads (default 2)");
  cmd->add_option("--memory-width", o->memory_width, "Image size of the peak-memory render (default 512)");
  cmd->add_option("--repeats", o->repeats,
                  "Interleaved repetitions of the headline measurements, best kept (default 3)");
  cmd->add_option("--out", o->out, "Output folder (default results/perf)");
  cmd->callback([o] { std::cout << bench::run_bench(*o); });
}

}  // namespace pathlab
