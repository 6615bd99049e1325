// The experiment file (configs/experiments/*.json), read strictly like the scene loader: its keys are
// experiment_keys() below, which `pathlab keys experiment` prints and docs/experiments.md quotes.
#pragma once

#include <array>
#include <atomic>
#include <filesystem>
#include <map>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "config.h"
#include "render.h"
#include "sampler.h"

namespace pathlab::experiments {

struct AlgorithmSpec {
  std::string algorithm;
  json params = json::object();  // as given
  json effective;                // describe() of the constructed algorithm: defaults filled in
  std::string label;             // unique; "<label>+<sampler>" when the experiment names more than the default sampler
  SamplerSpec sampler;
  bool independent_samples = true;  // Algorithm::independent_samples()
  // Adaptive sampling (renderer/adaptive.h), from the entry's "adaptive" object: an equal-spp experiment's spp is
  // then each pixel's maximum.
  AdaptiveSettings adaptive;
  json adaptive_source;                        // the entry's "adaptive" as given (null without one)
  std::string where;                           // the entry's JSON path, /algorithms/K
  bool learns = false, light_tracing = false;  // the algorithm's traits, as constructed
};

struct ReferenceSpec {
  std::string algorithm = "v1.1";
  json params = json::object();
  json effective;
  std::uint32_t spp = 4096;
  std::uint64_t seed = 1;
  // A second reference of another seed, rendered with the first: the two are compared (their difference
  // against their variance images) and the manifest records the result.
  std::optional<std::uint64_t> second_seed;
  std::optional<double> analytic;  // one grey value for every scene
  bool use_analytic = true;        // use a scene's own analytic_radiance where it has one
};

// A named window of a scene's rendered film, measured on its own (fractions of the film, as a crop).
struct Region {
  std::string name;
  std::array<float, 4> window;
};

struct ExperimentConfig {
  std::filesystem::path file;
  json source;  // the file's JSON, copied into the manifest
  std::string name;
  std::vector<std::filesystem::path> scenes;
  std::vector<AlgorithmSpec> algorithms;
  std::vector<std::uint32_t> spp;
  std::map<std::string, std::uint32_t> spp_scale;  // by scene stem; absent: 1
  int trials = 3;
  int width = 0, height = 0;                         // 0: the scene's own; height only: keep each scene's aspect ratio
  std::map<std::string, std::array<float, 4>> crop;  // by scene stem
  std::map<std::string, Region> regions;             // by scene stem
  bool point_filter = false;
  ReferenceSpec reference;
  bool allow_noisy_reference = false;
  bool equal_time = false;
  std::vector<double> time_budgets;
  // Time-to-error mode: a run per (target, trial) renders passes until its image's relMSE against the reference
  // is at most the target, or until max_seconds of rendering; it reports the spp and the time it took.
  bool time_to_error = false;
  std::vector<double> targets;
  double max_seconds = 600.0;
  // Whether a run's samples depend on the machine's speed (equal time, time to error): the labels of a (scene,
  // point, trial) then render back to back.
  bool timed() const { return equal_time || time_to_error; }
  std::uint64_t seed = 0;
  int threads = 0;
  bool write_images = false;
  bool region_means = false;  // the experiment has an "agreement" key
};

// The settings of one render of the experiment (a run's pass or a reference), from its experiment-wide ones:
// threads and pixel filter; the caller adds what the render itself needs (spp, sampler, progress, budget).
RenderSettings render_settings(const ExperimentConfig& c, std::uint64_t seed, const std::atomic<bool>* cancel);

// The experiment format's top-level keys, one row each, in the order docs/experiments.md gives them.
std::span<const KeyDoc> experiment_keys();

// Parses and validates; every problem raises ConfigError naming the file and key.
ExperimentConfig load_experiment(const std::filesystem::path& file);
// The same from parsed JSON; `file` names the source in messages and anchors the relative scene paths.
ExperimentConfig parse_experiment(const json& source, const std::filesystem::path& file);

// The "check" and "agreement" blocks' grammar and defaults: check_config.h.

}  // namespace pathlab::experiments
