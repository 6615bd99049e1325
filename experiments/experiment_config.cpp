#include "experiment_config.h"

#include <set>

#include "algorithm.h"
#include "hash.h"
#include "scene_loader.h"

namespace pathlab::experiments {

namespace fs = std::filesystem;

namespace {

bool valid_label(const std::string& s) {
  if (s.empty() || s.size() > 64) return false;
  for (char c : s)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '-' || c == '_' || c == '+')) return false;
  return true;
}

AlgorithmSpec read_algorithm(const json& v, const std::string& file, const std::string& where) {
  AlgorithmSpec a;
  if (v.is_string()) {
    a.algorithm = v.get<std::string>();
  } else if (v.is_object()) {
    JsonReader r(v, file, where);
    a.algorithm = r.string("algorithm");
    if (r.has("params")) {
      r.object("params");  // checks that it is an object, marks it read
      a.params = v.at("params");
    }
    a.label = r.string("label", "");
    if (r.has("adaptive")) {
      r.object("adaptive");
      a.adaptive_source = v.at("adaptive");
    }
    r.finish();
  } else {
    throw ConfigError(file + ": " + where +
                      ": expected an algorithm name or {algorithm, params, label, adaptive}, got " + describe_value(v));
  }
  const auto algorithm = Algorithms::make(a.algorithm, a.params, file, where);
  a.effective = algorithm->describe();
  a.independent_samples = algorithm->independent_samples();
  a.where = where;
  a.learns = algorithm->traits().learns;
  a.light_tracing = algorithm->traits().light_tracing;
  if (a.label.empty()) a.label = a.algorithm;
  if (!valid_label(a.label))
    throw ConfigError(file + ": " + where + "/label: expected 1 to 64 letters, digits or . - _ +, got \"" + a.label +
                      "\"");
  return a;
}

// The keys of an experiment file, read in this order by load_experiment (each helper reads a group).
// Scene files, relative to the experiment file, distinct by stem; returns the stems.
std::set<std::string> read_scenes(JsonReader& r, const fs::path& file, const std::string& f, ExperimentConfig& c) {
  const json& scenes = r.array("scenes");
  if (scenes.empty()) r.fail_value("scenes", "a non-empty array of scene file paths");
  std::set<std::string> scene_names;
  for (std::size_t i = 0; i < scenes.size(); ++i) {
    const std::string where = "/scenes/" + std::to_string(i);
    if (!scenes[i].is_string())
      throw ConfigError(f + ": " + where + ": expected a scene file path, got " + describe_value(scenes[i]));
    const fs::path p = file.parent_path() / scenes[i].get<std::string>();
    std::error_code ec;
    if (!fs::is_regular_file(p, ec))
      throw ConfigError(f + ": " + where + ": expected an existing scene file, got " + p.string() +
                        (fs::is_directory(p, ec) ? " (a directory)" : " (not found)"));
    if (!scene_names.insert(p.stem().string()).second)
      throw ConfigError(f + ": " + where + ": expected scenes with distinct file names, got " + p.stem().string() +
                        " twice");
    c.scenes.push_back(p);
  }

  return scene_names;
}

SamplerSpec read_sampler(const json& v, const std::string& file, const std::string& where) {
  SamplerSpec s;
  if (v.is_string()) {
    s.name = v.get<std::string>();
  } else if (v.is_object()) {
    JsonReader r(v, file, where);
    s.name = r.string("sampler");
    if (r.has("params")) {
      r.object("params");
      s.params = v.at("params");
    }
    r.finish();
  } else {
    throw ConfigError(file + ": " + where + ": expected a sampler name or {sampler, params}, got " + describe_value(v));
  }
  validate_sampler(s, file, where);
  return s;
}

