#include "experiment_config.h"

#include <set>

#include "algorithm.h"
#include "check_config.h"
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

}  // namespace

RenderSettings render_settings(const ExperimentConfig& c, std::uint64_t seed, const std::atomic<bool>* cancel) {
  RenderSettings st;
  st.seed = seed;
  st.threads = c.threads;
  st.filter = c.point_filter ? RenderSettings::PixelFilter::Point : RenderSettings::PixelFilter::Box;
  st.cancel = cancel;
  return st;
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
