#include "driver.h"

#include <chrono>
#include <fstream>
#include <iterator>
#include <map>
#include <ostream>
#include <set>

#include "csv.h"
#include "fileio.h"
#include "film.h"
#include "image_io/image_io.h"
#include "integrator.h"
#include "metadata.h"
#include "metrics.h"
#include "progress.h"
#include "reference.h"
#include "render.h"
#include "rng.h"
#include "scene_loader.h"
#include "summary.h"

namespace pathlab::experiments {

namespace fs = std::filesystem;

const std::vector<std::pair<std::string, std::string>>& run_columns() {
  static const std::vector<std::pair<std::string, std::string>> cols = {
      {"experiment", "experiment name"},
      {"scene", "scene file stem"},
      {"algorithm", "registered version name"},
      {"label", "the algorithm entry's label (unique per experiment; names the sampler unless only the default)"},
      {"sampler", "registered sampler name (pathlab samplers)"},
      {"mode", "equal-spp or equal-time"},
      {"budget_s", "time budget in seconds (equal-time), 0 otherwise"},
      {"spp", "samples per pixel rendered (reached, in equal-time mode)"},
      {"trial", "trial index, 0-based"},
      {"seed", "seed of the trial's random streams"},
      {"width", "image width"},
      {"height", "image height"},
      {"mse", "mean squared error over pixels and channels"},
      {"rmse", "sqrt(mse)"},
      {"relmse", "mean (x - r)^2 / (r + 0.01)^2"},
      {"mae", "mean absolute error"},
      {"bias", "mean signed error x - r (a bias estimate)"},
      {"mse_corrected", "mse minus the reference's mean per-pixel variance of its mean"},
      {"reference_noise", "the reference's mean per-pixel variance of its mean (0 when analytic)"},
      {"wall_s", "wall-clock seconds of the render"},
      {"cpu_s", "process CPU seconds of the render"},
      {"samples", "camera samples traced"},
      {"camera_rays_pp", "camera rays per pixel"},
      {"shadow_rays_pp", "shadow rays per pixel"},
      {"indirect_rays_pp", "indirect (BRDF-sampled) rays per pixel"},
      {"rays_pp", "all rays per pixel"},
      {"rays_per_bounce", "(luminaire samples + indirect rays) per bounce: the design figure (2 for v1.1, 3 for v1.0m)"},
      {"shadow_rays_per_bounce", "shadow rays actually traced per bounce (a light sample that cannot contribute traces none)"},
      {"mean_path_length", "surface hits per camera sample"},
      {"mrays_per_s", "million rays per wall-clock second"},
      {"invalid_samples", "NaN, Inf or negative samples (excluded from the image)"},
      {"depth_cap_hits", "paths cut by a depth cap (truncation bias)"},
      {"efficiency_time", "1 / (mse x wall_s): what a user waits for"},
      {"efficiency_rays", "1 / (mse x rays_pp): deterministic for fixed seeds"},
      {"fingerprint", "hash of everything that determines the run's metrics (for resuming)"},
  };
  return cols;
}

namespace {

struct RenderOutcome {
  Film film;
  RenderStats stats;
  std::uint32_t spp;
};

// Equal spp: one render. Equal time: passes of 1, 1, 2, 4, ... spp until the budget is spent (the next
// pass is skipped when its predicted time would overrun the budget).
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
  std::uint32_t pass = 1;
  while (true) {
    st.first_sample = out.spp;
    st.spp = pass;
    out.stats.merge(render(scene, integ, st, out.film));
    out.spp += pass;
    const double per_spp = out.stats.wall_seconds / out.spp;
    const std::uint32_t next = out.spp;  // doubling
    if (out.stats.wall_seconds + per_spp * next > pt.budget || out.spp >= (1u << 24)) break;
    pass = next;
  }
  return out;
}

std::map<std::string, std::string> make_row(const ExperimentConfig& c, const std::string& scene, const AlgorithmSpec& a,
                                            const SweepPoint& pt, int trial, std::uint64_t seed, const RenderOutcome& o,
                                            const ErrorMetrics& m, const Reference& ref, const std::string& fingerprint) {
  const double px = static_cast<double>(o.film.pixel_count());
  const RenderStats& s = o.stats;
  const double rays_pp = static_cast<double>(s.total_rays()) / px;
  const double bounces = static_cast<double>(s.rays.bounces);
  return {{"experiment", c.name},
          {"scene", scene},
          {"algorithm", a.algorithm},
          {"label", a.label},
          {"sampler", a.sampler.name},
          {"mode", c.equal_time ? "equal-time" : "equal-spp"},
          {"budget_s", fmt(pt.budget)},
          {"spp", fmt(static_cast<std::uint64_t>(o.spp))},
          {"trial", std::to_string(trial)},
          {"seed", fmt(seed)},
          {"width", std::to_string(o.film.width())},
          {"height", std::to_string(o.film.height())},
          {"mse", fmt(m.mse)},
          {"rmse", fmt(m.rmse)},
          {"relmse", fmt(m.relmse)},
          {"mae", fmt(m.mae)},
          {"bias", fmt(m.bias)},
          {"mse_corrected", fmt(m.mse_corrected)},
          {"reference_noise", fmt(ref.mean_variance)},
          {"wall_s", fmt(s.wall_seconds)},
          {"cpu_s", fmt(s.cpu_seconds)},
          {"samples", fmt(s.samples)},
          {"camera_rays_pp", fmt(static_cast<double>(s.rays.camera_rays) / px)},
          {"shadow_rays_pp", fmt(static_cast<double>(s.rays.shadow_rays) / px)},
          {"indirect_rays_pp", fmt(static_cast<double>(s.rays.indirect_rays) / px)},
          {"rays_pp", fmt(rays_pp)},
          {"rays_per_bounce", fmt(bounces > 0 ? static_cast<double>(s.rays.light_samples + s.rays.indirect_rays) / bounces : 0.0)},
          {"shadow_rays_per_bounce", fmt(bounces > 0 ? static_cast<double>(s.rays.shadow_rays) / bounces : 0.0)},
          {"mean_path_length", fmt(s.mean_path_length())},
          {"mrays_per_s", fmt(s.wall_seconds > 0 ? static_cast<double>(s.total_rays()) / s.wall_seconds * 1e-6 : 0.0)},
          {"invalid_samples", fmt(s.invalid_samples())},
          {"depth_cap_hits", fmt(s.rays.depth_cap_hits)},
          {"efficiency_time", fmt(m.mse > 0 && s.wall_seconds > 0 ? 1.0 / (m.mse * s.wall_seconds) : 0.0)},
          {"efficiency_rays", fmt(m.mse > 0 && rays_pp > 0 ? 1.0 / (m.mse * rays_pp) : 0.0)},
          {"fingerprint", fingerprint}};
}

void write_images(const fs::path& out, const std::string& scene, const std::string& label, const SweepPoint& pt, int trial,
                  const Film& film, const Reference& ref) {
  const fs::path dir = out / "images" / scene;
  fs::create_directories(dir);
  const std::string stem = label + (pt.spp ? "-spp" + std::to_string(pt.spp) : "-t" + fmt(pt.budget) + "s") + "-trial" + std::to_string(trial);
  const auto img = film.mean_image();
  std::vector<float> err(img.size());
  for (std::size_t i = 0; i < img.size(); ++i) err[i] = (img[i] - ref.mean[i]) * (img[i] - ref.mean[i]);
  write_atomically(dir / (stem + ".exr"), [&](const fs::path& t) { write_exr(t, img, film.width(), film.height()); });
  write_atomically(dir / (stem + "-sqerr.exr"), [&](const fs::path& t) { write_exr(t, err, film.width(), film.height()); });
}

}  // namespace


