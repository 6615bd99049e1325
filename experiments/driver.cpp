#include "driver.h"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <iostream>
#include <iterator>
#include <map>
#include <optional>
#include <ostream>
#include <set>
#include <tuple>

#include "csv.h"
#include "fileio.h"
#include "film.h"
#include "hash.h"
#include "image_io/image_io.h"
#include "integrator.h"
#include "metadata.h"
#include "metrics.h"
#include "progress.h"
#include "reference.h"
#include "region_means.h"
#include "render.h"
#include "rng.h"
#include "scene_loader.h"
#include "summary.h"

namespace pathlab::experiments {

namespace fs = std::filesystem;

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

  double pixels() const { return static_cast<double>(film.pixel_count()); }
  double rays_pp() const { return static_cast<double>(stats.total_rays()) / pixels(); }
  double per_bounce(std::uint64_t n) const {
    const double b = static_cast<double>(stats.rays.bounces);
    return b > 0 ? static_cast<double>(n) / b : 0.0;
  }
};

// The one schema of runs.csv: every column's name, meaning, kind and value, in file order. The CSV
// header, each row, shard rows, `pathlab columns`, OUT/columns.json (which analysis/ reads) and the table
// in docs/experiments.md all come from this list.
const std::vector<Column>& run_columns() {
  using R = const RunContext&;
  static const std::vector<Column> cols = {
      {"experiment", "experiment name", Column::Kind::Text, [](R r) { return r.config.name; }},
      {"scene", "scene file stem", Column::Kind::Text, [](R r) { return r.scene; }},
      {"algorithm", "registered version name", Column::Kind::Text, [](R r) { return r.algorithm.algorithm; }},
      {"label", "the algorithm entry's label (unique per experiment; names the sampler unless only the default)",
       Column::Kind::Text, [](R r) { return r.algorithm.label; }},
      {"sampler", "registered sampler name (pathlab samplers)", Column::Kind::Text,
       [](R r) { return r.algorithm.sampler.name; }},
      {"mode", "equal-spp or equal-time", Column::Kind::Text,
       [](R r) { return std::string(r.config.equal_time ? "equal-time" : "equal-spp"); }},
      {"budget_s", "time budget in seconds (equal-time), 0 otherwise", Column::Kind::Number,
       [](R r) { return fmt(r.point.budget); }},
      {"spp", "samples per pixel rendered (reached, in equal-time mode)", Column::Kind::Number,
       [](R r) { return fmt(static_cast<std::uint64_t>(r.spp)); }},
      {"trial", "trial index, 0-based", Column::Kind::Number, [](R r) { return std::to_string(r.trial); }},
      {"seed", "seed of the trial's random streams", Column::Kind::Text, [](R r) { return fmt(r.seed); }},
      {"width", "image width", Column::Kind::Number, [](R r) { return std::to_string(r.film.width()); }},
      {"height", "image height", Column::Kind::Number, [](R r) { return std::to_string(r.film.height()); }},
      {"mse", "mean squared error over pixels and channels", Column::Kind::Number,
       [](R r) { return fmt(r.metrics.mse); }},
      {"rmse", "sqrt(mse)", Column::Kind::Number, [](R r) { return fmt(r.metrics.rmse); }},
      {"relmse", "mean (x - r)^2 / (r + 0.01)^2", Column::Kind::Number, [](R r) { return fmt(r.metrics.relmse); }},
      {"mae", "mean absolute error", Column::Kind::Number, [](R r) { return fmt(r.metrics.mae); }},
      {"bias", "mean signed error x - r (a bias estimate)", Column::Kind::Number,
       [](R r) { return fmt(r.metrics.bias); }},
      {"mse_corrected", "mse minus the reference's mean per-pixel variance of its mean", Column::Kind::Number,
       [](R r) { return fmt(r.metrics.mse_corrected); }},
      {"region", "the scene's measured region (the experiment's regions), empty without one", Column::Kind::Text,
       [](R r) { return r.region; }},
      {"region_mse", "mse over the region's pixels (0 without one)", Column::Kind::Number,
       [](R r) { return fmt(r.region_metrics.mse); }},
      {"region_mse_corrected", "region_mse minus the reference's mean variance there", Column::Kind::Number,
       [](R r) { return fmt(r.region_metrics.mse_corrected); }},
      {"reference_noise", "the reference's mean per-pixel variance of its mean (0 when analytic)", Column::Kind::Number,
       [](R r) { return fmt(r.reference.mean_variance); }},
      {"wall_s", "wall-clock seconds of the render", Column::Kind::Number,
       [](R r) { return fmt(r.stats.wall_seconds); }},
      {"cpu_s", "process CPU seconds of the render", Column::Kind::Number,
       [](R r) { return fmt(r.stats.cpu_seconds); }},
      {"samples", "camera samples traced", Column::Kind::Number, [](R r) { return fmt(r.stats.samples); }},
      {"camera_rays_pp", "camera rays per pixel", Column::Kind::Number,
       [](R r) { return fmt(static_cast<double>(r.stats.rays.camera_rays) / r.pixels()); }},
      {"shadow_rays_pp", "shadow rays per pixel", Column::Kind::Number,
       [](R r) { return fmt(static_cast<double>(r.stats.rays.shadow_rays) / r.pixels()); }},
      {"indirect_rays_pp", "indirect (BRDF-sampled) rays per pixel", Column::Kind::Number,
       [](R r) { return fmt(static_cast<double>(r.stats.rays.indirect_rays) / r.pixels()); }},
      {"light_rays_pp", "light-subpath rays per pixel (bdpt; its connections count as shadow rays)",
       Column::Kind::Number, [](R r) { return fmt(static_cast<double>(r.stats.rays.light_rays) / r.pixels()); }},
      {"rays_pp", "all rays per pixel", Column::Kind::Number, [](R r) { return fmt(r.rays_pp()); }},
      {"rays_per_bounce", "(luminaire samples + indirect rays) per bounce: the design figure (2 for v1.1, 3 for v1.0m)",
       Column::Kind::Number,
       [](R r) { return fmt(r.per_bounce(r.stats.rays.light_samples + r.stats.rays.indirect_rays)); }},
      {"shadow_rays_per_bounce",
       "shadow rays actually traced per bounce (a light sample that cannot contribute traces none)",
       Column::Kind::Number, [](R r) { return fmt(r.per_bounce(r.stats.rays.shadow_rays)); }},
      {"mean_path_length", "surface hits per camera sample", Column::Kind::Number,
       [](R r) { return fmt(r.stats.mean_path_length()); }},
      {"light_path_length", "light-subpath vertices per camera sample, the light point included (bdpt)",
       Column::Kind::Number,
       [](R r) {
         return fmt(r.stats.samples ? static_cast<double>(r.stats.rays.light_vertices) / r.stats.samples : 0.0);
       }},
      {"mrays_per_s", "million rays per wall-clock second", Column::Kind::Number,
       [](R r) {
         const RenderStats& s = r.stats;
         return fmt(s.wall_seconds > 0 ? static_cast<double>(s.total_rays()) / s.wall_seconds * 1e-6 : 0.0);
       }},
      {"invalid_samples", "NaN, Inf or negative samples (excluded from the image)", Column::Kind::Number,
       [](R r) { return fmt(r.stats.invalid_samples()); }},
      {"depth_cap_hits", "paths cut by a depth cap (truncation bias)", Column::Kind::Number,
       [](R r) { return fmt(r.stats.rays.depth_cap_hits); }},
      {"efficiency_time", "1 / (mse x wall_s): what a user waits for", Column::Kind::Number,
       [](R r) {
         const double mse = r.metrics.mse, t = r.stats.wall_seconds;
         return fmt(mse > 0 && t > 0 ? 1.0 / (mse * t) : 0.0);
       }},
      {"efficiency_rays", "1 / (mse x rays_pp): deterministic for fixed seeds", Column::Kind::Number,
       [](R r) {
         const double mse = r.metrics.mse, rays = r.rays_pp();
         return fmt(mse > 0 && rays > 0 ? 1.0 / (mse * rays) : 0.0);
       }},
      {"fingerprint", "hash of everything that determines the run's metrics (for resuming)", Column::Kind::Text,
       [](R r) { return r.fingerprint; }},
  };
  return cols;
}

