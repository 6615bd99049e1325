#include "registration.h"

#include <unistd.h>

#include <fstream>
#include <optional>

#include "check_config.h"
#include "csv.h"
#include "fileio.h"
#include "hash.h"
#include "metadata.h"

namespace pathlab::experiments {

namespace fs = std::filesystem;

namespace {

std::optional<json> json_or_none(const fs::path& file) {
  std::error_code ec;
  if (!fs::is_regular_file(file, ec)) return std::nullopt;
  try {
    return load_json_file(file);
  } catch (const ConfigError&) {
    return std::nullopt;
  }
}

}  // namespace

bool has_runs(const fs::path& folder) {
  std::error_code ec;
  return !read_csv(folder / "runs.csv").rows.empty() ||
         (fs::is_directory(folder / "shards", ec) && !fs::is_empty(folder / "shards", ec));
}

namespace {

// The experiment seed of a registration: its own record's, else (a record from before it kept one) the
// seed of the folder's manifest's config, else `otherwise`.
std::uint64_t seed_of(const json& record, const fs::path& folder, std::uint64_t otherwise) {
  if (record.contains("seed") && record["seed"].is_number_unsigned()) return record["seed"].get<std::uint64_t>();
  if (const auto m = json_or_none(folder / "manifest.json"); m && m->is_object() && m->contains("config")) {
    const json& config = (*m)["config"];
    if (config.is_object()) return config.value("seed", std::uint64_t{0});
  }
  return otherwise;
}

// One earlier registration of the experiment, and whether runs of its seed exist.
struct Earlier {
  fs::path folder;
  json record;
  std::uint64_t seed = 0;
  bool runs = false;
};

bool same_folder(const fs::path& a, const fs::path& b) {
  std::error_code ec;
  return fs::exists(a, ec) && fs::exists(b, ec) && fs::equivalent(a, b, ec);
}

// The registrations of the committed folders whose manifest names experiment `name` (other than `out`).
std::vector<Earlier> committed_registrations(const std::string& name, const fs::path& root, const fs::path& out) {
  std::vector<Earlier> found;
  std::error_code ec;
  if (!fs::is_directory(root, ec)) return found;
  for (auto it = fs::recursive_directory_iterator(root, fs::directory_options::skip_permission_denied, ec);
       !ec && it != fs::recursive_directory_iterator(); it.increment(ec)) {
    if (!it->is_directory(ec)) continue;
    const std::string leaf = it->path().filename().string();
    const bool not_a_result = leaf == "cache" || leaf == "images" || leaf == "shards" || leaf == "plots";
    if (not_a_result || it.depth() >= 3) it.disable_recursion_pending();
    if (not_a_result) continue;
    const fs::path folder = it->path();
    if (same_folder(folder, out)) continue;
    const auto manifest = json_or_none(folder / "manifest.json");
    if (!manifest || !manifest->is_object() || manifest->value("experiment", std::string()) != name) continue;
    const auto record = json_or_none(folder / "preregistration.json");
    if (!record || !record->is_object() || !record->contains("expectations")) continue;
    found.push_back({folder, *record, seed_of(*record, folder, 0), has_runs(folder)});
  }
  return found;
}

// A history line: what happened, when, at which revision, for which seed and registration.
json history_line(const std::string& event, const json& prov, std::uint64_t seed, const std::string& hash) {
  json line = {{"event", event},
               {"time_utc", prov.value("time_utc", std::string())},
               {"git_revision", prov.value("git_revision", std::string())},
               {"renderer_version", prov.value("renderer_version", std::string())},
               {"seed", seed},
               {"registration_hash", hash}};
  if (prov.contains("git_diff")) line["git_diff"] = prov["git_diff"];
  return line;
}

// Appends `line` unless the last line says the same (time aside): a resumed render adds nothing.
void append_history(const fs::path& out, json line) {
  const std::vector<json> history = registration_history(out);
  if (!history.empty()) {
    json last = history.back(), now = line;
    for (json* j : {&last, &now}) {
      j->erase("time_utc");
      j->erase("registration");
      j->erase("from");
    }
    if (last == now) return;
  }
  std::ofstream f(out / "registrations.jsonl", std::ios::app);
  f << line.dump() << "\n";
  if (!f) throw ConfigError((out / "registrations.jsonl").string() + ": cannot append to the registration history");
}

// A folder registered before the history existed: its record becomes the history's first line.
void start_history(const fs::path& out, const json& record, std::uint64_t seed) {
  std::error_code ec;
  if (fs::exists(out / "registrations.jsonl", ec)) return;
  json line = history_line("registered", record.value("provenance", json::object()), seed, registration_hash(record));
  line["registration"] = record;
  append_history(out, line);
}

void write_record(const fs::path& out, const json& record) {
  const fs::path file = out / "preregistration.json";
  // Create-if-absent, atomically: a complete temporary file hard-linked to the name (link fails if a job
  // of the same sweep got there first; its record stands).
  const fs::path tmp = out / (".preregistration.tmp" + std::to_string(::getpid()));
  write_text_atomically(tmp, record.dump(2) + "\n");
  std::error_code ec;
  fs::create_hard_link(tmp, file, ec);
  fs::remove(tmp, ec);
}

}  // namespace

std::string registration_hash(const json& record) {
  json canonical = json::array();
  // Each expectation without its "comment": it says why, and changes nothing of what is tested.
  if (record.contains("expectations") && record["expectations"].is_array())
    for (const json& e : record["expectations"])
      if (e.is_object()) {
        json substance = e.value("expectation", json::object());
        if (substance.is_object()) substance.erase("comment");
        canonical.push_back(json::array({e.value("scene", ""), substance.dump()}));
      }
  // Only the settings the check compares: a setting added to the defaults later changes no registration.
  json settings = json::object();
  if (record.contains("settings") && record["settings"].is_object())
    for (const char* k : {"alpha", "margin", "min_spp"})
      if (record["settings"].contains(k)) settings[k] = record["settings"][k].get<double>();
  return hash_text(json{{"expectations", canonical}, {"settings", settings}}.dump());
}

json registration_record(const json& config_source, std::uint64_t seed, bool fixed_before_runs) {
  json list = json::array();
  const json expectations = effective_expectations(config_source);
  for (auto it = expectations.begin(); it != expectations.end(); ++it)
    for (const json& e : it.value()) {
      const std::string canonical = e.dump();
      list.push_back(
          {{"scene", it.key()}, {"expectation", e}, {"canonical", canonical}, {"hash", hash_text(canonical)}});
    }
  json doc = {{"fixed_before_runs", fixed_before_runs},
              {"seed", seed},
              {"settings", check_settings(config_source)},
              {"expectations", list},
              {"provenance", provenance()}};
  if (const json agreement = agreement_registration(config_source); !agreement.is_null()) doc["agreement"] = agreement;
  return doc;
}

std::vector<json> registration_history(const fs::path& out) {
  std::vector<json> lines;
  std::ifstream f(out / "registrations.jsonl");
  int n = 0;
  for (std::string text; std::getline(f, text);) {
    ++n;
    if (text.empty()) continue;
    try {
      lines.push_back(json::parse(text));
    } catch (const json::exception&) {
      throw ConfigError((out / "registrations.jsonl").string() + ": line " + std::to_string(n) +
                        ": expected one JSON object per line, got something else");
    }
  }
  return lines;
}

namespace {

// The folder's own registration, where it stands for the experiment's seed: another seed's data registers anew
// (its record leaves preregistration.json and stays in the history), and a damaged record with no runs to
// protect is removed.
std::optional<json> own_registration(const fs::path& file, const fs::path& out, std::uint64_t seed, bool runs_exist) {
  std::optional<json> own = json_or_none(file);
  std::error_code ec;
  if (!own && fs::exists(file, ec) && !runs_exist) fs::remove(file, ec);
  if (!own || !own->is_object()) return std::nullopt;
  const std::uint64_t own_seed = seed_of(*own, out, seed);
  start_history(out, *own, own_seed);
  // A record that says the runs came first stands for its seed too: rendered again, that seed gives the
  // data that was seen before the registration.
  if (own_seed != seed && !runs_exist) {
    fs::remove(file, ec);
    return std::nullopt;
  }
  return own;
}

// The earlier registration of this seed under other expectations, with runs: this folder's, then the committed
// folders'; nullopt without one.
std::optional<Earlier> conflicting_registration(const ExperimentConfig& c, const fs::path& out,
                                                const std::optional<json>& own, const std::string& hash,
                                                const RegistrationOptions& options) {
  std::vector<Earlier> earlier;
  if (own) earlier.push_back({out, *own, seed_of(*own, out, c.seed), has_runs(out)});
  for (Earlier& e : committed_registrations(c.name, options.committed, out)) earlier.push_back(std::move(e));
  for (Earlier& e : earlier)
    if (e.runs && e.seed == c.seed && registration_hash(e.record) != hash) return std::move(e);
  return std::nullopt;
}

}  // namespace

void register_expectations(const ExperimentConfig& c, const fs::path& out, bool runs_exist,
                           const RegistrationOptions& options) {
  const fs::path file = out / "preregistration.json";
  json now = registration_record(c.source, c.seed, !runs_exist);
  const std::string hash = registration_hash(now);
  const std::optional<json> own = own_registration(file, out, c.seed, runs_exist);
  const std::optional<Earlier> conflict = conflicting_registration(c, out, own, hash, options);
  if (conflict && !options.post_hoc) {
    const json prov = conflict->record.value("provenance", json::object());
    throw ConfigError(c.file.string() + ": /check/expectations: expected the expectations registered for seed " +
                      std::to_string(c.seed) + " in " + conflict->folder.string() + " (" +
                      prov.value("time_utc", std::string("time not recorded")) + ", revision " +
                      prov.value("git_revision", std::string("not recorded")) +
                      "), got changed ones; that seed's runs exist, so the change would be post hoc: give the "
                      "experiment a new \"seed\", or pass --post-hoc");
  }

  const json prov = provenance();
  if (own) {
    append_history(out, history_line(conflict ? "post hoc" : "rendered", prov, c.seed, hash));
    return;
  }
  if (conflict) {
    // The earlier registration is this folder's too: what changed since is reported post hoc.
    json inherited = conflict->record;
    inherited["inherited_from"] = conflict->folder.string();
    write_record(out, inherited);
    json line = history_line("post hoc", prov, c.seed, hash);
    line["from"] = conflict->folder.string();
    line["registration"] = inherited;
    append_history(out, line);
    return;
  }
  write_record(out, now);
  json line = history_line("registered", now["provenance"], c.seed, hash);
  line["registration"] = json_or_none(file).value_or(now);
  append_history(out, line);
}

}  // namespace pathlab::experiments
