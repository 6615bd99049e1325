#include "driver.h"

#include <chrono>
#include <map>
#include <ostream>
#include <set>

#include "csv.h"
#include "fileio.h"
#include "film.h"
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
      {"label", "the algorithm entry's label (unique per experiment)"},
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
      {"rays_per_bounce", "(luminaire samples + indirect rays) per bounce"},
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

struct Point {
  std::uint32_t spp = 0;  // equal-spp
  double budget = 0.0;    // equal-time
};

// Trials of one point share their seeds across the algorithms (common random numbers): every version sees
// the same camera jitter, so differences between versions are not swamped by the pixel-coverage noise
// they all share. Seeds have the top bit clear; references set it (reference_seed), so the two never meet.
std::uint64_t trial_seed(const ExperimentConfig& c, std::size_t point, int trial) {
  return mix64(mix64(c.seed) ^ (point * 0x9e3779b97f4a7c15ULL + static_cast<std::uint64_t>(trial))) & ~(1ull << 63);
}

SceneDesc load_at_resolution(const ExperimentConfig& c, const fs::path& file) {
  SceneDesc d = load_scene_desc(file);
  if (c.width > 0) {
    d.width = c.width;
    d.height = c.height;
  } else if (c.height > 0) {
    d.width = std::max(1, static_cast<int>(std::lround(static_cast<double>(c.height) * d.width / d.height)));
    d.height = c.height;
  }
  if (const auto it = c.crop.find(file.stem().string()); it != c.crop.end()) d.crop = it->second;
  return d;
}

struct RenderOutcome {
  Film film;
  RenderStats stats;
  std::uint32_t spp;
};

// Equal spp: one render. Equal time: passes of 1, 1, 2, 4, ... spp until the budget is spent (the next
// pass is skipped when its predicted time would overrun the budget).
RenderOutcome render_point(const Scene& scene, const Integrator& integ, const ExperimentConfig& c, const Point& pt,
                           std::uint64_t seed) {
  RenderOutcome out{make_film(scene), RenderStats(), 0};
  RenderSettings st;
  st.seed = seed;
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
                                            const Point& pt, int trial, std::uint64_t seed, const RenderOutcome& o,
                                            const ErrorMetrics& m, const Reference& ref, const std::string& fingerprint) {
  const double px = static_cast<double>(o.film.pixel_count());
  const RenderStats& s = o.stats;
  const double rays_pp = static_cast<double>(s.total_rays()) / px;
  const double bounces = static_cast<double>(s.rays.bounces);
  return {{"experiment", c.name},
          {"scene", scene},
          {"algorithm", a.algorithm},
          {"label", a.label},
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
          {"mean_path_length", fmt(s.mean_path_length())},
          {"mrays_per_s", fmt(s.wall_seconds > 0 ? static_cast<double>(s.total_rays()) / s.wall_seconds * 1e-6 : 0.0)},
          {"invalid_samples", fmt(s.invalid_samples())},
          {"depth_cap_hits", fmt(s.rays.depth_cap_hits)},
          {"efficiency_time", fmt(m.mse > 0 && s.wall_seconds > 0 ? 1.0 / (m.mse * s.wall_seconds) : 0.0)},
          {"efficiency_rays", fmt(m.mse > 0 && rays_pp > 0 ? 1.0 / (m.mse * rays_pp) : 0.0)},
          {"fingerprint", fingerprint}};
}