json columns_json() {
  json out = json::array();
  for (const auto& c : run_columns())
    out.push_back(
        {{"name", c.name}, {"meaning", c.meaning}, {"kind", c.kind == Column::Kind::Text ? "text" : "number"}});
  return out;
}

std::uint32_t next_equal_time_pass(std::uint32_t done, double seconds, double budget) {
  constexpr std::uint32_t kMaxSpp = 1u << 24;
  if (done == 0) return 1;
  if (done >= kMaxSpp || !(seconds < budget)) return 0;
  const double fit = std::floor((budget - seconds) / (seconds / done));
  const std::uint32_t next = std::min(done, kMaxSpp - done);
  if (fit >= next) return next;
  return fit >= std::max(1.0, done / 16.0) ? static_cast<std::uint32_t>(fit) : 0;
}

namespace {

struct RenderOutcome {
  Film film;
  RenderStats stats;
  std::uint32_t spp;
};

// Equal spp: one render. Equal time: passes scheduled by next_equal_time_pass.
RenderOutcome render_point(const Scene& scene, const Integrator& integ, const SamplerSpec& sampler,
                           const ExperimentConfig& c, const SweepPoint& pt, std::uint64_t seed) {
  RenderOutcome out{make_film(scene), RenderStats(), 0};
  RenderSettings st;
  st.seed = seed;
  st.sampler = sampler;
  st.threads = c.threads;
  st.filter = c.point_filter ? RenderSettings::PixelFilter::Point : RenderSettings::PixelFilter::Box;
  if (!c.equal_time) {
    st.spp = pt.spp;
    out.stats = render(scene, integ, st, out.film);
    out.spp = pt.spp;
    return out;
  }
  for (std::uint32_t pass = 1; pass > 0; pass = next_equal_time_pass(out.spp, out.stats.wall_seconds, pt.budget)) {
    st.first_sample = out.spp;
    st.spp = pass;
    out.stats.merge(render(scene, integ, st, out.film));
    out.spp += pass;
  }
  return out;
}

// The metrics over a window of the film (fractions, as a crop, rounded to pixels by window_pixels).
ErrorMetrics window_metrics(const std::vector<float>& image, const Reference& ref, int w, int h,
                            const std::array<float, 4>& window) {
  const PixelBounds b = window_pixels(window, w, h);
  std::vector<float> a, r, v;
  for (int y = b.y0; y < b.y1; ++y)
    for (int x = b.x0; x < b.x1; ++x)
      for (int c = 0; c < 3; ++c) {
        const std::size_t i = 3 * (static_cast<std::size_t>(y) * w + x) + c;
        a.push_back(image[i]);
        r.push_back(ref.mean[i]);
        if (!ref.variance.empty()) v.push_back(ref.variance[i]);
      }
  return a.empty() ? ErrorMetrics{} : compute_metrics(a, r, v);
}

void write_images(const fs::path& out, const std::string& scene, const std::string& label, const SweepPoint& pt,
                  int trial, const Film& film, const Reference& ref) {
  const fs::path dir = out / "images" / scene;
  fs::create_directories(dir);
  const std::string stem = label + (pt.spp ? "-spp" + std::to_string(pt.spp) : "-t" + fmt(pt.budget) + "s") + "-trial" +
                           std::to_string(trial);
  const auto img = film.mean_image();
  std::vector<float> err(img.size());
  for (std::size_t i = 0; i < img.size(); ++i) err[i] = (img[i] - ref.mean[i]) * (img[i] - ref.mean[i]);
  write_atomically(dir / (stem + ".exr"), [&](const fs::path& t) { write_exr(t, img, film.width(), film.height()); });
  write_atomically(dir / (stem + "-sqerr.exr"),
                   [&](const fs::path& t) { write_exr(t, err, film.width(), film.height()); });
}

json reference_record(const Reference& ref) {
  return {{"key", ref.key}, {"from_cache", ref.from_cache}, {"noise", ref.mean_variance}};
}

fs::path output_dir(const ExperimentConfig& c, const DriverOptions& opt) {
  return opt.out_dir.empty() ? fs::path("results") / c.name : opt.out_dir;
}

// The output folder's lock: a local run holds it alone, the jobs of a sweep and merges share it. A second
// process that would write the folder at the same time refuses at once rather than wait: two local runs
// of one folder would render the same runs twice, or, from different configs, overwrite each other.
FileLock lock_output_dir(const fs::path& out, FileLock::Mode mode) {
  const fs::path file = out / ".pathlab.lock";
  if (auto lock = FileLock::try_lock(file, mode)) return std::move(*lock);
  const std::string holder = FileLock::holder(file);
  throw ConfigError(out.string() + ": another pathlab process" + (holder.empty() ? "" : " (" + holder + ")") +
                    (mode == FileLock::Mode::Exclusive ? " is writing this output folder"
                                                       : " is running the whole experiment in this output folder") +
                    "; wait for it to finish, or give another --out");
}

// OUT/preregistration.json: the expectations in force when the folder's first run was about to render
// (each as canonical JSON with its hash), the check's settings, the time and the revision. Written once,
// before any run, and never rewritten, --fresh included: a fresh render of the same config reproduces the
// same data, so it cannot make an expectation fixed after that data confirmatory (a new pre-registration
// takes a new output folder, with its own seed). `runs_exist`: the folder holds runs that this run keeps
// (made before pre-registration existed), so none of its expectations was fixed before them; a --fresh
// run of such a folder discards them and registers.
void preregister(const json& config_source, const fs::path& out, bool runs_exist) {
  const fs::path file = out / "preregistration.json";
  std::error_code ec;
  if (fs::exists(file, ec)) {
    // A registration made before the runs stands. One that says the runs came first protects nothing: when
    // those runs are gone (a --fresh run discards them), the expectations are registered anew.
    bool stands = true;
    try {
      const json old = load_json_file(file);
      stands = !old.is_object() || old.value("fixed_before_runs", true) || runs_exist;
    } catch (const ConfigError&) {
      stands = runs_exist;  // a damaged record: made again before fresh runs
    }
    if (stands) return;
    fs::remove(file, ec);
  }
  json list = json::array();
  const json expectations = effective_expectations(config_source);
  for (auto it = expectations.begin(); it != expectations.end(); ++it)
    for (const json& e : it.value()) {
      const std::string canonical = e.dump();
      list.push_back(
          {{"scene", it.key()}, {"expectation", e}, {"canonical", canonical}, {"hash", hash_text(canonical)}});
    }
  const json doc = {{"fixed_before_runs", !runs_exist},
                    {"settings", check_settings(config_source)},
                    {"expectations", list},
                    {"provenance", provenance()}};
  // Create-if-absent, atomically: a complete temporary file hard-linked to the name (link fails if a job
  // of the same sweep got there first; its record stands).
  const fs::path tmp = out / (".preregistration.tmp" + std::to_string(::getpid()));
  write_text_atomically(tmp, doc.dump(2) + "\n");
  fs::create_hard_link(tmp, file, ec);
  fs::remove(tmp, ec);
}

bool holds_runs(const fs::path& out) {
  std::error_code ec;
  return !read_csv(out / "runs.csv").rows.empty() ||
         (fs::is_directory(out / "shards", ec) && !fs::is_empty(out / "shards", ec));
}

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

void write_reference_image(const ExperimentConfig& c, const fs::path& out, const std::string& scene_name,
                           const Scene& scene, const Reference& ref) {
  if (!c.write_images) return;
  const fs::path dir = out / "images" / scene_name;
  fs::create_directories(dir);
  const PixelBounds b = scene.pixel_bounds();
  write_atomically(dir / "reference.exr", [&](const fs::path& t) { write_exr(t, ref.mean, b.width(), b.height()); });
}

// Executes the jobs of one plan: the one code path of a local run and of `--job N`. Each scene is built
// once per process from the plan's parsed description, and its reference obtained once.
class JobExecutor {
 public:
  JobExecutor(const ExperimentConfig& c, const ExperimentPlan& p, const DriverOptions& opt)
      : m_c(c),
        m_p(p),
        m_opt(opt),
        m_out(output_dir(c, opt)),
        m_scenes(p.scenes.size()),
        m_refs(p.scenes.size()),
        m_shape_regions(p.scenes.size()) {}

