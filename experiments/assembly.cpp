#include "assembly.h"

#include <algorithm>
#include <cstdlib>

#include "algorithm.h"
#include "catalog.h"
#include "check_config.h"
#include "columns.h"
#include "fileio.h"
#include "hash.h"
#include "metadata.h"
#include "region_means.h"
#include "registration.h"
#include "summary.h"

namespace pathlab::experiments {

namespace fs = std::filesystem;

const std::vector<std::string>& region_mean_columns() {
  static const std::vector<std::string> cols = [] {
    std::vector<std::string> c = {"scene", "algorithm", "label",  "sampler", "spp",           "trial",
                                  "seed",  "region",    "pixels", "mean",    "reference_mean"};
    for (std::size_t g = 0; g < kRegionGroups; ++g) c.push_back("group" + std::to_string(g));
    c.push_back("fingerprint");
    return c;
  }();
  return cols;
}
std::size_t region_mean_first_field() {
  const auto& cols = region_mean_columns();
  return static_cast<std::size_t>(std::find(cols.begin(), cols.end(), "region") - cols.begin());
}

bool records_region_means(const json& plan) {
  return plan.contains("config") && plan["config"].is_object() && plan["config"].contains("agreement");
}

std::string string_member(const json& j, const char* key) {
  if (!j.is_object()) return "";
  const auto it = j.find(key);
  return it != j.end() && it->is_string() ? it->get<std::string>() : "";
}

namespace {
// Whether a number column's text is a number (a row of a damaged shard or runs.csv is then missing, and
// rendered again, instead of failing the summary).
bool is_number_text(const std::string& text) {
  char* end = nullptr;
  std::strtod(text.c_str(), &end);
  return !text.empty() && end == text.c_str() + text.size();
}

}  // namespace

std::optional<std::map<std::string, std::string>> shard_row(const json& shard) {
  if (!shard.is_object() || !shard.contains("row") || !shard["row"].is_object()) return std::nullopt;
  const json& r = shard["row"];
  std::map<std::string, std::string> row;
  for (const auto& c : run_columns()) {
    if (!r.contains(c.name) || !r[c.name].is_string()) return std::nullopt;
    const std::string& v = r[c.name].get_ref<const std::string&>();
    if (c.kind != Column::Kind::Text && !is_number_text(v)) return std::nullopt;
    row[c.name] = v;
  }
  return row;
}

void require_job_list(const json& plan, const fs::path& file) {
  if (!plan.is_object() || !plan.contains("jobs") || !plan["jobs"].is_array())
    throw ConfigError(file.string() + ": /jobs: expected the job list written by pathlab");
  std::size_t i = 0;
  for (const json& job : plan["jobs"]) {
    const std::string kind = string_member(job, "kind");
    if (!job.is_object() || !job.contains("job") || !job["job"].is_number_unsigned() ||
        (kind != "run" && kind != "reference") || string_member(job, "fingerprint").empty())
      throw ConfigError(file.string() + ": /jobs/" + std::to_string(i) +
                        ": expected a job written by pathlab ({job, kind, scene, fingerprint}), got " +
                        describe_value(job));
    ++i;
  }
  for (const char* key : {"experiment", "config_file"})
    if (plan.contains(key) && !plan[key].is_string())
      throw ConfigError(file.string() + ": /" + key + ": expected a string, got " + describe_value(plan[key]));
}

Assembly assemble(const json& plan, const std::function<const json*(std::size_t)>& shard_of) {
  Assembly out;
  for (const auto& c : run_columns()) out.runs.columns.push_back(c.name);
  out.region_means.columns = region_mean_columns();
  const bool with_means = records_region_means(plan);
  for (const json& job : plan["jobs"]) {
    const bool is_run = string_member(job, "kind") == "run";
    const std::size_t n = job["job"].get<std::size_t>();
    out.runs_total += is_run ? 1 : 0;
    const json* shard = shard_of(n);
    bool ok = false;
    if (shard && string_member(*shard, "fingerprint") == string_member(job, "fingerprint")) {
      const std::string scene = string_member(job, "scene");
      if (shard->contains("reference") && (!out.references.contains(scene) || !is_run))
        out.references[scene] = (*shard)["reference"];
      if (!is_run) {
        ok = true;
      } else if (const auto row = shard_row(*shard)) {
        const json& r = (*shard)["row"];
        const json* means = shard->contains("region_means") ? &(*shard)["region_means"] : nullptr;
        const bool means_ok = !with_means || (means && means->is_array() && !means->empty());
        if (means_ok) {
          out.runs.add(*row);
          if (with_means)
            for (const json& m : *means) {
              std::map<std::string, std::string> mrow;
              for (const auto& name : region_mean_columns())
                if (const json* src = m.contains(name) ? &m[name] : (r.contains(name) ? &r[name] : nullptr);
                    src && src->is_string())
                  mrow[name] = *src;
              if (mrow.size() == region_mean_columns().size()) out.region_means.add(mrow);
            }
          ok = true;
        }
      }
    }
    if (!ok) (is_run ? out.missing_runs : out.missing_references).push_back(n);
  }
  return out;
}

void write_outputs(const fs::path& out, const json& plan, const Assembly& a, const json& counts, double wall_seconds) {
  write_csv(out / "runs.csv", a.runs);
  write_text_atomically(out / "columns.json", columns_json().dump(1) + "\n");
  if (records_region_means(plan)) write_csv(out / "region_means.csv", a.region_means);
  if (a.complete()) {
    write_csv(out / "summary.csv", summarise_runs(a.runs));
    write_csv(out / "costs.csv", cost_table(a.runs));
  }
  json manifest = {{"experiment", plan.value("experiment", "")},
                   {"config_file", plan.value("config_file", "")},
                   {"config", plan.value("config", json())},
                   {"complete", a.complete()},
                   {"runs", a.runs_total},
                   {"runs_present", a.runs.rows.size()},
                   {"missing_jobs", a.missing_runs},
                   {"references", a.references},
                   {"wall_seconds", wall_seconds},
                   {"registered_versions", Algorithms::names()},
                   {"expectations", effective_expectations(plan.value("config", json()))},
                   {"check_settings", check_settings(plan.value("config", json()))},
                   {"agreement_settings", agreement_settings(plan.value("config", json()))},
                   {"catalog", catalog_facts()},
                   {"preregistration", json()},
                   {"provenance", provenance()}};
  if (std::error_code ec; fs::exists(out / "preregistration.json", ec)) {
    try {
      manifest["preregistration"] = load_json_file(out / "preregistration.json");
    } catch (const ConfigError& e) {
      manifest["preregistration"] = {{"damaged", e.what()}};
    }
  }
  try {
    const std::vector<json> history = registration_history(out);
    manifest["registrations"] = history;
  } catch (const ConfigError& e) {
    manifest["registrations"] = {{{"damaged", e.what()}}};
  }
  // The files the analysis reads, as written now: it verifies each against its record. A summary.csv or
  // costs.csv left from an earlier complete render is not recorded, so it is not read as this one's.
  json files = json::object();
  std::vector<std::string> written = {"runs.csv", "columns.json"};
  if (records_region_means(plan)) written.push_back("region_means.csv");
  if (a.complete()) written.insert(written.end(), {"summary.csv", "costs.csv"});
  for (const std::string& name : written) files[name] = file_record(out / name);
  manifest["files"] = files;
  manifest.update(counts);
  write_text_atomically(out / "manifest.json", manifest.dump(2) + "\n");
}

}  // namespace pathlab::experiments