// The algorithms, each run with every sampler of "samplers" (default: the independent one alone).
void read_algorithms(JsonReader& r, const std::string& f, ExperimentConfig& c) {
  const json& algos = r.array("algorithms");
  if (algos.empty()) r.fail_value("algorithms", "a non-empty array");
  std::vector<SamplerSpec> samplers = {SamplerSpec{}};
  const bool default_samplers = !r.has("samplers");
  if (!default_samplers) {
    const json& list = r.array("samplers");
    if (list.empty()) r.fail_value("samplers", "a non-empty array of sampler names");
    samplers.clear();
    for (std::size_t i = 0; i < list.size(); ++i)
      samplers.push_back(read_sampler(list[i], f, "/samplers/" + std::to_string(i)));
  }
  std::set<std::string> labels;
  for (std::size_t i = 0; i < algos.size(); ++i) {
    const std::string where = "/algorithms/" + std::to_string(i);
    const AlgorithmSpec a = read_algorithm(algos[i], f, where);
    for (const SamplerSpec& s : samplers) {
      AlgorithmSpec as = a;
      as.sampler = s;
      if (!default_samplers) as.label += "+" + s.name;
      if (!labels.insert(as.label).second)
        throw ConfigError(f + ": " + where + "/label: expected a label unique in the experiment, got \"" + as.label +
                          "\" twice (set \"label\")");
      c.algorithms.push_back(as);
    }
  }
}

// Each algorithm entry's "adaptive" object (renderer/adaptive.h), validated against the largest swept spp (a
// run's spp is its pixels' maximum; a minimum above a run's spp is that spp).
void read_adaptive_entries(const std::string& f, ExperimentConfig& c) {
  for (AlgorithmSpec& a : c.algorithms) {
    if (a.adaptive_source.is_null()) continue;
    const std::string where = a.where + "/adaptive";
    if (c.timed())
      throw ConfigError(f + ": " + where + ": expected an equal-spp experiment (adaptive sampling within a time " +
                        "budget or to an error target is not supported)");
    if (a.learns || a.light_tracing)
      throw ConfigError(f + ": " + where + ": adaptive sampling needs a pixel's samples to be its own; " + a.algorithm +
                        (a.learns ? " with these parameters learns from its samples across pixels"
                                  : " splats light-tracing samples into other pixels"));
    if (a.sampler.name == "stratified")
      throw ConfigError(f + ": " + where + ": adaptive sampling cannot use the stratified sampler, whose strata " +
                        "need each pixel's sample count before its first sample (label " + a.label + ")");
    JsonReader ar(a.adaptive_source, f, where);
    a.adaptive = read_adaptive(ar, c.spp.back());
    ar.finish();
  }
}

// Equal-spp (increasing sample counts) or equal-time (budgets in seconds).
void read_schedule(JsonReader& r, const std::string& f, ExperimentConfig& c) {
  const std::string mode = r.choice("mode", "equal-spp", {"equal-spp", "equal-time", "time-to-error"});
  c.equal_time = mode == "equal-time";
  c.time_to_error = mode == "time-to-error";
  if (!c.time_to_error) {
    if (r.has("targets")) r.fail("targets", "expected no \"targets\" unless \"mode\" is \"time-to-error\"");
    if (r.has("max_seconds")) r.fail("max_seconds", "expected no \"max_seconds\" unless \"mode\" is \"time-to-error\"");
  }
  if (c.time_to_error) {
    if (r.has("spp")) r.fail("spp", "expected no \"spp\" in time-to-error mode (use \"targets\")");
    if (r.has("time_budgets")) r.fail("time_budgets", "expected no \"time_budgets\" in time-to-error mode");
    const json& t = r.array("targets");
    if (t.empty()) r.fail_value("targets", "a non-empty array of relMSE targets");
    for (std::size_t i = 0; i < t.size(); ++i) {
      if (!t[i].is_number() || !(t[i].get<double>() > 0.0) || t[i].get<double>() > 100.0)
        throw ConfigError(f + ": /targets/" + std::to_string(i) + ": expected a relMSE target in (0, 100], got " +
                          describe_value(t[i]));
      const double v = t[i].get<double>();
      if (!c.targets.empty() && v >= c.targets.back())
        throw ConfigError(f + ": /targets/" + std::to_string(i) + ": expected decreasing targets, got " +
                          describe_value(t[i]) + " after " + describe_value(c.targets.back()));
      c.targets.push_back(v);
    }
    c.max_seconds = r.in_range("max_seconds", 600.0, 0.0, 86400.0);
    if (!(c.max_seconds > 0.0)) r.fail_value("max_seconds", "a number of seconds in (0, 86400]");
  } else if (c.equal_time) {
    if (r.has("spp")) r.fail("spp", "expected no \"spp\" in equal-time mode (use \"time_budgets\")");
    const json& b = r.array("time_budgets");
    if (b.empty()) r.fail_value("time_budgets", "a non-empty array of seconds");
    for (std::size_t i = 0; i < b.size(); ++i) {
      if (!b[i].is_number() || !(b[i].get<double>() > 0.0) || b[i].get<double>() > 86400.0)
        throw ConfigError(f + ": /time_budgets/" + std::to_string(i) +
                          ": expected a time budget in seconds in (0, 86400], got " + describe_value(b[i]));
      c.time_budgets.push_back(b[i].get<double>());
    }
  } else {
    if (r.has("time_budgets")) r.fail("time_budgets", "expected no \"time_budgets\" unless \"mode\" is \"equal-time\"");
    const json& s = r.array("spp");
    if (s.empty()) r.fail_value("spp", "a non-empty array of sample counts");
    for (std::size_t i = 0; i < s.size(); ++i) {
      if (!s[i].is_number_integer() || s[i].get<std::int64_t>() < 1 || s[i].get<std::int64_t>() > (1 << 20))
        throw ConfigError(f + ": /spp/" + std::to_string(i) + ": expected an integer in [1, 1048576], got " +
                          describe_value(s[i]));
      const auto v = static_cast<std::uint32_t>(s[i].get<std::int64_t>());
      if (!c.spp.empty() && v <= c.spp.back())
        throw ConfigError(f + ": /spp/" + std::to_string(i) + ": expected increasing sample counts, got " +
                          std::to_string(v) + " after " + std::to_string(c.spp.back()));
      c.spp.push_back(v);
    }
  }
}