void write_images(const fs::path& out, const std::string& scene, const std::string& label, const Point& pt, int trial,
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

DriverResult run_experiment(const ExperimentConfig& c, const DriverOptions& opt) {
  const auto t0 = std::chrono::system_clock::now();
  DriverResult result;
  result.out_dir = opt.out_dir.empty() ? fs::path("results") / c.name : opt.out_dir;
  ensure_writable_directory(result.out_dir);

  std::vector<Point> points;
  if (c.equal_time) {
    for (double b : c.time_budgets) points.push_back({0, b});
  } else {
    for (auto s : c.spp) points.push_back({s, 0.0});
  }

  Table runs;
  for (const auto& [name, doc] : run_columns()) runs.columns.push_back(name);
  std::map<std::string, std::vector<std::string>> finished;  // fingerprint -> row
  if (!opt.fresh) {
    const Table old = read_csv(result.out_dir / "runs.csv");
    if (old.columns == runs.columns)
      for (const auto& r : old.rows) finished[r.back()] = r;
  }

  // Plan every run with its fingerprint; reuse finished rows in plan order.
  struct Planned {
    std::size_t scene, algorithm, point;
    int trial;
    std::uint64_t seed;
    std::string fingerprint;
  };
  std::vector<Planned> plan;
  std::vector<std::string> scene_hashes, scene_names;
  for (std::size_t si = 0; si < c.scenes.size(); ++si) {
    scene_hashes.push_back(hash_files(scene_dependencies(c.scenes[si])));
    scene_names.push_back(c.scenes[si].stem().string());
    for (std::size_t ai = 0; ai < c.algorithms.size(); ++ai)
      for (std::size_t pi = 0; pi < points.size(); ++pi)
        for (int t = 0; t < c.trials; ++t) {
          const auto& a = c.algorithms[ai];
          const std::uint64_t seed = trial_seed(c, pi, t);
          const json fp = {{"scene", scene_hashes[si]}, {"algorithm", a.algorithm}, {"params", a.effective},
                           {"w", c.width}, {"h", c.height}, {"crop", c.crop.count(scene_names[si]) ? json(c.crop.at(scene_names[si])) : json()}, {"spp", points[pi].spp}, {"budget", points[pi].budget},
                           {"seed", seed}, {"reference", c.reference.analytic ? json(*c.reference.analytic) : json(c.reference.effective)},
                           {"ref_spp", c.reference.spp}, {"point_filter", c.point_filter}, {"ref_seed", c.reference.seed}, {"use_analytic", c.reference.use_analytic},
                           {"label", a.label}, {"experiment", c.name}, {"trial", t}, {"images", c.write_images}};
          plan.push_back({si, ai, pi, t, seed, hash_text(fp.dump())});
        }
  }
  result.runs_total = plan.size();

  std::vector<bool> done(plan.size(), false);
  for (std::size_t i = 0; i < plan.size(); ++i)
    if (finished.count(plan[i].fingerprint)) done[i] = true;
  auto rebuild_rows = [&](std::map<std::string, std::vector<std::string>>& rows) {
    runs.rows.clear();
    for (std::size_t i = 0; i < plan.size(); ++i)
      if (done[i]) runs.rows.push_back(rows[plan[i].fingerprint]);
  };
  for (bool d : done) result.runs_reused += d ? 1 : 0;

  ProgressBar bar("experiment " + c.name, ProgressBar::stderr_is_terminal());
  json reference_keys = json::object();
  for (std::size_t si = 0; si < c.scenes.size(); ++si) {
    bool any_missing = false;
    for (std::size_t i = 0; i < plan.size(); ++i) any_missing = any_missing || (plan[i].scene == si && !done[i]);
    if (!any_missing) continue;
    const Scene scene(load_at_resolution(c, c.scenes[si]));
    if (opt.log && !bar.enabled()) *opt.log << "reference for " << scene_names[si] << " ..." << std::endl;
    ProgressBar ref_bar("reference " + scene_names[si], ProgressBar::stderr_is_terminal());
    const Reference ref = obtain_reference(c, scene_hashes[si], scene, opt.cache_dir, [&](double f) { ref_bar.update(f); });
    ref_bar.finish();
    if (c.write_images) {
      const fs::path dir = result.out_dir / "images" / scene_names[si];
      fs::create_directories(dir);
      const PixelBounds b = scene.pixel_bounds();
      write_atomically(dir / "reference.exr", [&](const fs::path& t) { write_exr(t, ref.mean, b.width(), b.height()); });
    }
    reference_keys[scene_names[si]] = {{"key", ref.key}, {"from_cache", ref.from_cache}, {"noise", ref.mean_variance}};
    if (opt.log && !bar.enabled())
      *opt.log << "reference for " << scene_names[si] << ": " << ref.key << (ref.from_cache ? " (cached)" : "") << std::endl;
    for (std::size_t i = 0; i < plan.size(); ++i) {
      const Planned& p = plan[i];
      if (p.scene != si || done[i]) continue;
      if (opt.max_runs >= 0 && static_cast<std::int64_t>(result.runs_done_now) >= opt.max_runs) break;
      const AlgorithmSpec& a = c.algorithms[p.algorithm];
      const auto integ = Registry::create(a.algorithm, a.params, c.file.string(), "/algorithms/" + std::to_string(p.algorithm));
      const RenderOutcome o = render_point(scene, *integ, c, points[p.point], p.seed);
      const ErrorMetrics m = compute_metrics(o.film.mean_image(), ref.mean, ref.variance);
      Table one;
      one.columns = runs.columns;
      one.add(make_row(c, scene_names[si], a, points[p.point], p.trial, p.seed, o, m, ref, p.fingerprint));
      finished[p.fingerprint] = one.rows[0];
      done[i] = true;
      ++result.runs_done_now;
      if (c.write_images) write_images(result.out_dir, scene_names[si], a.label, points[p.point], p.trial, o.film, ref);
      rebuild_rows(finished);
      write_csv(result.out_dir / "runs.csv", runs);
      const std::size_t finished_count = result.runs_reused + result.runs_done_now;
      bar.update(static_cast<double>(finished_count) / plan.size());
      if (opt.log && !bar.enabled())
        *opt.log << "[" << finished_count << "/" << plan.size() << "] " << scene_names[si] << " " << a.label
                 << (c.equal_time ? " budget=" + fmt(points[p.point].budget) + "s" : "") << " spp=" << o.spp
                 << " trial=" << p.trial << " rmse=" << fmt(m.rmse) << " (" << fmt(o.stats.wall_seconds) << " s)"
                 << std::endl;
    }
  }
  bar.finish();
  rebuild_rows(finished);
  write_csv(result.out_dir / "runs.csv", runs);
  result.complete = std::all_of(done.begin(), done.end(), [](bool d) { return d; });
  if (result.complete) {
    write_csv(result.out_dir / "summary.csv", summarise_runs(runs));
    write_csv(result.out_dir / "costs.csv", cost_table(runs));
  }
  const auto t1 = std::chrono::system_clock::now();
  json manifest = {{"experiment", c.name},
                   {"config_file", c.file.string()},
                   {"config", c.source},
                   {"complete", result.complete},
                   {"runs", result.runs_total},
                   {"runs_rendered_now", result.runs_done_now},
                   {"runs_reused", result.runs_reused},
                   {"references", reference_keys},
                   {"wall_seconds", std::chrono::duration<double>(t1 - t0).count()},
                   {"provenance", provenance()}};
  write_text_atomically(result.out_dir / "manifest.json", manifest.dump(2) + "\n");
  return result;
}

}  // namespace pathlab::experiments
