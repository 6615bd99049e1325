// The one schema of runs.csv: every column's name, meaning, kind and how its value is computed from a run.
// The CSV header, each row, shard rows, `pathlab columns`, OUT/columns.json (which analysis/ reads) and the
// table in docs/experiments.md all come from this list.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "experiment_config.h"
#include "film.h"
#include "metrics.h"
#include "plan.h"
#include "reference.h"
#include "stats.h"

namespace pathlab::experiments {

// What a run's row is computed from.
struct RunContext {
  const ExperimentConfig& config;
  const std::string& scene;
  const AlgorithmSpec& algorithm;
  const SweepPoint& point;
  int trial;
  std::uint64_t seed;
  const Film& film;
  const RenderStats& stats;
  std::uint32_t spp;
  const ErrorMetrics& metrics;
  const std::string& region;           // the scene's region name ("" without one)
  const ErrorMetrics& region_metrics;  // over the region's window (zero without one)
  const Reference& reference;
  const std::string& fingerprint;
  bool reached = false;  // time to error: the run reached its target

  double pixels() const { return static_cast<double>(film.pixel_count()); }
  double rays_pp() const { return static_cast<double>(stats.total_rays()) / pixels(); }
  double per_bounce(std::uint64_t n) const {
    const double b = static_cast<double>(stats.paths.bounces);
    return b > 0 ? static_cast<double>(n) / b : 0.0;
  }
};

// One column of runs.csv: its name, meaning, kind and how its value is computed from a run.
struct Column {
  enum class Kind { Text, Number, Integer };  // Integer: a Number whose values are whole (counts, indices, seeds)
  std::string name, meaning;
  Kind kind;
  std::function<std::string(const RunContext&)> value;
};
// The schema of runs.csv, in file order; summary.csv and costs.csv aggregate its columns.
const std::vector<Column>& run_columns();
// The schema as JSON, [{name, meaning, kind: "text" | "number" | "integer"}], as OUT/columns.json holds it.
json columns_json();
const char* kind_name(Column::Kind k);

}  // namespace pathlab::experiments
