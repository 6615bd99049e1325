// Assembly: the outputs of an experiment built from its plan (plan.json's form) and the job results
// present (shards), and the one writer of those outputs. A local run and a merge go through the same code.
#pragma once

#include <cstddef>
#include <filesystem>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "config.h"
#include "csv.h"

namespace pathlab::experiments {

// The outputs assembled from a plan and the shards present: rows in plan order, the references by
// scene, and what is missing.
struct Assembly {
  Table runs;
  Table region_means;  // with the experiment's "agreement" only
  json references = json::object();
  std::vector<std::size_t> missing_runs, missing_references;
  std::size_t runs_total = 0;
  bool complete() const { return missing_runs.empty(); }
};

// The columns of region_means.csv: a run's identity (from its row), one region's means (the shard's
// part: region, pixels, mean, reference_mean, group0 ...), and the run's fingerprint last.
const std::vector<std::string>& region_mean_columns();
// Where the shard's part of a row begins: its "region" column.
std::size_t region_mean_first_field();
// Whether the plan's experiment records region means (it has an "agreement" section).
bool records_region_means(const json& plan);
// A string member of a document read back from disk, or "" when `j` is no object or the member no string
// (a hand-edited or damaged file is then a missing shard, never a type error).
std::string string_member(const json& j, const char* key);
// A run shard's row, every column present, as text, and a number where the schema says so; nullopt for
// anything else.
std::optional<std::map<std::string, std::string>> shard_row(const json& shard);
// Raises ConfigError naming the first entry of `plan`'s job list that pathlab did not write: the assembly
// reads every entry as {job: index, kind, scene, fingerprint}.
void require_job_list(const json& plan, const std::filesystem::path& file);
// The assembly of `plan` from the shards `shard_of(job)` returns (null: absent).
Assembly assemble(const json& plan, const std::function<const json*(std::size_t)>& shard_of);
// The one writer of an experiment's outputs: runs.csv and columns.json always; summary.csv and costs.csv
// once every run is in; manifest.json last.
void write_outputs(const std::filesystem::path& out, const json& plan, const Assembly& a, const json& counts,
                   double wall_seconds);

}  // namespace pathlab::experiments