  const fs::path& out_dir() const { return m_out; }

  // Job n's result as a shard: {job, kind, scene, fingerprint, reference, row (runs)}; `line` gets one
  // line for the log. A run needs its scene's reference: rendered here if may_render_reference, else it
  // must be in the cache.
  json execute(std::size_t n, bool may_render_reference, std::string* line) {
    const Job& j = m_p.jobs[n];
    const bool is_reference = j.kind == Job::Kind::Reference;
    const std::string& scene_name = m_p.scene_names[j.scene];
    const Reference& ref = reference(j.scene, is_reference || may_render_reference);
    if (ref.mean.empty())
      throw ConfigError(m_c.file.string() + ": --job " + std::to_string(n) + " needs the reference of " + scene_name +
                        ", which is not in " + m_opt.cache_dir.string() + " yet: run its reference job " +
                        std::to_string(*j.needs) + " first (--job " + std::to_string(*j.needs) + ")");
    json shard = {{"job", n},
                  {"kind", is_reference ? "reference" : "run"},
                  {"scene", scene_name},
                  {"fingerprint", j.fingerprint},
                  {"reference", reference_record(ref)}};
    if (const auto it = m_second.find(j.scene); it != m_second.end()) shard["reference"]["second"] = it->second;
    if (is_reference) {
      if (line) *line = "reference for " + scene_name + ": " + ref.key + (ref.from_cache ? " (cached)" : "");
      return shard;
    }
    const AlgorithmSpec& a = m_c.algorithms[j.algorithm];
    const SweepPoint pt = m_p.point_of(j);
    const auto integ =
        Algorithms::make(a.algorithm, a.params, m_c.file.string(), "/algorithms/" + std::to_string(j.algorithm));
    const RenderOutcome o = render_point(scene(j.scene), *integ, a.sampler, m_c, pt, j.seed);
    const std::vector<float> image = o.film.mean_image();
    const ErrorMetrics m = compute_metrics(image, ref.mean, ref.variance);
    const auto region = m_c.regions.find(scene_name);
    const std::string region_name = region == m_c.regions.end() ? "" : region->second.name;
    const ErrorMetrics rm = region == m_c.regions.end()
                                ? ErrorMetrics{}
                                : window_metrics(image, ref, o.film.width(), o.film.height(), region->second.window);
    const RunContext ctx{m_c,     scene_name, a, pt,          j.trial, j.seed, o.film,
                         o.stats, o.spp,      m, region_name, rm,      ref,    j.fingerprint};
    json row = json::object();
    for (const auto& col : run_columns()) row[col.name] = col.value(ctx);
    shard["row"] = row;
    if (m_c.region_means) {
      json means = json::array();
      const auto window = region == m_c.regions.end() ? std::nullopt : std::optional(region->second.window);
      for (const RegionMean& r : region_means(image, ref.mean, shape_regions_of(j.scene), region_name, window)) {
        json m = {{"region", r.region},
                  {"pixels", fmt(static_cast<std::uint64_t>(r.pixels))},
                  {"mean", fmt(r.mean)},
                  {"reference_mean", fmt(r.reference_mean)}};
        for (std::size_t g = 0; g < kRegionGroups; ++g) m["group" + std::to_string(g)] = fmt(r.groups[g]);
        means.push_back(m);
      }
      shard["region_means"] = means;
    }
    if (m_c.write_images) write_images(m_out, scene_name, a.label, pt, j.trial, o.film, ref);
    if (line)
      *line = scene_name + " " + a.label + (m_c.equal_time ? " budget=" + fmt(pt.budget) + "s" : "") +
              " spp=" + std::to_string(o.spp) + " trial=" + std::to_string(j.trial) + " rmse=" + fmt(m.rmse) + " (" +
              fmt(o.stats.wall_seconds) + " s)";
    return shard;
  }

