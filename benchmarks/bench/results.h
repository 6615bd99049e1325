// What one `pathlab bench` run measures (BenchResults), shared by the timing (timing.cpp), the probes of child
// processes (probes.cpp) and the writers of bench.csv and bench.md (report.cpp).
#pragma once

#include <cstddef>
#include <limits>
#include <map>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "bench.h"

namespace pathlab::bench {

inline double median_of_sorted(const std::vector<double>& q) {
  return q.size() % 2 ? q[q.size() / 2] : 0.5 * (q[q.size() / 2 - 1] + q[q.size() / 2]);
}

// Peak resident memory of a child `pathlab render` at the given width, in MiB: while rendering (scene,
// BVH, film, threads; read by the child before it loads the image module) and for the whole process
// (wait4), which includes writing the EXR and PNG through OpenImageIO.
struct PeakMemory {
  double rendering_mib, process_mib;
};

// What loading the image module alone costs: a forked child (no exec, no render) reads its resident
// size and the shared objects it maps, loads OpenImageIO through the module, and reports its peak
// resident size's growth and how many shared objects came with it. This is the floor under the
// whole-process figure of any run that reads or writes an image.
struct ImageModuleCost {
  double added_mib;
  long added_shared_objects;
};

struct AlgorithmRun {
  std::string name;
  double seconds, rays_per_s, samples_per_s, rays_per_sample;
  double mean_vertices,
      share_deeper_than_5;  // path length in vertices; share of paths past depth 5 (the camera hit is depth 0)
};

// Everything one bench run measures.
struct BenchResults {
  PeakMemory memory;
  ImageModuleCost image_module;
  std::size_t recorded_rays = 0;
  int recorded_spp = 0, passes = 0;
  double raw = 0.0, raw_one_pass = 0.0;  // raw Embree rays/s on the headline algorithm's recorded mix
  double raw_by_kind[3] = {0, 0, 0};
  std::size_t count_by_kind[3] = {0, 0, 0};
  std::vector<AlgorithmRun> runs;  // one per algorithm, the headline's the best of the interleaved repetitions
  AlgorithmRun one, two;           // the headline algorithm on one thread and on o.threads, the best of each
  std::vector<std::pair<std::string, AlgorithmRun>>
      samplers;  // the headline algorithm with each sampler, the best of each
  // Per sampler, its samples/s over the independent sampler's in each repetition (the two timed back to
  // back), sorted.
  std::map<std::string, std::vector<double>> sampler_ratios;
  AlgorithmRun area, solid_angle;          // the headline algorithm with each light sampling strategy, the best of each
  std::vector<double> solid_angle_ratios;  // per repetition, solid angle's samples/s over area's just before, sorted
  // The headline algorithm with each light selection (uniform, power, bvh): one luminaire sample's cost
  // (the light's choice and its point, from the scene's first hits) and the whole render's samples/s, the
  // best of each.
  struct SelectionCost {
    std::string name;
    double ns_per_light_sample = std::numeric_limits<double>::infinity();
    AlgorithmRun run;
  };
  std::vector<SelectionCost> selections;
  // guided's iterations against the headline algorithm, timed back to back in each repetition: the samples/s
  // of its last iteration (the image's; no recording) and of its training iterations (preparations
  // included), the best of each, and per repetition their ratios to the headline run just before, sorted.
  // The same for v1.1 with EARS (rr = "ears"), with its rays per sample and its preparations' share of
  // its training time (the cache's rebuilds).
  struct LearnerCost {
    double last = 0.0, training = 0.0, rays_per_sample = 0.0, prepare_share = 0.0;
    std::vector<double> last_ratios, training_ratios;
  } guided, ears;
  double independent_samples_per_s() const {
    for (const auto& [name, r] : samplers)
      if (name == "independent") return r.samples_per_s;
    throw std::logic_error("bench: the independent sampler is not registered");
  }
  const AlgorithmRun& headline(const std::string& algorithm) const {
    for (const auto& r : runs)
      if (r.name == algorithm) return r;
    throw std::logic_error("bench: " + algorithm + " is not registered");
  }
};
inline constexpr const char* kRayKindNames[] = {"camera", "indirect", "shadow"};

// The probes of child processes (probes.cpp): run first, while the process is small.
PeakMemory child_peak_memory(const BenchOptions& o);
ImageModuleCost image_module_cost();

}  // namespace pathlab::bench
