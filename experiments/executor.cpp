#include "executor.h"

#include <algorithm>
#include <cmath>
#include <iostream>

#include "algorithm.h"
#include "columns.h"
#include "csv.h"
#include "fileio.h"
#include "film.h"
#include "image_io/image_io.h"
#include "metrics.h"
#include "progress.h"
#include "render.h"

namespace pathlab::experiments {

namespace fs = std::filesystem;

namespace {

struct RenderOutcome {
  Film film;
  RenderStats stats;
  std::uint32_t spp;
  bool reached = false;  // time to error: the run reached its target
};

// Time to error: passes of an eighth of the samples so far (1 at first, so the spp at which the target is first
// met is overshot by at most an eighth), each followed by the image's relMSE against the reference, until it is
// at most the target or max_seconds of rendering have passed.
void render_to_error(const Scene& scene, const Algorithm& integ, RenderSettings st, const ExperimentConfig& c,
                     const SweepPoint& pt, const Reference& ref, RenderOutcome& out) {
  constexpr std::uint32_t kMaxSpp = 1u << 24;
  while (out.spp < kMaxSpp) {
    const std::uint32_t pass = std::min(std::max<std::uint32_t>(1, out.spp / 8), kMaxSpp - out.spp);
    st.first_sample = out.spp;
    st.spp = pass;
    out.stats.merge(render(scene, integ, st, out.film));
    out.spp += pass;
    if (compute_metrics(out.film.mean_image(), ref.mean, ref.variance).relmse <= pt.target) {
      out.reached = true;
      return;
    }
    if (out.stats.wall_seconds >= c.max_seconds) return;
  }
}

// Equal spp: one render. Equal time: passes scheduled by next_equal_time_pass (render.h); a learning
// algorithm schedules its own iterations within the budget in one render. Time to error: render_to_error.
RenderOutcome render_point(const Scene& scene, const Algorithm& integ, const AlgorithmSpec& spec,
                           const ExperimentConfig& c, const SweepPoint& pt, std::uint64_t seed,
                           const std::atomic<bool>* cancel, const Reference& ref) {
  RenderOutcome out{make_film(scene), RenderStats(), 0};
  RenderSettings st = render_settings(c, seed, cancel);
  st.sampler = spec.sampler;
  if (c.time_to_error) {
    render_to_error(scene, integ, st, c, pt, ref, out);
    return out;
  }
  if (!c.equal_time) {
    st.spp = pt.spp;  // with adaptive sampling, each pixel's maximum
    st.adaptive = spec.adaptive;
    out.stats = render(scene, integ, st, out.film);
    out.spp = pt.spp;
    return out;
  }
  if (integ.traits().learns) {
    st.time_budget = pt.budget;
    out.stats = render(scene, integ, st, out.film);
    for (const auto& it : out.stats.iterations) out.spp += it.spp;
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

// A run's image and squared error, and with adaptive sampling its spp map (each pixel's valid samples, the
// same value in the three channels, as `pathlab render` writes FILE.spp.exr).
void write_images(const fs::path& out, const std::string& scene, const std::string& label, const SweepPoint& pt,
                  int trial, const Film& film, const Reference& ref, bool adaptive) {
  const fs::path dir = out / "images" / scene;
  fs::create_directories(dir);
  const std::string point = pt.target > 0.0 ? "-relmse" + fmt(pt.target)
                            : pt.spp        ? "-spp" + std::to_string(pt.spp)
                                            : "-t" + fmt(pt.budget) + "s";
  const std::string stem = label + point + "-trial" + std::to_string(trial);
  const auto img = film.mean_image();
  std::vector<float> err(img.size());
  for (std::size_t i = 0; i < img.size(); ++i) err[i] = (img[i] - ref.mean[i]) * (img[i] - ref.mean[i]);
  write_atomically(dir / (stem + ".exr"), [&](const fs::path& t) { write_exr(t, img, film.width(), film.height()); });
  write_atomically(dir / (stem + "-sqerr.exr"),
                   [&](const fs::path& t) { write_exr(t, err, film.width(), film.height()); });
  if (!adaptive) return;
  write_atomically(dir / (stem + "-spp.exr"),
                   [&](const fs::path& t) { write_exr(t, film.count_image(), film.width(), film.height()); });
}

json reference_record(const Reference& ref) {
  json record = {{"key", ref.key}, {"from_cache", ref.from_cache}, {"noise", ref.mean_variance}};
  if (!ref.provenance.is_null()) record["provenance"] = ref.provenance;
  return record;
}

void write_reference_image(const ExperimentConfig& c, const fs::path& out, const std::string& scene_name,
                           const Scene& scene, const Reference& ref) {
  if (!c.write_images) return;
  const fs::path dir = out / "images" / scene_name;
  fs::create_directories(dir);
  const PixelBounds b = scene.pixel_bounds();
  write_atomically(dir / "reference.exr", [&](const fs::path& t) { write_exr(t, ref.mean, b.width(), b.height()); });
}

}  // namespace

fs::path output_dir(const ExperimentConfig& c, const DriverOptions& opt) {
  return opt.out_dir.empty() ? fs::path("results") / c.name : opt.out_dir;
}

JobExecutor::JobExecutor(const ExperimentConfig& c, const ExperimentPlan& p, const DriverOptions& opt)
    : m_c(c),
      m_p(p),
      m_opt(opt),
      m_out(output_dir(c, opt)),
      m_scenes(p.scenes.size()),
      m_refs(p.scenes.size()),
      m_shape_regions(p.scenes.size()) {}

json JobExecutor::execute(std::size_t n, bool may_render_reference, std::string* line) {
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
  return run_shard(j, ref, std::move(shard), line);
}

json JobExecutor::run_shard(const Job& j, const Reference& ref, json shard, std::string* line) {
  const std::string& scene_name = m_p.scene_names[j.scene];
  const AlgorithmSpec& a = m_c.algorithms[j.algorithm];
  const SweepPoint pt = m_p.point_of(j);
  const auto integ =
      Algorithms::make(a.algorithm, a.params, m_c.file.string(), "/algorithms/" + std::to_string(j.algorithm));
  const RenderOutcome o = render_point(scene(j.scene), *integ, a, m_c, pt, j.seed, m_opt.cancel, ref);
  const std::vector<float> image = o.film.mean_image();
  const ErrorMetrics m = compute_metrics(image, ref.mean, ref.variance);
  const auto region = m_c.regions.find(scene_name);
  const std::string region_name = region == m_c.regions.end() ? "" : region->second.name;
  const ErrorMetrics rm = region == m_c.regions.end()
                              ? ErrorMetrics{}
                              : window_metrics(image, ref, o.film.width(), o.film.height(), region->second.window);
  const RunContext ctx{m_c,   scene_name, a,           pt, j.trial, j.seed,        o.film,   o.stats,
                       o.spp, m,          region_name, rm, ref,     j.fingerprint, o.reached};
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
  if (m_c.write_images) write_images(m_out, scene_name, a.label, pt, j.trial, o.film, ref, a.adaptive.enabled());
  if (line)
    *line = scene_name + " " + a.label + (m_c.equal_time ? " budget=" + fmt(pt.budget) + "s" : "") +
            (m_c.time_to_error ? " target=" + fmt(pt.target) + (o.reached ? "" : " (not reached)") : "") +
            " spp=" + std::to_string(o.spp) + " trial=" + std::to_string(j.trial) + " rmse=" + fmt(m.rmse) + " (" +
            fmt(o.stats.wall_seconds) + " s)";
  return shard;
}

const Scene& JobExecutor::scene(std::size_t si) {
  if (!m_scenes[si]) m_scenes[si].emplace(SceneDesc(m_p.scenes[si]));
  return *m_scenes[si];
}
const ShapeRegions& JobExecutor::shape_regions_of(std::size_t si) {
  if (!m_shape_regions[si]) m_shape_regions[si] = shape_regions(scene(si));
  return *m_shape_regions[si];
}
const Reference& JobExecutor::reference(std::size_t si, bool may_render) {
  if (m_refs[si] && !m_refs[si]->mean.empty()) return *m_refs[si];
  const std::string& name = m_p.scene_names[si];
  const bool show = may_render && m_opt.progress_bars && ProgressBar::stderr_is_terminal();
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
      warn_below(bar), m_opt.cancel);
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
        warn_below(bar2), m_opt.cancel);
    bar2.finish();
    json record = reference_agreement(*m_refs[si], r2);
    record["key"] = r2.key;
    record["seed"] = *m_c.reference.second_seed;
    record["from_cache"] = r2.from_cache;
    record["noise"] = r2.mean_variance;
    if (!r2.provenance.is_null()) record["provenance"] = r2.provenance;
    m_second[si] = record;
  }
  return *m_refs[si];
}

}  // namespace pathlab::experiments