 private:
  const Scene& scene(std::size_t si) {
    if (!m_scenes[si]) m_scenes[si].emplace(SceneDesc(m_p.scenes[si]));
    return *m_scenes[si];
  }
  const ShapeRegions& shape_regions_of(std::size_t si) {
    if (!m_shape_regions[si]) m_shape_regions[si] = shape_regions(scene(si));
    return *m_shape_regions[si];
  }
  const Reference& reference(std::size_t si, bool may_render) {
    if (m_refs[si] && !m_refs[si]->mean.empty()) return *m_refs[si];
    const std::string& name = m_p.scene_names[si];
    const bool show = may_render && ProgressBar::stderr_is_terminal();
    ProgressBar bar("reference " + name, show);
    if (m_opt.log && !show && may_render) *m_opt.log << "reference for " << name << " ..." << std::endl;
    // A cache problem or a wait is one line of its own, below the progress bar.
    auto warn_below = [](ProgressBar& b) {
      return [&b](const std::string& line) {
        b.finish();
        std::cerr << "pathlab: " << line << std::endl;
      };
    };
    m_refs[si] = obtain_reference(
        m_c, m_p.scene_hashes[si], scene(si), m_opt.cache_dir, [&](double f) { bar.update(f); }, may_render,
        warn_below(bar));
    bar.finish();
    // The reference image is written where the reference is made or first used by a local run, not by every
    // run job of a sweep.
    if (may_render && !m_refs[si]->mean.empty()) write_reference_image(m_c, m_out, name, scene(si), *m_refs[si]);
    // The second reference, where the experiment asks for one, is made and compared with the first where the
    // first may be rendered (the reference job, a local run).
    if (may_render && m_c.reference.second_seed && !m_refs[si]->analytic && !m_refs[si]->mean.empty()) {
      ExperimentConfig second = m_c;
      second.reference = second_reference_spec(m_c.reference);
      ProgressBar bar2("second reference " + name, show);
      const Reference r2 = obtain_reference(
          second, m_p.scene_hashes[si], scene(si), m_opt.cache_dir, [&](double f) { bar2.update(f); }, true,
          warn_below(bar2));
      bar2.finish();
      json record = reference_agreement(*m_refs[si], r2);
      record["key"] = r2.key;
      record["seed"] = *m_c.reference.second_seed;
      record["from_cache"] = r2.from_cache;
      record["noise"] = r2.mean_variance;
      m_second[si] = record;
    }
    return *m_refs[si];
  }