void read_resolution(JsonReader& r, ExperimentConfig& c) {
  if (r.has("resolution")) {
    const json& res = r.raw("resolution");
    if (res.is_number_integer() && res.get<std::int64_t>() >= 1 && res.get<std::int64_t>() <= 16384) {
      c.height = static_cast<int>(res.get<std::int64_t>());
    } else if (res.is_array() && res.size() == 2 && res[0].is_number_integer() && res[1].is_number_integer() &&
               res[0].get<std::int64_t>() >= 1 && res[1].get<std::int64_t>() >= 1 &&
               res[0].get<std::int64_t>() <= 16384 && res[1].get<std::int64_t>() <= 16384) {
      c.width = static_cast<int>(res[0].get<std::int64_t>());
      c.height = static_cast<int>(res[1].get<std::int64_t>());
    } else {
      r.fail_value("resolution", "[width, height] or a height, integers in [1, 16384]");
    }
  }
}

// Calls read(map, stem, where) for each entry of the per-scene object `key` (map its reader, stem one of the
// experiment's scene file stems, where its JSON pointer); a "comment" entry is skipped.
template <class Read>
void for_each_scene_entry(JsonReader& r, const std::string& key, const std::string& f,
                          const std::set<std::string>& scene_names, Read&& read) {
  JsonReader map = r.object(key);
  const json& m = r.raw(key);
  for (auto it = m.begin(); it != m.end(); ++it) {
    if (it.key() == "comment") continue;
    const std::string where = "/" + key + "/" + it.key();
    if (!scene_names.count(it.key()))
      throw ConfigError(f + ": " + where + ": expected the file stem of one of the experiment's scenes");
    read(map, it.key(), where);
  }
}

void read_crops(JsonReader& r, const std::string& f, const std::set<std::string>& scene_names, ExperimentConfig& c) {
  if (!r.has("crop")) return;
  for_each_scene_entry(r, "crop", f, scene_names,
                       [&](JsonReader& map, const std::string& stem, const std::string& where) {
                         c.crop[stem] = read_crop(map.raw(stem), f, where);
                       });
}

void read_spp_scale(JsonReader& r, const std::string& f, const std::set<std::string>& scene_names,
                    ExperimentConfig& c) {
  if (!r.has("spp_scale")) return;
  if (c.timed())
    r.fail("spp_scale",
           std::string("expected no \"spp_scale\" in ") + (c.equal_time ? "equal-time" : "time-to-error") + " mode");
  for_each_scene_entry(
      r, "spp_scale", f, scene_names, [&](JsonReader& map, const std::string& stem, const std::string& where) {
        const auto k = static_cast<std::uint32_t>(map.integer(stem, 1, 1, 1024));
        if (static_cast<std::uint64_t>(k) * c.spp.back() > (1u << 24))
          throw ConfigError(f + ": " + where + ": expected a factor that keeps every spp at most 16777216, got " +
                            std::to_string(k) + " x " + std::to_string(c.spp.back()));
        c.spp_scale[stem] = k;
      });
}

