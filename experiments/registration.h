// The registration of an output folder's expectations, and its history.
//
// OUT/preregistration.json is the registration the check judges by: the expectations in force when the
// folder's first run was about to render, written once and never rewritten (a --fresh render of the same
// config reproduces the same data, so it cannot make an expectation fixed after that data confirmatory).
// OUT/registrations.jsonl is its history, append-only: one JSON object per line (time, revision, renderer
// version, experiment seed, the hash of the expectations and settings in force, and what happened), a line
// added by every render of the folder whose registration, seed or revision differs from the last line's.
//
// A registration cannot be redone: the same seed gives the same data (up to the renderer's changes), so
// expectations changed after a seed's runs exist are post hoc. pathlab experiment refuses (ConfigError) to
// render a seed that has runs under other expectations -- in this folder, or in any folder under the
// committed results tree whose manifest names the same experiment -- unless it is told the change is post
// hoc; a folder registered that way takes the earlier registration as its preregistration.json, so that
// the check reports every changed expectation post hoc.
#pragma once

#include <filesystem>
#include <vector>

#include "experiment_config.h"

namespace pathlab::experiments {

struct RegistrationOptions {
  bool post_hoc = false;                        // the changed expectations are knowingly post hoc
  std::filesystem::path committed = "results";  // the committed output folders (searched 3 levels deep)
};

// Whether `folder` holds runs (runs.csv rows, or shards of a sweep).
bool has_runs(const std::filesystem::path& folder);

// The hash of a registration: of its expectations' canonical texts (in order) and its check settings.
std::string registration_hash(const json& preregistration);

// The registration record of the config's expectations now (expectations, settings, agreement, seed,
// provenance), as preregistration.json holds it.
json registration_record(const json& config_source, std::uint64_t seed, bool fixed_before_runs);

// Registers the config's expectations in `out` before a render (see above); `runs_exist`: the folder
// holds runs that this render keeps. Raises ConfigError naming the config, the seed and the earlier
// registration when the seed's runs exist under other expectations and options.post_hoc is false.
void register_expectations(const ExperimentConfig& c, const std::filesystem::path& out, bool runs_exist,
                           const RegistrationOptions& options);

// The lines of OUT/registrations.jsonl (an empty list without one; a damaged line raises ConfigError).
std::vector<json> registration_history(const std::filesystem::path& out);

}  // namespace pathlab::experiments