  const ExperimentConfig& m_c;
  const ExperimentPlan& m_p;
  const DriverOptions& m_opt;
  fs::path m_out;
  std::vector<std::optional<Scene>> m_scenes;
  std::vector<std::optional<Reference>> m_refs;
  std::map<std::size_t, json> m_second;  // by scene: the second reference's record
  std::vector<std::optional<ShapeRegions>> m_shape_regions;
};

// The outputs of an experiment assembled from its plan (plan.json's form) and the shards present: rows
// in plan order, the references by scene, and what is missing. The one assembly of a local run and of a
// merge.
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
// Where the shard's part of a row begins: its "region" column.
std::size_t region_mean_first_field() {
  const auto& cols = region_mean_columns();
  return static_cast<std::size_t>(std::find(cols.begin(), cols.end(), "region") - cols.begin());
}

bool records_region_means(const json& plan) {
  return plan.contains("config") && plan["config"].is_object() && plan["config"].contains("agreement");
}

// A string member of a document read back from disk, or "" when `j` is no object or the member no string
// (a hand-edited or damaged file is then a missing shard, never a type error).
std::string string_member(const json& j, const char* key) {
  if (!j.is_object()) return "";
  const auto it = j.find(key);
  return it != j.end() && it->is_string() ? it->get<std::string>() : "";
}

// Whether a number column's text is a number (a row of a damaged shard or runs.csv is then missing, and
// rendered again, instead of failing the summary).
bool is_number_text(const std::string& text) {
  char* end = nullptr;
  std::strtod(text.c_str(), &end);
  return !text.empty() && end == text.c_str() + text.size();
}

// A run shard's row, every column present, as text, and a number where the schema says so; nullopt for
// anything else.
std::optional<std::map<std::string, std::string>> shard_row(const json& shard) {
  if (!shard.is_object() || !shard.contains("row") || !shard["row"].is_object()) return std::nullopt;
  const json& r = shard["row"];
  std::map<std::string, std::string> row;
  for (const auto& c : run_columns()) {
    if (!r.contains(c.name) || !r[c.name].is_string()) return std::nullopt;
    const std::string& v = r[c.name].get_ref<const std::string&>();
    if (c.kind == Column::Kind::Number && !is_number_text(v)) return std::nullopt;
    row[c.name] = v;
  }
  return row;
}

// Raises ConfigError naming the first entry of `plan`'s job list that pathlab did not write: the assembly
// reads every entry as {job: index, kind, scene, fingerprint}.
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

// The one writer of an experiment's outputs: runs.csv and columns.json always; summary.csv and costs.csv
// once every run is in; manifest.json last.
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
                   {"preregistration", json()},
                   {"provenance", provenance()}};
  if (std::error_code ec; fs::exists(out / "preregistration.json", ec)) {
    try {
      manifest["preregistration"] = load_json_file(out / "preregistration.json");
    } catch (const ConfigError& e) {
      manifest["preregistration"] = {{"damaged", e.what()}};
    }
  }
  manifest.update(counts);
  write_text_atomically(out / "manifest.json", manifest.dump(2) + "\n");
}

}  // namespace