void read_regions(JsonReader& r, const std::string& f, const std::set<std::string>& scene_names, ExperimentConfig& c) {
  if (!r.has("regions")) return;
  for_each_scene_entry(r, "regions", f, scene_names,
                       [&](JsonReader& map, const std::string& stem, const std::string& where) {
                         JsonReader one = map.object(stem);
                         Region region;
                         region.name = one.string("name");
                         if (region.name.empty() || region.name.size() > 64)
                           throw ConfigError(f + ": " + where + "/name: expected 1 to 64 characters");
                         region.window = read_crop(one.raw("window"), f, where + "/window");
                         one.string("comment", "");
                         one.finish();
                         c.regions[stem] = region;
                       });
}

void read_reference(JsonReader& r, ExperimentConfig& c) {
  if (r.has("reference")) {
    JsonReader ref = r.object("reference");
    ReferenceSpec& rs = c.reference;
    if (ref.has("analytic")) rs.analytic = ref.non_negative("analytic", 0.0);
    rs.use_analytic = ref.boolean("use_analytic", true);
    rs.algorithm = ref.string("algorithm", rs.algorithm);
    if (ref.has("params")) {
      ref.object("params");
      rs.params = c.source["reference"]["params"];
    }
    rs.spp = static_cast<std::uint32_t>(ref.integer("spp", rs.spp, 1, 1 << 24));
    rs.seed = static_cast<std::uint64_t>(ref.integer("seed", static_cast<std::int64_t>(rs.seed), 0, (1ll << 62)));
    if (ref.has("second_seed")) {
      rs.second_seed = static_cast<std::uint64_t>(ref.integer("second_seed", 0, (1ll << 62)));
      if (*rs.second_seed == rs.seed) ref.fail_value("second_seed", "a seed other than /reference/seed");
    }
    ref.finish();
  }
}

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

// "check": {alpha, min_spp, expectations: {scene stem or "*": [expectation, ...]}}, read by `pathlab check`
// (analysis/check.py documents the tests). Validated here so that a typo fails when the experiment starts.
constexpr double kCheckAlpha = 0.01, kCheckMargin = 0.10;
constexpr int kCheckMinSpp = 4;
constexpr double kAgreementAlpha = 0.01, kAgreementTolerance = 0.0;  // "agreement" (read_agreement below)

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
      for (JsonReader& e : ex.object_array(it.key())) {
        const std::string test = e.choice("test", "", {"beats", "not_worse", "slope", "unbiased"});
        // A time-to-error experiment's runs all meet their target: what differs between labels is the time.
        if (c.time_to_error && test != "beats")
          e.fail("test",
                 "expected \"beats\" with \"metric\": \"wall_s\" in a time-to-error experiment (its runs' "
                 "errors all meet their target: compare the time they took)");
        // Across the scenes (analysis/check.py): a pooled test, or one that must hold in at least k scenes.
        if (e.has("over_scenes") || e.has("in_at_least")) {
          const std::string key = e.has("over_scenes") ? "over_scenes" : "in_at_least";
          if (it.key() != "*") e.fail(key, "expected it only among the expectations of \"*\" (every scene)");
          if (test != "beats" && test != "not_worse") e.fail(key, "expected it only in a beats or not_worse test");
          if (e.has("over_scenes") && e.has("in_at_least"))
            e.fail("in_at_least", "expected either \"over_scenes\" or \"in_at_least\", not both");
          if (e.has("over_scenes")) e.choice("over_scenes", "each", {"each", "pooled"});
          if (e.has("in_at_least"))
            e.integer("in_at_least", 1, static_cast<std::int64_t>(std::max<std::size_t>(1, scene_names.size())));
        }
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
          // The band as [lo, hi], or as the expected slope and a margin either side.
          read_algorithm_list(e, "algorithms", c);
          if (e.has("band") == (e.has("expected") || e.has("margin")))
            e.fail_value("band", "either \"band\": [lo, hi] or \"expected\" with \"margin\"");
          if (e.has("band")) {
            const json& band = e.array("band");
            if (band.size() != 2 || !band[0].is_number() || !band[1].is_number() ||
                !(band[0].get<double>() < band[1].get<double>()))
              e.fail_value("band", "[lo, hi] with lo < hi");
          } else {
            e.number("expected");
            e.in_range("margin", 0.05, 1e-6, 10.0);
          }
        }
        e.finish();
      }
    }
    ex.finish();
  }
  check.finish();
}

}  // namespace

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

