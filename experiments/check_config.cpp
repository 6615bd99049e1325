#include "check_config.h"

#include <algorithm>

#include "hash.h"

namespace pathlab::experiments {

namespace {

// An algorithm named by an expectation: one of the experiment's labels or algorithm names.
std::string read_algorithm_name(JsonReader& r, const std::string& key, const ExperimentConfig& c) {
  const std::string name = r.string(key);
  for (const auto& a : c.algorithms)
    if (a.label == name || a.algorithm == name) return name;
  r.fail_value(key, "an algorithm or label of the experiment");
}

std::vector<std::string> read_algorithm_list(JsonReader& r, const std::string& key, const ExperimentConfig& c) {
  const json& list = r.array(key);
  if (list.empty()) r.fail_value(key, "a non-empty array of algorithms");
  std::vector<std::string> out;
  for (std::size_t i = 0; i < list.size(); ++i) {
    const json entry = {{"name", list[i]}};  // the reader keeps a reference: it must outlive it
    JsonReader one(entry, r.file(), r.key_path(key) + "/" + std::to_string(i));
    if (!list[i].is_string()) one.fail_value("name", "an algorithm name");
    out.push_back(read_algorithm_name(one, "name", c));
  }
  return out;
}

// Across the scenes (analysis/expectations.py): a pooled test, or one that must hold in at least k scenes; only
// among the expectations of "*" (scene_key), only in a beats or not_worse test.
void read_across_scenes(JsonReader& e, const std::string& scene_key, const std::string& test, std::size_t scenes) {
  if (!e.has("over_scenes") && !e.has("in_at_least")) return;
  const std::string key = e.has("over_scenes") ? "over_scenes" : "in_at_least";
  if (scene_key != "*") e.fail(key, "expected it only among the expectations of \"*\" (every scene)");
  if (test != "beats" && test != "not_worse") e.fail(key, "expected it only in a beats or not_worse test");
  if (e.has("over_scenes") && e.has("in_at_least"))
    e.fail("in_at_least", "expected either \"over_scenes\" or \"in_at_least\", not both");
  if (e.has("over_scenes")) e.choice("over_scenes", "each", {"each", "pooled"});
  if (e.has("in_at_least")) e.integer("in_at_least", 1, static_cast<std::int64_t>(std::max<std::size_t>(1, scenes)));
}

// A slope test's band as [lo, hi], or as the expected slope and a margin either side.
void read_slope_band(JsonReader& e) {
  if (e.has("band") == (e.has("expected") || e.has("margin")))
    e.fail_value("band", "either \"band\": [lo, hi] or \"expected\" with \"margin\"");
  if (e.has("band")) {
    const json& band = e.array("band");
    if (band.size() != 2 || !band[0].is_number() || !band[1].is_number() ||
        !(band[0].get<double>() < band[1].get<double>()))
      e.fail_value("band", "[lo, hi] with lo < hi");
  } else {
    e.number("expected");
    e.in_range("margin", kSlopeMargin, 1e-6, 10.0);
  }
}

// One expectation of the list under scene_key ("*" or a scene's stem).
void read_expectation(JsonReader& e, const std::string& scene_key, std::size_t scenes, const ExperimentConfig& c) {
  const std::string test = e.choice("test", "", {"beats", "not_worse", "slope", "unbiased"});
  // A time-to-error experiment's runs all meet their target: what differs between labels is the time.
  if (c.time_to_error && test != "beats")
    e.fail("test",
           "expected \"beats\" with \"metric\": \"wall_s\" in a time-to-error experiment (its runs' "
           "errors all meet their target: compare the time they took)");
  read_across_scenes(e, scene_key, test, scenes);
  if (test == "beats") {
    read_algorithm_name(e, "a", c);
    read_algorithm_name(e, "b", c);
    const std::string metric = e.choice("metric", "mse", {"mse", "mse_x_rays", "region_mse", "wall_s"});
    if (c.time_to_error != (metric == "wall_s"))
      e.fail("metric", c.time_to_error ? "expected \"wall_s\" in a time-to-error experiment (the time a run "
                                         "took to its target)"
                                       : "expected \"wall_s\" only in a time-to-error experiment");
    e.in_range("factor", 1.0, 1.0, 1e6);
  } else if (test == "not_worse") {
    read_algorithm_name(e, "a", c);
    read_algorithm_list(e, "than", c);
    e.in_range("margin", kCheckMargin, 0.0, 10.0);
  } else if (test == "unbiased") {
    read_algorithm_list(e, "algorithms", c);
  } else {
    read_algorithm_list(e, "algorithms", c);
    read_slope_band(e);
  }
  e.finish();
}

// The defaults, each replaced by the value the config's `block` gives for its key.
json settings_of(const json& source, const char* block, json defaults) {
  if (source.is_object() && source.contains(block) && source[block].is_object())
    for (auto& [key, value] : defaults.items())
      if (source[block].contains(key)) value = source[block][key];
  return defaults;
}

}  // namespace

// "check": {alpha, min_spp, margin, expectations: {scene stem or "*": [expectation, ...]}}.
void read_check(JsonReader& r, const std::set<std::string>& scene_names, const ExperimentConfig& c) {
  if (!r.has("check")) return;
  JsonReader check = r.object("check");
  check.in_range("alpha", kCheckAlpha, 1e-6, 0.5);
  check.integer("min_spp", kCheckMinSpp, 1, 1 << 20);
  check.in_range("margin", kCheckMargin, 0.0, 10.0);
  if (check.has("expectations")) {
    JsonReader ex = check.object("expectations");
    const json& m = check.raw("expectations");
    for (auto it = m.begin(); it != m.end(); ++it) {
      if (it.key() == "comment") continue;
      if (it.key() != "*" && !scene_names.count(it.key()))
        ex.fail(it.key(), "expected \"*\" or the file stem of one of the experiment's scenes");
      for (JsonReader& e : ex.object_array(it.key())) read_expectation(e, it.key(), scene_names.size(), c);
    }
    ex.finish();
  }
  check.finish();
}

// "agreement": {alpha, tolerance, exclude: [{scene, algorithms, regions, reason}, ...]}.
void read_agreement(JsonReader& r, const std::set<std::string>& scene_names, ExperimentConfig& c) {
  if (!r.has("agreement")) return;
  JsonReader agreement = r.object("agreement");
  agreement.in_range("alpha", kAgreementAlpha, 1e-6, 0.5);
  agreement.in_range("tolerance", kAgreementTolerance, 0.0, kAgreementToleranceMax);
  if (agreement.has("exclude"))
    for (JsonReader& e : agreement.object_array("exclude")) {
      if (!scene_names.count(e.string("scene")))
        e.fail_value("scene", "the file stem of one of the experiment's scenes");
      read_algorithm_list(e, "algorithms", c);
      if (e.has("regions")) {
        const json& regions = e.array("regions");
        for (const json& name : regions)
          if (!name.is_string() || name.get<std::string>().empty())
            e.fail_value("regions", "an array of region names (shape names, \"image\", \"background\")");
      }
      if (e.string("reason").empty()) e.fail_value("reason", "why these tests cannot hold (one sentence)");
      e.finish();
    }
  agreement.finish();
  for (const AlgorithmSpec& a : c.algorithms)
    if (!a.independent_samples)
      throw ConfigError(c.file.string() +
                        ": /algorithms: expected algorithms whose pixels are independent (agreement pairs groups of "
                        "pixels), got " +
                        a.label + ", whose samples share per-render state (bdpt's sds_photons)");
  c.region_means = true;
}

// v1.1 against v1.0m in ray efficiency is a default of the Cornell box only: on Veach's plates, lit only
// directly, their estimates are the same sample for sample, and the comparison would be the fixed ray ratio.
const json& default_expectations() {
  static const json defaults = json::parse(R"({
    "*": [{"test": "not_worse", "a": "v1.1", "than": ["v1.0", "v0.75"], "margin": 0.10}],
    "veach-mis": [
      {"test": "beats", "a": "v1.1", "b": "v0.75"},
      {"test": "beats", "a": "v1.1", "b": "v1.0"},
      {"test": "beats", "a": "v1.0m", "b": "v0.75"},
      {"test": "beats", "a": "v1.0m", "b": "v1.0"}
    ],
    "cornell-box": [
      {"test": "beats", "a": "v1.1", "b": "v1.0m", "metric": "mse_x_rays"},
      {"test": "slope", "algorithms": ["v0.5", "v0.75", "v1.0", "v1.0m", "v1.1"], "band": [-0.6, -0.4]}
    ]
  })");
  return defaults;
}

json effective_expectations(const json& source) {
  if (source.is_object() && source.contains("check") && source["check"].is_object() &&
      source["check"].contains("expectations")) {
    json e = source["check"]["expectations"];
    if (e.is_object()) e.erase("comment");
    return e;
  }
  // The defaults compare errors at equal effort; a time-to-error experiment has none of its own.
  if (source.is_object() && source.contains("mode") && source["mode"] == "time-to-error") return json::object();
  return default_expectations();
}

json check_settings(const json& source) {
  return settings_of(source, "check", {{"alpha", kCheckAlpha}, {"margin", kCheckMargin}, {"min_spp", kCheckMinSpp}});
}

json agreement_settings(const json& source) {
  return settings_of(source, "agreement", {{"alpha", kAgreementAlpha}, {"tolerance", kAgreementTolerance}});
}

json agreement_registration(const json& source) {
  if (!source.is_object() || !source.contains("agreement")) return json();
  json a = source["agreement"];
  drop_free_text(a);
  return a;
}

}  // namespace pathlab::experiments