DriverResult run_experiment(const ExperimentConfig& c, const DriverOptions& opt) {
  const auto t0 = std::chrono::steady_clock::now();
  const ExperimentPlan plan = plan_experiment(c);
  const json plan_json = plan_to_json(c, plan);
  JobExecutor exec(c, plan, opt);
  DriverResult result;
  result.out_dir = exec.out_dir();
  ensure_writable_directory(result.out_dir);
  const FileLock lock = lock_output_dir(result.out_dir, FileLock::Mode::Exclusive);
  preregister(c.source, result.out_dir, !opt.fresh && holds_runs(result.out_dir));

  // The shards of this run, in memory: the finished rows of an earlier run (by fingerprint, from
  // runs.csv) and the jobs executed now.
  std::map<std::size_t, json> shards;
  if (!opt.fresh) {
    const Table old = read_csv(result.out_dir / "runs.csv");
    std::vector<std::string> names;
    for (const auto& col : run_columns()) names.push_back(col.name);
    // A run of an agreement experiment is reused only with its region means (region_means.csv).
    const bool with_means = records_region_means(plan_json);
    std::map<std::string, json> means_of;
    if (with_means) {
      const Table old_means = read_csv(result.out_dir / "region_means.csv");
      if (old_means.columns == region_mean_columns()) {
        for (const auto& r : old_means.rows) {
          json m = json::object();
          for (std::size_t k = region_mean_first_field(); k + 1 < r.size(); ++k) m[old_means.columns[k]] = r[k];
          means_of[r.back()].push_back(m);
        }
      }
    }
    if (old.columns == names) {
      std::map<std::string, const std::vector<std::string>*> by_fingerprint;
      for (const auto& r : old.rows) by_fingerprint[r.back()] = &r;
      for (std::size_t i = plan.reference_jobs; i < plan.jobs.size(); ++i)
        if (const auto it = by_fingerprint.find(plan.jobs[i].fingerprint); it != by_fingerprint.end()) {
          if (with_means && !means_of.count(it->first)) continue;
          json row = json::object();
          for (std::size_t k = 0; k < names.size(); ++k) row[names[k]] = (*it->second)[k];
          shards[i] = {{"fingerprint", plan.jobs[i].fingerprint}, {"row", row}};
          if (with_means) shards[i]["region_means"] = means_of[it->first];
        }
    }
  }
  result.runs_total = plan.run_jobs();
  result.runs_reused = shards.size();
  auto shard_of = [&](std::size_t n) -> const json* {
    const auto it = shards.find(n);
    return it == shards.end() ? nullptr : &it->second;
  };
  auto counts = [&] { return json{{"runs_rendered_now", result.runs_done_now}, {"runs_reused", result.runs_reused}}; };

  ProgressBar bar("experiment " + c.name, ProgressBar::stderr_is_terminal());
  const bool log = opt.log && !bar.enabled();
  auto last_write = std::chrono::steady_clock::time_point{};
  // References first, for the scenes that still have runs to do; then the runs, in plan order, except that
  // an equal-time experiment runs each (scene, budget, trial) of all its labels back to back: a run's
  // samples depend on the machine's speed while it runs, and on a shared machine that drifts, so the runs
  // a comparison pairs are rendered close together in time (the outputs are assembled in plan order).
  std::vector<std::size_t> order(plan.jobs.size());
  for (std::size_t n = 0; n < order.size(); ++n) order[n] = n;
  if (c.equal_time)
    std::stable_sort(order.begin() + static_cast<std::ptrdiff_t>(plan.reference_jobs), order.end(),
                     [&](std::size_t a, std::size_t b) {
                       const Job &x = plan.jobs[a], &y = plan.jobs[b];
                       return std::tie(x.scene, x.point, x.trial) < std::tie(y.scene, y.point, y.trial);
                     });
  for (const std::size_t n : order) {
    const Job& j = plan.jobs[n];
    if (shards.count(n)) continue;
    if (j.kind == Job::Kind::Reference) {
      bool needed = false;
      for (std::size_t i = plan.reference_jobs; i < plan.jobs.size(); ++i)
        needed = needed || (plan.jobs[i].scene == j.scene && !shards.count(i));
      if (!needed) continue;
    } else if (opt.max_runs >= 0 && static_cast<std::int64_t>(result.runs_done_now) >= opt.max_runs) {
      break;
    }
    std::string line;
    shards[n] = exec.execute(n, /*may_render_reference=*/true, &line);
    if (j.kind == Job::Kind::Run) {
      ++result.runs_done_now;
      // Rewritten at most once a second: assembling and writing are linear in the runs, so after every
      // run they would be quadratic in a sweep of thousands of short runs.
      if (seconds_since(last_write) >= 1.0) {
        const Assembly so_far = assemble(plan_json, shard_of);
        write_csv(result.out_dir / "runs.csv", so_far.runs);
        if (records_region_means(plan_json)) write_csv(result.out_dir / "region_means.csv", so_far.region_means);
        last_write = std::chrono::steady_clock::now();
      }
      const std::size_t finished = result.runs_reused + result.runs_done_now;
      bar.update(static_cast<double>(finished) / static_cast<double>(result.runs_total));
      if (log) *opt.log << "[" << finished << "/" << result.runs_total << "] " << line << std::endl;
    } else if (log) {
      *opt.log << line << std::endl;
    }
  }
  bar.finish();
  const Assembly a = assemble(plan_json, shard_of);
  result.complete = a.complete();
  write_outputs(result.out_dir, plan_json, a, counts(), seconds_since(t0));
  return result;
}