namespace {

json reference_record(const Reference& ref) {
  return {{"key", ref.key}, {"from_cache", ref.from_cache}, {"noise", ref.mean_variance}};
}

fs::path output_dir(const ExperimentConfig& c, const DriverOptions& opt) {
  return opt.out_dir.empty() ? fs::path("results") / c.name : opt.out_dir;
}

void write_reference_image(const ExperimentConfig& c, const fs::path& out, const std::string& scene_name,
                           const Scene& scene, const Reference& ref) {
  if (!c.write_images) return;
  const fs::path dir = out / "images" / scene_name;
  fs::create_directories(dir);
  const PixelBounds b = scene.pixel_bounds();
  write_atomically(dir / "reference.exr", [&](const fs::path& t) { write_exr(t, ref.mean, b.width(), b.height()); });
}

struct RunRecord {
  std::vector<std::string> row;  // in run_columns() order
  double rmse = 0.0, wall_s = 0.0;
  std::uint32_t spp = 0;
};

// Renders run job `j` of the plan against its scene's reference; writes its images when asked for.
RunRecord render_run(const ExperimentConfig& c, const ExperimentPlan& p, const Job& j, const Scene& scene,
                     const Reference& ref, const fs::path& out) {
  const AlgorithmSpec& a = c.algorithms[j.algorithm];
  const SweepPoint& pt = p.points[j.point];
  const std::string& scene_name = p.scene_names[j.scene];
  const auto integ = Registry::create(a.algorithm, a.params, c.file.string(), "/algorithms/" + std::to_string(j.algorithm));
  const RenderOutcome o = render_point(scene, *integ, a.sampler, c, pt, j.seed);
  const ErrorMetrics m = compute_metrics(o.film.mean_image(), ref.mean, ref.variance);
  Table one;
  for (const auto& [name, doc] : run_columns()) one.columns.push_back(name);
  one.add(make_row(c, scene_name, a, pt, j.trial, j.seed, o, m, ref, j.fingerprint));
  if (c.write_images) write_images(out, scene_name, a.label, pt, j.trial, o.film, ref);
  return {one.rows[0], m.rmse, o.stats.wall_seconds, o.spp};
}

Table empty_runs_table() {
  Table t;
  for (const auto& [name, doc] : run_columns()) t.columns.push_back(name);
  return t;
}

// runs.csv always; summary.csv and costs.csv once every run is in; manifest.json last.
void write_outputs(const fs::path& out, const Table& runs, bool complete, const json& manifest) {
  write_csv(out / "runs.csv", runs);
  if (complete) {
    write_csv(out / "summary.csv", summarise_runs(runs));
    write_csv(out / "costs.csv", cost_table(runs));
  }
  write_text_atomically(out / "manifest.json", manifest.dump(2) + "\n");
}

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

DriverResult run_experiment(const ExperimentConfig& c, const DriverOptions& opt) {
  const auto t0 = std::chrono::steady_clock::now();
  DriverResult result;
  result.out_dir = output_dir(c, opt);
  ensure_writable_directory(result.out_dir);
  const ExperimentPlan plan = plan_experiment(c);

  Table runs = empty_runs_table();
  std::map<std::string, std::vector<std::string>> finished;  // fingerprint -> row
  if (!opt.fresh) {
    const Table old = read_csv(result.out_dir / "runs.csv");
    if (old.columns == runs.columns)
      for (const auto& r : old.rows) finished[r.back()] = r;
  }
  std::vector<std::size_t> run_jobs;
  for (std::size_t i = plan.reference_jobs; i < plan.jobs.size(); ++i) run_jobs.push_back(i);
  result.runs_total = run_jobs.size();
  auto is_done = [&](std::size_t i) { return finished.count(plan.jobs[i].fingerprint) > 0; };
  auto rebuild_rows = [&] {
    runs.rows.clear();
    for (std::size_t i : run_jobs)
      if (is_done(i)) runs.rows.push_back(finished[plan.jobs[i].fingerprint]);
  };
  for (std::size_t i : run_jobs) result.runs_reused += is_done(i) ? 1 : 0;

  ProgressBar bar("experiment " + c.name, ProgressBar::stderr_is_terminal());
  const bool log = opt.log && !bar.enabled();
  json reference_keys = json::object();
  for (std::size_t si = 0; si < c.scenes.size(); ++si) {
    bool any_missing = false;
    for (std::size_t i : run_jobs) any_missing = any_missing || (plan.jobs[i].scene == si && !is_done(i));
    if (!any_missing) continue;
    const std::string& scene_name = plan.scene_names[si];
    const Scene scene(load_at_resolution(c, c.scenes[si]));
    if (log) *opt.log << "reference for " << scene_name << " ..." << std::endl;
    ProgressBar ref_bar("reference " + scene_name, ProgressBar::stderr_is_terminal());
    const Reference ref = obtain_reference(c, plan.scene_hashes[si], scene, opt.cache_dir, [&](double f) { ref_bar.update(f); });
    ref_bar.finish();
    write_reference_image(c, result.out_dir, scene_name, scene, ref);
    reference_keys[scene_name] = reference_record(ref);
    if (log) *opt.log << "reference for " << scene_name << ": " << ref.key << (ref.from_cache ? " (cached)" : "") << std::endl;
    for (std::size_t i : run_jobs) {
      const Job& j = plan.jobs[i];
      if (j.scene != si || is_done(i)) continue;
      if (opt.max_runs >= 0 && static_cast<std::int64_t>(result.runs_done_now) >= opt.max_runs) break;
      const RunRecord rec = render_run(c, plan, j, scene, ref, result.out_dir);
      finished[j.fingerprint] = rec.row;
      ++result.runs_done_now;
      rebuild_rows();
      write_csv(result.out_dir / "runs.csv", runs);
      const std::size_t finished_count = result.runs_reused + result.runs_done_now;
      bar.update(static_cast<double>(finished_count) / result.runs_total);
      if (log)
        *opt.log << "[" << finished_count << "/" << result.runs_total << "] " << scene_name << " "
                 << c.algorithms[j.algorithm].label
                 << (c.equal_time ? " budget=" + fmt(plan.points[j.point].budget) + "s" : "") << " spp=" << rec.spp
                 << " trial=" << j.trial << " rmse=" << fmt(rec.rmse) << " (" << fmt(rec.wall_s) << " s)" << std::endl;
    }
  }
  bar.finish();
  rebuild_rows();
  result.complete = runs.rows.size() == run_jobs.size();
  const json manifest = {{"experiment", c.name},
                         {"config_file", c.file.string()},
                         {"config", c.source},
                         {"complete", result.complete},
                         {"runs", result.runs_total},
                         {"runs_rendered_now", result.runs_done_now},
                         {"runs_reused", result.runs_reused},
                         {"references", reference_keys},
                         {"wall_seconds", seconds_since(t0)},
                         {"provenance", provenance()}};
  write_outputs(result.out_dir, runs, result.complete, manifest);
  return result;
}

fs::path shard_path(const fs::path& out_dir, std::size_t job) {
  return out_dir / "shards" / ("job-" + std::to_string(job) + ".json");
}

void write_plan(const ExperimentConfig& c, const ExperimentPlan& plan, const fs::path& out_dir) {
  ensure_writable_directory(out_dir);
  const std::string text = plan_to_json(c, plan).dump(1) + "\n";
  std::ifstream in(out_dir / "plan.json", std::ios::binary);
  const std::string old((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (old != text) write_text_atomically(out_dir / "plan.json", text);
}

JobResult run_job(const ExperimentConfig& c, const DriverOptions& opt, std::int64_t index) {
  const auto t0 = std::chrono::steady_clock::now();
  const ExperimentPlan plan = plan_experiment(c);
  if (index < 0 || static_cast<std::size_t>(index) >= plan.jobs.size())
    throw ConfigError(c.file.string() + ": --job " + std::to_string(index) + ": expected a job index from 0 to " +
                      std::to_string(plan.jobs.size() - 1) + " (see --list-jobs)");
  const auto n = static_cast<std::size_t>(index);
  const Job& j = plan.jobs[n];
  JobResult result;
  result.out_dir = output_dir(c, opt);
  result.shard = shard_path(result.out_dir, n);
  write_plan(c, plan, result.out_dir);
  ensure_writable_directory(result.shard.parent_path());
  if (!opt.fresh && fs::exists(result.shard)) {
    try {
      if (load_json_file(result.shard).value("fingerprint", "") == j.fingerprint) {
        result.reused = true;
        return result;
      }
    } catch (const ConfigError&) {
      // an unreadable shard is replaced
    }
  }
  const std::string& scene_name = plan.scene_names[j.scene];
  const Scene scene(load_at_resolution(c, c.scenes[j.scene]));
  const bool is_reference = j.kind == Job::Kind::Reference;
  ProgressBar ref_bar("reference " + scene_name, is_reference && ProgressBar::stderr_is_terminal());
  const Reference ref = obtain_reference(c, plan.scene_hashes[j.scene], scene, opt.cache_dir,
                                         [&](double f) { ref_bar.update(f); }, /*may_render=*/is_reference);
  ref_bar.finish();
  if (ref.mean.empty())
    throw ConfigError(c.file.string() + ": --job " + std::to_string(n) + " needs the reference of " + scene_name +
                      ", which is not in " + opt.cache_dir.string() + " yet: run its reference job " +
                      std::to_string(*j.needs) + " first (--job " + std::to_string(*j.needs) + ")");
  json shard = {{"job", n},
                {"kind", is_reference ? "reference" : "run"},
                {"scene", scene_name},
                {"fingerprint", j.fingerprint},
                {"reference", reference_record(ref)}};
  if (is_reference) {
    write_reference_image(c, result.out_dir, scene_name, scene, ref);
    result.description = "reference for " + scene_name + ": " + ref.key + (ref.from_cache ? " (cached)" : "");
  } else {
    const RunRecord rec = render_run(c, plan, j, scene, ref, result.out_dir);
    json row = json::object();
    for (std::size_t k = 0; k < run_columns().size(); ++k) row[run_columns()[k].first] = rec.row[k];
    shard["row"] = row;
    result.description = scene_name + " " + c.algorithms[j.algorithm].label + " spp=" + std::to_string(rec.spp) +
                         " trial=" + std::to_string(j.trial) + " rmse=" + fmt(rec.rmse);
  }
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
    throw ConfigError(dir.string() + ": expected the output folder of a sharded experiment, with a plan.json "
                      "(written by pathlab experiment CONFIG --job N and by pathlab slurm)");
  const json plan = load_json_file(plan_file);
  if (!plan.is_object() || !plan.contains("jobs") || !plan["jobs"].is_array())
    throw ConfigError(plan_file.string() + ": /jobs: expected the job list written by pathlab");
  MergeResult result;
  Table runs = empty_runs_table();
  json references = json::object();
  for (const json& job : plan["jobs"]) {
    const bool is_run = job.value("kind", "") == "run";
    const std::size_t n = job.value("job", std::size_t{0});
    result.runs_total += is_run ? 1 : 0;
    const fs::path file = shard_path(dir, n);
    bool ok = false;
    if (fs::exists(file, ec)) {
      const json shard = load_json_file(file);
      if (shard.is_object() && shard.value("fingerprint", "") == job.value("fingerprint", "-")) {
        if (!references.contains(job.value("scene", "")) || !is_run)
          references[job.value("scene", "")] = shard.value("reference", json());
        if (!is_run) {
          ok = true;
        } else if (shard.contains("row") && shard["row"].is_object()) {
          std::map<std::string, std::string> row;
          for (const auto& [name, doc] : run_columns())
            if (shard["row"].contains(name) && shard["row"][name].is_string()) row[name] = shard["row"][name];
          if (row.size() == run_columns().size()) {
            runs.add(row);
            ok = true;
          }
        }
      }
    }
    if (!ok) (is_run ? result.missing_runs : result.missing_references).push_back(n);
  }
  result.runs_merged = runs.rows.size();
  result.complete = result.missing_runs.empty();
  const json manifest = {{"experiment", plan.value("experiment", "")},
                         {"config_file", plan.value("config_file", "")},
                         {"config", plan.value("config", json())},
                         {"complete", result.complete},
                         {"runs", result.runs_total},
                         {"runs_merged_from_shards", result.runs_merged},
                         {"missing_jobs", result.missing_runs},
                         {"references", references},
                         {"wall_seconds", seconds_since(t0)},
                         {"provenance", provenance()}};
  write_outputs(dir, runs, result.complete, manifest);
  return result;
}

}  // namespace pathlab::experiments
