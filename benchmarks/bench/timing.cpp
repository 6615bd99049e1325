// The timed renders of `pathlab bench`: the recorded ray mix replayed through Embree alone, each algorithm, the
// headline algorithm with each sampler, light sampling and selection, the learners' iterations and thread
// scaling, each interleaved with the headline render and kept as the best of o.repeats.
#include "timing.h"

#include <oneapi/tbb/blocked_range.h>
#include <oneapi/tbb/parallel_for.h>
#include <oneapi/tbb/task_arena.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <iostream>

#include "algorithm.h"
#include "film.h"
#include "metadata.h"
#include "render.h"
#include "rng.h"
#include "sampler.h"

namespace pathlab::bench {

namespace {

// Replays recorded rays through Embree alone (no shading), `passes` times over, with the given thread
// count; returns rays/s.
double replay(const Scene& scene, const std::vector<RecordedRay>& rays, int threads, int passes = 1) {
  std::atomic<std::uint64_t> hits{0};
  tbb::task_arena arena(threads);
  const auto t0 = std::chrono::steady_clock::now();
  for (int pass = 0; pass < passes; ++pass)
    arena.execute([&] {
      tbb::parallel_for(tbb::blocked_range<std::size_t>(0, rays.size(), 4096), [&](const auto& range) {
        enable_flush_to_zero();
        std::uint64_t local = 0;
        for (std::size_t i = range.begin(); i != range.end(); ++i) {
          const RecordedRay& r = rays[i];
          const Vec3 o(r.o[0], r.o[1], r.o[2]), d(r.d[0], r.d[1], r.d[2]);
          if (r.kind == RecordedRay::Kind::Shadow) {
            local += scene.accel().occluded(o, d, r.tmax);
          } else {
            local += scene.accel().intersect(Ray{o, d, r.tmax}, r.kind == RecordedRay::Kind::Camera).has_value();
          }
        }
        hits += local;
      });
    });
  const double t = seconds_since(t0);
  if (hits.load() == 0) std::cerr << "bench: no ray hit anything\n";
  return static_cast<double>(rays.size()) * passes / t;
}

// Every render the bench times or records: seed 1, spp samples per pixel on `threads` threads (0: all), the
// independent sampler and the box filter unless the caller says otherwise.
RenderSettings bench_settings(int spp, int threads) {
  RenderSettings st;
  st.spp = static_cast<std::uint32_t>(spp);
  st.threads = threads;
  st.seed = 1;
  return st;
}

AlgorithmRun time_algorithm(const Scene& scene, const std::string& name, const BenchOptions& o, int threads,
                            const std::string& sampler = "independent", json params = json::object()) {
  params.update(probe_params(Algorithms::info(name).traits));
  const auto integ = Algorithms::make(name, params, "bench");
  Film film = make_film(scene);
  RenderSettings st = bench_settings(o.spp, threads);
  st.sampler.name = sampler;
  const RenderStats s = render(scene, *integ, st, film);
  std::uint64_t deeper = 0;  // more than 6 vertices: a vertex at depth 6 or beyond
  for (std::size_t k = 7; k < s.path_length_histogram.size(); ++k) deeper += s.path_length_histogram[k];
  return {name,
          s.wall_seconds,
          static_cast<double>(s.total_rays()) / s.wall_seconds,
          static_cast<double>(s.samples) / s.wall_seconds,
          static_cast<double>(s.total_rays()) / s.samples,
          s.mean_path_length(),
          static_cast<double>(deeper) / static_cast<double>(s.samples)};
}

// Where a best of repetitions starts: slower than any measurement.
AlgorithmRun unmeasured(const std::string& name) { return {name, 1e300, 0, 0, 0, 0, 0}; }

// (a) The renderer's own ray mix for the headline algorithm, recorded at a few spp and replayed through
// Embree alone, interleaved with the headline render; returns the headline render's best repetition.
AlgorithmRun measure_raw(const Scene& scene, const BenchOptions& o, BenchResults& res) {
  std::vector<RecordedRay> rays;
  res.recorded_spp = std::min(o.spp, 8);
  // Replayed as often as it takes to trace as many rays as the render does, so that both are timed over
  // windows of about the same length and meet the same share of a shared machine's interruptions (a
  // 0.1 s replay against a 1.3 s render would let the best short window stand for raw Embree).
  res.passes = std::max(1, (o.spp + res.recorded_spp / 2) / res.recorded_spp);
  {
    const auto integ = Algorithms::make(o.algorithm, json::object(), "bench");
    Film film = make_film(scene);
    RenderSettings st = bench_settings(res.recorded_spp, 0);
    st.record_rays = &rays;
    render(scene, *integ, st, film);
  }
  res.recorded_rays = rays.size();
  replay(scene, rays, o.threads);  // warm-up
  // The headline ratio: replay and the headline render interleaved, o.repeats times each, the best of each
  // kept (the minimum time is the measurement least disturbed by other work on a shared machine).
  const AlgorithmRun none = unmeasured(o.algorithm);
  AlgorithmRun headline_best = none;
  for (int r = 0; r < o.repeats; ++r) {
    res.raw_one_pass = std::max(res.raw_one_pass, replay(scene, rays, o.threads));
    res.raw = std::max(res.raw, replay(scene, rays, o.threads, res.passes));
    const AlgorithmRun v = time_algorithm(scene, o.algorithm, o, o.threads);
    if (v.seconds < headline_best.seconds) headline_best = v;
  }
  // The same rays by kind, for orientation (camera rays are coherent, shadow rays any-hit).
  for (int k = 0; k < 3; ++k) {
    std::vector<RecordedRay> subset;
    for (const auto& r : rays)
      if (static_cast<int>(r.kind) == k) subset.push_back(r);
    res.count_by_kind[k] = subset.size();
    if (!subset.empty()) res.raw_by_kind[k] = replay(scene, subset, o.threads, res.passes);
  }
  return headline_best;
}

// (b) Each algorithm at the full settings, the headline algorithm's being its best repetition of (a).
void measure_algorithms(const Scene& scene, const BenchOptions& o, const AlgorithmRun& headline_best,
                        BenchResults& res) {
  for (const auto& [name, info] : Algorithms::entries())
    res.runs.push_back(name == o.algorithm ? headline_best : time_algorithm(scene, name, o, o.threads));
}

void measure_samplers(const Scene& scene, const BenchOptions& o, BenchResults& res) {
  const AlgorithmRun none = unmeasured(o.algorithm);
  // The headline algorithm with each sampler, interleaved the same way, so their ratios come from one stretch of time.
  for (const auto& sampler : Samplers::names()) res.samplers.push_back({sampler, none});
  for (int r = 0; r < o.repeats; ++r) {
    double independent = 0.0;
    for (auto& [sampler, best] : res.samplers) {
      const AlgorithmRun v = time_algorithm(scene, o.algorithm, o, o.threads, sampler);
      if (v.seconds < best.seconds) best = v;
      if (sampler == "independent")
        independent = v.samples_per_s;
      else if (independent > 0.0)
        res.sampler_ratios[sampler].push_back(v.samples_per_s / independent);
    }
  }
  for (auto& [sampler, q] : res.sampler_ratios) std::sort(q.begin(), q.end());
}

void measure_light_sampling(const Scene& scene, const BenchOptions& o, BenchResults& res) {
  const AlgorithmRun none = unmeasured(o.algorithm);
  // The headline algorithm with area and with solid-angle light sampling (when it samples lights),
  // interleaved the same way.
  res.area = res.solid_angle = none;
  for (int r = 0; r < o.repeats && Algorithms::info(o.algorithm).traits.samples_lights; ++r) {
    const AlgorithmRun a = time_algorithm(scene, o.algorithm, o, o.threads);
    const AlgorithmRun s = time_algorithm(scene, o.algorithm, o, o.threads, "independent",
                                          json{{"light_sampling", to_string(LightSampling::SolidAngle)}});
    if (a.seconds < res.area.seconds) res.area = a;
    if (s.seconds < res.solid_angle.seconds) res.solid_angle = s;
    if (a.samples_per_s > 0.0) res.solid_angle_ratios.push_back(s.samples_per_s / a.samples_per_s);
  }
  std::sort(res.solid_angle_ratios.begin(), res.solid_angle_ratios.end());
}

// One luminaire sample's cost by each light selection: sample_light (the choice, then the light's point) from
// the first hits of a 32 x 32 grid of camera rays, each with its normal toward the camera, 2^18 samples per
// timing; then the headline render with each selection. Interleaved, the best of o.repeats of each.
void measure_light_selection(const Scene& scene, const BenchOptions& o, BenchResults& res) {
  res.selections.clear();
  if (!Algorithms::info(o.algorithm).traits.samples_lights || !scene.has_lights()) return;
  std::vector<std::pair<Vec3, Vec3>> points;
  const int w = scene.desc().width, h = scene.desc().height;
  for (int y = 0; y < 32; ++y)
    for (int x = 0; x < 32; ++x) {
      const Ray ray = scene.camera().generate_ray((x + 0.5f) / 32.0f * w, (y + 0.5f) / 32.0f * h, w, h);
      if (const auto hit = scene.intersect(ray)) points.emplace_back(hit->p, face_toward(hit->ng, -ray.d));
    }
  if (points.empty()) return;
  const std::vector<LightSelection> kinds = {LightSelection::Uniform, LightSelection::Power, LightSelection::Bvh};
  for (const LightSelection k : kinds)
    res.selections.push_back({to_string(k), std::numeric_limits<double>::infinity(), unmeasured(o.algorithm)});
  constexpr std::size_t kSamples = std::size_t{1} << 18;
  for (int r = 0; r < o.repeats; ++r)
    for (std::size_t i = 0; i < kinds.size(); ++i) {
      Rng rng(7, 0, 0);
      double sink = 0.0;
      const auto start = std::chrono::steady_clock::now();
      for (std::size_t s = 0; s < kSamples; ++s) {
        const auto& [p, n] = points[s % points.size()];
        if (const auto ls = scene.sample_light(p, rng.next_2d(), {LightSampling::Area, kinds[i]}, n)) sink += ls->pdf;
      }
      const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      if (!(sink >= 0.0)) throw std::runtime_error("bench: a light sample's density is not a number");
      auto& best = res.selections[i];
      best.ns_per_light_sample = std::min(best.ns_per_light_sample, seconds / kSamples * 1e9);
      const AlgorithmRun v = time_algorithm(scene, o.algorithm, o, o.threads, "independent",
                                            json{{"light_selection", to_string(kinds[i])}});
      if (v.seconds < best.run.seconds) best.run = v;
    }
}

// A learning algorithm's iterations against the headline algorithm's run just before, in each repetition.
void measure_learner(const Scene& scene, const BenchOptions& o, const std::string& name, const json& params,
                     BenchResults::LearnerCost& cost) {
  if (!Algorithms::entries().count(name)) return;
  const auto learner = Algorithms::make(name, params, "bench");
  const double pixels = static_cast<double>(scene.pixel_bounds().width()) * scene.pixel_bounds().height();
  for (int r = 0; r < o.repeats; ++r) {
    const AlgorithmRun v = time_algorithm(scene, o.algorithm, o, o.threads);
    Film film = make_film(scene);
    const RenderStats s = render(scene, *learner, bench_settings(o.spp, o.threads), film);
    double spp = 0.0, seconds = 0.0, prepare = 0.0;
    for (std::size_t k = 0; k + 1 < s.iterations.size(); ++k) {
      spp += s.iterations[k].spp;
      seconds += s.iterations[k].wall_seconds;
      prepare += s.iterations[k].prepare_seconds;
    }
    const auto& last = s.iterations.back();
    const double last_rate = last.spp * pixels / (last.wall_seconds - last.prepare_seconds);
    const double training_rate = seconds > 0.0 ? spp * pixels / seconds : 0.0;
    cost.last = std::max(cost.last, last_rate);
    cost.training = std::max(cost.training, training_rate);
    cost.prepare_share = seconds > 0.0 ? prepare / seconds : 0.0;
    cost.last_ratios.push_back(last_rate / v.samples_per_s);
    cost.training_ratios.push_back(training_rate / v.samples_per_s);
    const double samples = static_cast<double>(s.samples), rays = static_cast<double>(s.total_rays());
    cost.rays_per_sample = samples > 0.0 ? rays / samples : 0.0;  // over all iterations
  }
  std::sort(cost.last_ratios.begin(), cost.last_ratios.end());
  std::sort(cost.training_ratios.begin(), cost.training_ratios.end());
}

void measure_thread_scaling(const Scene& scene, const BenchOptions& o, BenchResults& res) {
  const AlgorithmRun none = unmeasured(o.algorithm);
  // Thread scaling, interleaved the same way.
  res.one = res.two = none;
  for (int r = 0; r < o.repeats; ++r) {
    const AlgorithmRun a = time_algorithm(scene, o.algorithm, o, 1),
                       b = time_algorithm(scene, o.algorithm, o, o.threads);
    if (a.seconds < res.one.seconds) res.one = a;
    if (b.seconds < res.two.seconds) res.two = b;
  }
}

}  // namespace

BenchResults measure(const BenchOptions& o, SceneDesc d) {
  BenchResults res;
  // First, while this process is small: Linux carries a process's peak resident size across exec, so a
  // child forked later would report this process's recorded rays and films as its own.
  res.memory = child_peak_memory(o);
  res.image_module = image_module_cost();
  d.width = d.height = o.width;
  const Scene scene(std::move(d));

  const AlgorithmRun headline_best = measure_raw(scene, o, res);
  measure_algorithms(scene, o, headline_best, res);
  measure_samplers(scene, o, res);
  measure_light_sampling(scene, o, res);
  measure_light_selection(scene, o, res);
  measure_learner(scene, o, "guided", json::object(), res.guided);
  measure_learner(scene, o, "v1.1", json{{"rr", "ears"}}, res.ears);
  measure_thread_scaling(scene, o, res);
  return res;
}

}  // namespace pathlab::bench