JobResult run_job(const ExperimentConfig& c, const DriverOptions& opt, std::int64_t index) {
  const auto t0 = std::chrono::steady_clock::now();
  const ExperimentPlan plan = plan_experiment(c);
  if (index < 0 || static_cast<std::size_t>(index) >= plan.jobs.size())
    throw ConfigError(c.file.string() + ": --job " + std::to_string(index) + ": expected a job index from 0 to " +
                      std::to_string(plan.jobs.size() - 1) + " (see --list-jobs)");
  const auto n = static_cast<std::size_t>(index);
  JobExecutor exec(c, plan, opt);
  JobResult result;
  result.out_dir = exec.out_dir();
  result.shard = shard_path(result.out_dir, n);
  ensure_writable_directory(result.out_dir);
  const FileLock lock = lock_output_dir(result.out_dir, FileLock::Mode::Shared);
  preregister(c.source, result.out_dir, !opt.fresh && holds_runs(result.out_dir));
  write_plan(c, plan, result.out_dir);
  ensure_writable_directory(result.shard.parent_path());
  if (!opt.fresh && fs::exists(result.shard)) {
    try {
      const json shard = load_json_file(result.shard);
      if (string_member(shard, "fingerprint") == plan.jobs[n].fingerprint &&
          (plan.jobs[n].kind == Job::Kind::Reference || shard_row(shard))) {
        result.reused = true;
        return result;
      }
    } catch (const ConfigError&) {
      // an unreadable shard is replaced
    }
  }
  json shard = exec.execute(n, /*may_render_reference=*/false, &result.description);
  shard["wall_seconds"] = seconds_since(t0);
  shard["provenance"] = provenance();
  write_text_atomically(result.shard, shard.dump(1) + "\n");
  return result;
}