namespace {
// The defaults, each replaced by the value the config's `block` gives for its key.
json settings_of(const json& source, const char* block, json defaults) {
  if (source.is_object() && source.contains(block) && source[block].is_object())
    for (auto& [key, value] : defaults.items())
      if (source[block].contains(key)) value = source[block][key];
  return defaults;
}
}  // namespace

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

namespace {

// "agreement": {alpha, tolerance, exclude: [{scene, algorithms, regions, reason}, ...]}, read by `pathlab
// agreement` (analysis/agreement.py documents the test). Its presence makes the driver record region means.
void read_agreement(JsonReader& r, const std::set<std::string>& scene_names, ExperimentConfig& c) {
  if (!r.has("agreement")) return;
  JsonReader agreement = r.object("agreement");
  agreement.in_range("alpha", kAgreementAlpha, 1e-6, 0.5);
  agreement.in_range("tolerance", kAgreementTolerance, 0.0, 0.01);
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

}  // namespace

RenderSettings render_settings(const ExperimentConfig& c, std::uint64_t seed, const std::atomic<bool>* cancel) {
  RenderSettings st;
  st.seed = seed;
  st.threads = c.threads;
  st.filter = c.point_filter ? RenderSettings::PixelFilter::Point : RenderSettings::PixelFilter::Box;
  st.cancel = cancel;
  return st;
}

std::span<const KeyDoc> experiment_keys() {
  static const KeyDoc keys[] = {
      {"`name`", "the experiment's name (the output folder's default name)", "the file's name without `.json`"},
      {"`scenes`", "scene files, relative to the experiment file", "required"},
      {"`algorithms`",
       "algorithm names, or `{\"algorithm\", \"params\", \"label\", \"adaptive\"}`; `adaptive`: `{\"mode\", "
       "\"threshold\", \"min_spp\", \"step\"}` (docs/adaptive.md; equal-spp only, `spp` the maximum)",
       "required"},
      {"`samplers`",
       "sampler names, or `{\"sampler\", \"params\"}`: every algorithm runs with each, labelled `<label>+<sampler>` "
       "unless the list is the default",
       "`[\"independent\"]`"},
      {"`mode`",
       "`equal-spp` with `spp` (increasing integers), or `equal-time` with `time_budgets` (seconds): each label then "
       "renders progressively until its budget is spent and reports the spp reached; passes double the samples while "
       "the doubled count is predicted to fit at the rate measured so far, then one pass takes what fits in the rest, "
       "so a run at a steady rate ends within 1/16 of its budget; or `time-to-error` with `targets` (decreasing relMSE "
       "values) and `max_seconds` (600 by default): a run per target and trial renders passes of an eighth of its "
       "samples so far (1 at first) until its image's relMSE against the reference is at most the target, or until "
       "`max_seconds` of rendering, and reports the spp and the time it took (`reached` 0 where it stopped at "
       "`max_seconds`)",
       "`equal-spp`"},
      {"`trials`", "independent trials per point, each with its own seed", "3"},
      {"`resolution`", "`[w, h]`, or a height keeping each scene's aspect", "the scene's"},
      {"`crop`", "per scene name, `[x0, x1, y0, y1]` fractions", "none"},
      {"`spp_scale`",
       "per scene name, an integer k in [1, 1024]: that scene renders k times every swept spp (equal-spp mode only), "
       "for a scene that needs more samples to reach the resolution the experiment is for. Its points keep their "
       "seeds; its runs.csv rows carry the spp rendered",
       "1"},
      {"`regions`",
       "per scene name, an object with `name`, `window` (`[x0, x1, y0, y1]`, fractions of the rendered film) and an "
       "optional `comment`: that window is also measured on its own (`region_*` columns; `check`'s `region_mse`)",
       "none"},
      {"`pixel_filter`",
       "`box` (jittered over the pixel) or `point` (camera rays through the pixel centres, so errors are "
       "light-transport noise only)",
       "`box`"},
      {"`reference`",
       "`{\"algorithm\", \"params\", \"spp\", \"seed\"}` (an algorithm with independent samples); `{\"analytic\": "
       "value}`; `\"use_analytic\": false` renders even where the scene has `analytic_radiance`; `\"second_seed\": S` "
       "also renders a second reference of seed S and compares the two (`check` prints it: z = sum (R1 - R2)^2 / sum "
       "(V1 + V2), 1 in expectation, agreeing within 3 standard errors)",
       "v1.1"},
      {"`seed`", "the experiment's seed, from which every trial's seed is hashed", "0"},
      {"`threads`", "render threads (0: all)", "0"},
      {"`write_images`", "write each run's EXR and squared-error EXR under `images/` (the report shows them)", "false"},
      {"`allow_noisy_reference`", "accept a reference below 16 x the largest spp", "false"},
      {"`check`", "the regression check's settings (below): `alpha`, `min_spp`, `margin`, `expectations`",
       "the defaults"},
      {"`agreement`",
       "`{\"alpha\", \"tolerance\", \"exclude\"}`: also record each run's region means in `region_means.csv`, "
       "tested by `pathlab agreement` (below)",
       "none"},
  };
  return keys;
}

ExperimentConfig load_experiment(const fs::path& file) { return parse_experiment(load_json_file(file), file); }

ExperimentConfig parse_experiment(const json& source, const fs::path& file) {
  ExperimentConfig c;
  c.file = file;
  c.source = source;
  const std::string f = file.string();
  JsonReader r(c.source, f);
  c.name = r.string("name", file.stem().string());
  if (!valid_label(c.name)) r.fail_value("name", "1 to 64 letters, digits or . - _ +");
  const std::set<std::string> scene_names = read_scenes(r, file, f, c);
  read_algorithms(r, f, c);
  read_schedule(r, f, c);
  read_adaptive_entries(f, c);
  if (c.time_to_error)
    for (const AlgorithmSpec& a : c.algorithms)
      if (a.learns)
        throw ConfigError(f + ": " + a.where + ": expected an algorithm that renders progressively in time-to-error " +
                          "mode, got " + a.algorithm + " with parameters that learn (its iterations start over " +
                          "with each render call)");
  c.trials = static_cast<int>(r.integer("trials", 3, 1, 1000));
  read_resolution(r, c);
  read_crops(r, f, scene_names, c);
  read_spp_scale(r, f, scene_names, c);
  read_regions(r, f, scene_names, c);
  read_reference(r, c);
  const auto reference = Algorithms::make(c.reference.algorithm, c.reference.params, f, "/reference");
  c.reference.effective = reference->describe();
  if (!c.reference.analytic && !reference->independent_samples())
    throw ConfigError(f + ": /reference/params: expected an algorithm whose samples are independent (a reference's " +
                      "per-pixel variance is its noise), got one that shares per-render state (bdpt's sds_photons)");
  c.allow_noisy_reference = r.boolean("allow_noisy_reference", false);
  // Scenes whose own analytic value serves as their reference need no rendered one.
  bool every_scene_analytic = c.reference.use_analytic;
  for (const auto& scene : c.scenes)
    every_scene_analytic = every_scene_analytic && load_scene_json(scene).contains("analytic_radiance");
  if (!c.timed() && !c.reference.analytic && !every_scene_analytic && !c.allow_noisy_reference) {
    std::uint64_t largest = c.spp.back();
    for (const auto& [scene, k] : c.spp_scale)
      largest = std::max<std::uint64_t>(largest, std::uint64_t{k} * c.spp.back());
    if (static_cast<std::uint64_t>(c.reference.spp) < 16 * largest)
      throw ConfigError(f + ": /reference/spp: expected at least 16 x the largest swept spp (" +
                        std::to_string(16 * largest) + "), got " + std::to_string(c.reference.spp) +
                        " (set \"allow_noisy_reference\": true to accept it)");
  }
  c.point_filter = r.choice("pixel_filter", "box", {"box", "point"}) == "point";
  c.seed = static_cast<std::uint64_t>(r.integer("seed", 0, 0, (1ll << 62)));
  c.threads = static_cast<int>(r.integer("threads", 0, 0, 1024));
  c.write_images = r.boolean("write_images", false);
  read_check(r, scene_names, c);
  read_agreement(r, scene_names, c);
  r.finish();
  return c;
}

}  // namespace pathlab::experiments