MergeResult merge_shards(const fs::path& dir) {
  const auto t0 = std::chrono::steady_clock::now();
  const fs::path plan_file = dir / "plan.json";
  std::error_code ec;
  if (!fs::is_regular_file(plan_file, ec))
    throw ConfigError(dir.string() +
                      ": expected the output folder of a sharded experiment, with a plan.json "
                      "(written by pathlab experiment CONFIG --job N and by pathlab slurm)");
  const FileLock lock = lock_output_dir(dir, FileLock::Mode::Shared);
  const json plan = load_json_file(plan_file);
  require_job_list(plan, plan_file);
  std::map<std::size_t, json> loaded;
  const Assembly a = assemble(plan, [&](std::size_t n) -> const json* {
    const fs::path file = shard_path(dir, n);
    std::error_code e;
    if (!fs::exists(file, e)) return nullptr;
    return &(loaded[n] = load_json_file(file));
  });
  MergeResult result;
  result.runs_total = a.runs_total;
  result.runs_merged = a.runs.rows.size();
  result.missing_runs = a.missing_runs;
  result.missing_references = a.missing_references;
  result.complete = a.complete();
  write_outputs(dir, plan, a, json{{"runs_merged_from_shards", result.runs_merged}}, seconds_since(t0));
  return result;
}

}  // namespace pathlab::experiments
