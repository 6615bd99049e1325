#include "bench.h"

#include <fcntl.h>
#include <oneapi/tbb/blocked_range.h>
#include <oneapi/tbb/parallel_for.h>
#include <oneapi/tbb/task_arena.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstring>
#include <fstream>
#include <iostream>
#include <map>
#include <set>
#include <sstream>

#include "config.h"
#include "fileio.h"
#include "film.h"
#include "image_io/image_io.h"
#include "metadata.h"
#include "render.h"
#include "rng.h"
#include "scene_loader.h"

namespace pathlab::experiments {

namespace fs = std::filesystem;

namespace {

// The many-lights issue's target: a luminaire sample through the light BVH costs at most this many times one
// chosen by power.
constexpr double kBvhCostTarget = 2.5;

double median_of_sorted(const std::vector<double>& q) {
  return q.size() % 2 ? q[q.size() / 2] : 0.5 * (q[q.size() / 2 - 1] + q[q.size() / 2]);
}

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

// Peak resident memory of a child `pathlab render` at the given width, in MiB: while rendering (scene,
// BVH, film, threads; read by the child before it loads the image module) and for the whole process
// (wait4), which includes writing the EXR and PNG through OpenImageIO.
struct PeakMemory {
  double rendering_mib, process_mib;
};
PeakMemory child_peak_memory(const BenchOptions& o) {
  const std::string exe = fs::read_symlink("/proc/self/exe").string();
  const fs::path tmp = fs::temp_directory_path() / ("pathlab_bench_mem_" + std::to_string(::getpid()) + ".exr");
  const pid_t pid = ::fork();
  if (pid == 0) {
    const std::string w = std::to_string(o.memory_width), t = std::to_string(o.threads);
    const int null_fd = ::open("/dev/null", O_WRONLY);
    ::dup2(null_fd, 1);
    ::execl(exe.c_str(), exe.c_str(), "render", "--scene", o.scene.c_str(), "--algorithm", o.algorithm.c_str(), "--spp",
            "4", "--width", w.c_str(), "--threads", t.c_str(), "--out", tmp.c_str(), static_cast<char*>(nullptr));
    ::_exit(127);
  }
  int status = 0;
  rusage usage{};
  ::wait4(pid, &status, 0, &usage);
  fs::path meta = tmp;
  meta.replace_extension(".json");
  double rendering = 0.0;
  if (WIFEXITED(status) && WEXITSTATUS(status) == 0)
    rendering = load_json_file(meta)["memory"]["peak_resident_mib_rendering"].get<double>();
  std::error_code ec;
  for (const char* ext : {".exr", ".png", ".json"}) fs::remove(fs::path(tmp).replace_extension(ext), ec);
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0)
    throw std::runtime_error("bench: the memory-measuring render failed");
  return {rendering, static_cast<double>(usage.ru_maxrss) / 1024.0};  // ru_maxrss is in KiB on Linux
}

// What loading the image module alone costs: a forked child (no exec, no render) reads its resident
// size and the shared objects it maps, loads OpenImageIO through the module, and reports its peak
// resident size's growth and how many shared objects came with it. This is the floor under the
// whole-process figure of any run that reads or writes an image.
struct ImageModuleCost {
  double added_mib;
  long added_shared_objects;
};

// VmRSS or VmHWM of this process from /proc/self/status, KiB.
long status_kib(const char* key) {
  std::ifstream in("/proc/self/status");
  for (std::string line; std::getline(in, line);)
    if (line.rfind(key, 0) == 0) return std::atol(line.c_str() + std::strlen(key));
  return -1;
}

// Distinct mapped files whose name contains ".so" (shared objects), from /proc/self/maps.
long mapped_shared_objects() {
  std::ifstream in("/proc/self/maps");
  std::set<std::string> names;
  for (std::string line; std::getline(in, line);) {
    const auto slash = line.find('/');
    if (slash != std::string::npos && line.find(".so", slash) != std::string::npos) names.insert(line.substr(slash));
  }
  return static_cast<long>(names.size());
}

ImageModuleCost image_module_cost() {
  int fds[2];
  if (::pipe(fds) != 0) throw std::runtime_error("bench: cannot create a pipe");
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::close(fds[0]);
    const long rss0 = status_kib("VmRSS:"), so0 = mapped_shared_objects();
    int rc = 0;
    try {
      load_image_module();
    } catch (const std::exception&) {
      rc = 1;
    }
    const long hwm = status_kib("VmHWM:"), so1 = mapped_shared_objects();
    const long out[3] = {rss0, hwm, so1 - so0};
    if (::write(fds[1], out, sizeof out) != static_cast<ssize_t>(sizeof out)) rc = 1;
    ::_exit(rc);
  }
  ::close(fds[1]);
  long in[3] = {0, 0, 0};
  const ssize_t got = ::read(fds[0], in, sizeof in);
  ::close(fds[0]);
  int status = 0;
  ::waitpid(pid, &status, 0);
  if (got != static_cast<ssize_t>(sizeof in) || !WIFEXITED(status) || WEXITSTATUS(status) != 0 || in[0] < 0 ||
      in[1] < 0)
    throw std::runtime_error("bench: the image module could not be loaded for its memory measurement");
  return {static_cast<double>(in[1] - in[0]) / 1024.0, in[2]};
}

struct AlgorithmRun {
  std::string name;
  double seconds, rays_per_s, samples_per_s, rays_per_sample;
  double mean_vertices,
      share_deeper_than_5;  // path length in vertices; share of paths past depth 5 (the camera hit is depth 0)
};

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

// Everything one bench run measures.
struct BenchResults {
  PeakMemory memory;
  ImageModuleCost image_module;
  std::size_t recorded_rays = 0;
  int recorded_spp = 0, passes = 0;
  double raw = 0.0, raw_one_pass = 0.0;  // raw Embree rays/s on the headline algorithm's recorded mix
  double raw_by_kind[3] = {0, 0, 0};
  std::size_t count_by_kind[3] = {0, 0, 0};
  std::vector<AlgorithmRun> runs;  // one per algorithm, the headline's the best of the interleaved repetitions
  AlgorithmRun one, two;           // the headline algorithm on one thread and on o.threads, the best of each
  std::vector<std::pair<std::string, AlgorithmRun>>
      samplers;  // the headline algorithm with each sampler, the best of each
  // Per sampler, its samples/s over the independent sampler's in each repetition (the two timed back to
  // back), sorted.
  std::map<std::string, std::vector<double>> sampler_ratios;
  AlgorithmRun area, solid_angle;          // the headline algorithm with each light sampling strategy, the best of each
  std::vector<double> solid_angle_ratios;  // per repetition, solid angle's samples/s over area's just before, sorted
  // The headline algorithm with each light selection (uniform, power, bvh): one luminaire sample's cost
  // (the light's choice and its point, from the scene's first hits) and the whole render's samples/s, the
  // best of each.
  struct SelectionCost {
    std::string name;
    double ns_per_light_sample = std::numeric_limits<double>::infinity();
    AlgorithmRun run;
  };
  std::vector<SelectionCost> selections;
  // guided's iterations against the headline algorithm, timed back to back in each repetition: the samples/s
  // of its last iteration (the image's; no recording) and of its training iterations (preparations
  // included), the best of each, and per repetition their ratios to the headline run just before, sorted.
  // The same for v1.1 with EARS (rr = "ears"), with its rays per sample and its preparations' share of
  // its training time (the cache's rebuilds).
  struct LearnerCost {
    double last = 0.0, training = 0.0, rays_per_sample = 0.0, prepare_share = 0.0;
    std::vector<double> last_ratios, training_ratios;
  } guided, ears;
  double independent_samples_per_s() const {
    for (const auto& [name, r] : samplers)
      if (name == "independent") return r.samples_per_s;
    throw std::logic_error("bench: the independent sampler is not registered");
  }
  const AlgorithmRun& headline(const std::string& algorithm) const {
    for (const auto& r : runs)
      if (r.name == algorithm) return r;
    throw std::logic_error("bench: " + algorithm + " is not registered");
  }
};
constexpr const char* kRayKindNames[] = {"camera", "indirect", "shadow"};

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

std::string bench_csv(const BenchOptions& o, const BenchResults& res) {
  std::ostringstream csv;
  csv << "metric,algorithm,threads,value\n";
  csv << "raw_embree_mrays_per_s," << o.algorithm << "-mix," << o.threads << "," << res.raw * 1e-6 << "\n";
  csv << "raw_embree_mrays_per_s_one_pass," << o.algorithm << "-mix," << o.threads << "," << res.raw_one_pass * 1e-6
      << "\n";
  for (int k = 0; k < 3; ++k)
    csv << "raw_embree_mrays_per_s_" << kRayKindNames[k] << "," << o.algorithm << "-mix," << o.threads << ","
        << res.raw_by_kind[k] * 1e-6 << "\n";
  for (const auto& r : res.runs) {
    csv << "mrays_per_s," << r.name << "," << o.threads << "," << r.rays_per_s * 1e-6 << "\n";
    csv << "msamples_per_s," << r.name << "," << o.threads << "," << r.samples_per_s * 1e-6 << "\n";
    csv << "rays_per_sample," << r.name << "," << o.threads << "," << r.rays_per_sample << "\n";
    csv << "mean_path_vertices," << r.name << "," << o.threads << "," << r.mean_vertices << "\n";
    csv << "share_of_paths_deeper_than_5," << r.name << "," << o.threads << "," << r.share_deeper_than_5 << "\n";
  }
  const double independent = res.independent_samples_per_s();
  for (const auto& [sampler, r] : res.samplers) {
    csv << "msamples_per_s_sampler_" << sampler << "," << o.algorithm << "," << o.threads << ","
        << r.samples_per_s * 1e-6 << "\n";
    if (res.sampler_ratios.count(sampler))
      csv << "samples_per_s_over_independent_median_" << sampler << "," << o.algorithm << "," << o.threads << ","
          << median_of_sorted(res.sampler_ratios.at(sampler)) << "\n";
    csv << "samples_per_s_over_independent_" << sampler << "," << o.algorithm << "," << o.threads << ","
        << r.samples_per_s / independent << "\n";
  }
  if (Algorithms::info(o.algorithm).traits.samples_lights) {
    csv << "msamples_per_s_light_sampling_area," << o.algorithm << "," << o.threads << ","
        << res.area.samples_per_s * 1e-6 << "\n";
    csv << "msamples_per_s_light_sampling_solid_angle," << o.algorithm << "," << o.threads << ","
        << res.solid_angle.samples_per_s * 1e-6 << "\n";
    csv << "solid_angle_over_area_samples_per_s," << o.algorithm << "," << o.threads << ","
        << res.solid_angle.samples_per_s / res.area.samples_per_s << "\n";
    csv << "solid_angle_over_area_samples_per_s_median," << o.algorithm << "," << o.threads << ","
        << median_of_sorted(res.solid_angle_ratios) << "\n";
  }
  for (const auto& s : res.selections) {
    csv << "ns_per_light_sample_selection_" << s.name << "," << o.algorithm << ",1," << s.ns_per_light_sample << "\n";
    csv << "msamples_per_s_light_selection_" << s.name << "," << o.algorithm << "," << o.threads << ","
        << s.run.samples_per_s * 1e-6 << "\n";
  }
  if (!res.guided.last_ratios.empty()) {
    csv << "msamples_per_s_guided_last_iteration,guided," << o.threads << "," << res.guided.last * 1e-6 << "\n";
    csv << "msamples_per_s_guided_training,guided," << o.threads << "," << res.guided.training * 1e-6 << "\n";
    csv << "guided_last_iteration_over_" << o.algorithm << "_samples_per_s_median,guided," << o.threads << ","
        << median_of_sorted(res.guided.last_ratios) << "\n";
    csv << "guided_training_over_" << o.algorithm << "_samples_per_s_median,guided," << o.threads << ","
        << median_of_sorted(res.guided.training_ratios) << "\n";
  }
  if (!res.ears.last_ratios.empty()) {
    csv << "msamples_per_s_ears_last_iteration,v1.1 rr=ears," << o.threads << "," << res.ears.last * 1e-6 << "\n";
    csv << "msamples_per_s_ears_training,v1.1 rr=ears," << o.threads << "," << res.ears.training * 1e-6 << "\n";
    csv << "ears_last_iteration_over_" << o.algorithm << "_samples_per_s_median,v1.1 rr=ears," << o.threads << ","
        << median_of_sorted(res.ears.last_ratios) << "\n";
    csv << "ears_training_over_" << o.algorithm << "_samples_per_s_median,v1.1 rr=ears," << o.threads << ","
        << median_of_sorted(res.ears.training_ratios) << "\n";
    csv << "ears_rays_per_sample,v1.1 rr=ears," << o.threads << "," << res.ears.rays_per_sample << "\n";
    csv << "ears_training_prepare_share,v1.1 rr=ears," << o.threads << "," << res.ears.prepare_share << "\n";
  }
  csv << "renderer_over_raw_embree," << o.algorithm << "," << o.threads << ","
      << res.headline(o.algorithm).rays_per_s / res.raw << "\n";
  csv << "thread_scaling," << o.algorithm << "," << o.threads << "," << res.one.seconds / res.two.seconds << "\n";
  csv << "peak_memory_mib_rendering_" << o.memory_width << "," << o.algorithm << "," << o.threads << ","
      << res.memory.rendering_mib << "\n";
  csv << "peak_memory_mib_process_" << o.memory_width << "," << o.algorithm << "," << o.threads << ","
      << res.memory.process_mib << "\n";
  csv << "image_module_load_mib,none,1," << res.image_module.added_mib << "\n";
  csv << "image_module_shared_objects,none,1," << res.image_module.added_shared_objects << "\n";
  return csv.str();
}

// The light selection table of bench.md (nothing when the headline algorithm samples no luminaire).
std::string light_selection_md(const BenchOptions& o, const BenchResults& res) {
  if (res.selections.empty()) return "";
  std::ostringstream md;
  md << "\n"
     << o.algorithm << " with each light selection (best of " << o.repeats
     << " interleaved repetitions): one luminaire sample (the choice of a light, then its point, by area) from the "
        "first hits of a 32 x 32 grid of camera rays, 1 thread, and the whole render:\n\n"
     << "| light_selection | ns per light sample | Msamples/s | samples/s over power's | ns per light sample over "
        "power's |\n|---|---|---|---|---|\n";
  double power = 0.0, power_ns = 0.0, bvh_ns = 0.0;
  for (const auto& s : res.selections) {
    if (s.name == "power") power = s.run.samples_per_s, power_ns = s.ns_per_light_sample;
    if (s.name == "bvh") bvh_ns = s.ns_per_light_sample;
  }
  for (const auto& s : res.selections)
    md << "| " << s.name << " | " << s.ns_per_light_sample << " | " << s.run.samples_per_s * 1e-6 << " | "
       << s.run.samples_per_s / power << " | " << s.ns_per_light_sample / power_ns << " |\n";
  md << "\nTarget (the many-lights issue): a luminaire sample through bvh costs at most " << kBvhCostTarget
     << " times one by power: " << bvh_ns / power_ns << ", "
     << (bvh_ns <= kBvhCostTarget * power_ns ? "met" : "not met") << ".\n";
  return md.str();
}

// The heading and the table of every algorithm's rays and samples per second.
std::string algorithms_md(const BenchOptions& o, const BenchResults& res) {
  std::ostringstream md;
  const json machine = machine_description();
  md << "# pathlab bench\n\nScene `" << o.scene << "`, " << o.width << " x " << o.width << ", " << o.spp << " spp, "
     << o.threads << " threads; machine " << machine["cpu"].get<std::string>() << " (" << machine["hardware_threads"]
     << " hardware threads), revision " << provenance()["git_revision"].get<std::string>()
     << ". All figures from one run;"
     << " the replay, " << o.algorithm << " and thread-scaling figures are the best of " << o.repeats
     << " interleaved repetitions.\n\n"
     << "v0 stops at `max_depth` 5; the other algorithms end paths by roulette alone (safety cap 10000), so their paths"
     << " are at least as long as under a cap at depth 5: the last column is the share such a cap would cut.\n\n"
     << "| algorithm | Mrays/s | Msamples/s | rays/sample | vertices/path | paths deeper than 5 "
        "|\n|---|---|---|---|---|---|\n";
  for (const auto& r : res.runs)
    md << "| " << r.name << " | " << r.rays_per_s * 1e-6 << " | " << r.samples_per_s * 1e-6 << " | "
       << r.rays_per_sample << " | " << r.mean_vertices << " | " << 100.0 * r.share_deeper_than_5 << "% |\n";
  return md.str();
}

// The headline algorithm with each sampler, and with each light sampling strategy.
std::string samplers_md(const BenchOptions& o, const BenchResults& res) {
  std::ostringstream md;
  md << "\n"
     << o.algorithm << " with each sampler (best of " << o.repeats << " interleaved repetitions; and the ratio to the"
     << " independent sampler timed just before it in each repetition, median and range):\n\n"
     << "| sampler | Msamples/s | samples/s over independent's (best over best) | per repetition: median [min, max] |\n"
     << "|---|---|---|---|\n";
  for (const auto& [sampler, r] : res.samplers) {
    md << "| " << sampler << " | " << r.samples_per_s * 1e-6 << " | "
       << r.samples_per_s / res.independent_samples_per_s() << " | ";
    if (!res.sampler_ratios.count(sampler)) {
      md << "- |\n";
      continue;
    }
    const std::vector<double>& q = res.sampler_ratios.at(sampler);
    md << median_of_sorted(q) << " [" << q.front() << ", " << q.back() << "] |\n";
  }
  if (Algorithms::info(o.algorithm).traits.samples_lights)
    md << "\n"
       << o.algorithm << " with each light sampling strategy (best of " << o.repeats
       << " interleaved repetitions): area " << res.area.samples_per_s * 1e-6 << " million samples/s, solid angle "
       << res.solid_angle.samples_per_s * 1e-6 << " million (" << res.solid_angle.samples_per_s / res.area.samples_per_s
       << " of area's; per repetition, solid angle over the area run just before it: median "
       << median_of_sorted(res.solid_angle_ratios) << " [" << res.solid_angle_ratios.front() << ", "
       << res.solid_angle_ratios.back() << "]).\n";
  return md.str();
}

// Raw Embree on the recorded ray mix, the renderer's share of it, thread scaling and memory.
std::string measures_md(const BenchOptions& o, const BenchResults& res) {
  const PeakMemory& memory = res.memory;
  const ImageModuleCost& image_module = res.image_module;
  std::ostringstream md;
  md << "\n| measure | value |\n|---|---|\n"
     << "| raw Embree, " << o.algorithm << "'s recorded ray mix (" << res.recorded_rays << " rays at "
     << res.recorded_spp << " spp) replayed " << res.passes << " times, as many rays as the " << o.spp
     << "-spp render, Mrays/s | " << res.raw * 1e-6 << " |\n"
     << "| the same, one pass, Mrays/s | " << res.raw_one_pass * 1e-6 << " |\n";
  for (int k = 0; k < 3; ++k)
    md << "| raw Embree, its " << kRayKindNames[k] << " rays alone (" << res.count_by_kind[k] << "), Mrays/s | "
       << res.raw_by_kind[k] * 1e-6 << " |\n";
  md << "| " << o.algorithm << " rays/s over raw Embree rays/s | " << res.headline(o.algorithm).rays_per_s / res.raw
     << " |\n"
     << "| " << o.algorithm << " time 1 thread / " << o.threads << " threads | " << res.one.seconds / res.two.seconds
     << " |\n"
     << "| peak resident memory, " << o.memory_width << " x " << o.memory_width << " render, while rendering, MiB | "
     << memory.rendering_mib << " |\n"
     << "| peak resident memory, " << o.memory_width << " x " << o.memory_width
     << " render, whole process (with the EXR and PNG writes), MiB | " << memory.process_mib << " |\n"
     << "| of which loading the image module alone (OpenImageIO and the " << image_module.added_shared_objects
     << " shared objects it brings), MiB | " << image_module.added_mib << " |\n";
  return md.str();
}

// The performance targets, judged on this run.
std::string targets_md(const BenchOptions& o, const BenchResults& res) {
  const PeakMemory& memory = res.memory;
  const AlgorithmRun& v11 = res.headline(o.algorithm);
  const double ratio = v11.rays_per_s / res.raw, scaling = res.one.seconds / res.two.seconds;
  const double mb = 1e6 / (1024.0 * 1024.0);  // MiB per MB
  auto verdict = [](bool met) { return met ? "met" : "not met"; };
  std::ostringstream md;
  md << "\n| target (Cornell box, 2 threads) | measured | met? |\n|---|---|---|\n"
     << "| " << o.algorithm << " rays/s >= 0.70 x raw Embree on the same rays | " << ratio << " | "
     << verdict(ratio >= 0.70) << " |\n"
     << "| 2 threads >= 1.9 x as fast as 1 | " << scaling << " | " << verdict(scaling >= 1.9) << " |\n"
     << "| " << o.algorithm << " >= 3 million samples/s | " << v11.samples_per_s * 1e-6 << " million | "
     << verdict(v11.samples_per_s >= 3e6) << " |\n"
     << "| peak resident memory <= 64 MB (" << 64 * mb << " MiB), " << o.memory_width << " x " << o.memory_width
     << " render: while rendering | " << memory.rendering_mib << " MiB | " << verdict(memory.rendering_mib <= 64 * mb)
     << " |\n"
     << "| the same, whole process (with OpenImageIO loaded for the EXR and PNG) | " << memory.process_mib << " MiB | "
     << verdict(memory.process_mib <= 64 * mb)
     << (res.image_module.added_mib > 64 * mb ? " (loading OpenImageIO alone exceeds it)" : "") << " |\n";
  return md.str();
}

// guided's iterations against the headline algorithm, and their targets (the last iteration at
// >= 0.85 of the headline's samples/s, the training at >= 0.8).
std::string guided_md(const BenchOptions& o, const BenchResults& res) {
  if (res.guided.last_ratios.empty()) return "";
  const auto& g = res.guided;
  const double last = median_of_sorted(g.last_ratios), training = median_of_sorted(g.training_ratios);
  auto verdict = [](bool met) { return met ? "met" : "not met"; };
  std::ostringstream md;
  md << "\nguided (default parameters) against " << o.algorithm << ", timed back to back in each of " << o.repeats
     << " repetitions: its last iteration (the image's samples, which record nothing) at " << g.last * 1e-6
     << " million samples/s and its training iterations (preparations included) at " << g.training * 1e-6
     << " million (best of each); per repetition, over " << o.algorithm << "'s: median [min, max]\n\n"
     << "| target (Cornell box, " << o.threads << " threads) | measured | met? |\n|---|---|---|\n"
     << "| guided's last iteration >= 0.85 x " << o.algorithm << "'s samples/s | " << last << " ["
     << g.last_ratios.front() << ", " << g.last_ratios.back() << "] | " << verdict(last >= 0.85) << " |\n"
     << "| guided's training iterations >= 0.8 x " << o.algorithm << "'s samples/s | " << training << " ["
     << g.training_ratios.front() << ", " << g.training_ratios.back() << "] | " << verdict(training >= 0.8) << " |\n";
  return md.str();
}

// v1.1 with EARS against the headline algorithm: what a sample costs in each phase (it splits, so a sample
// is more than one path), and what its learning costs.
std::string ears_md(const BenchOptions& o, const BenchResults& res) {
  if (res.ears.last_ratios.empty()) return "";
  const auto& e = res.ears;
  std::ostringstream md;
  md << "\nv1.1 with rr = ears (default keys) against " << o.algorithm << ", timed the same way: its last iteration at "
     << e.last * 1e-6 << " million samples/s, its training iterations at " << e.training * 1e-6
     << " million (best of each), " << e.rays_per_sample
     << " rays per sample over the whole render; the cache's rebuilds "
     << "take " << e.prepare_share << " of the training time. Per repetition, over " << o.algorithm
     << "'s samples/s: last iteration " << median_of_sorted(e.last_ratios) << " [" << e.last_ratios.front() << ", "
     << e.last_ratios.back() << "], training " << median_of_sorted(e.training_ratios) << " ["
     << e.training_ratios.front() << ", " << e.training_ratios.back() << "] (median [min, max]).\n";
  return md.str();
}

std::string bench_md(const BenchOptions& o, const BenchResults& res) {
  return algorithms_md(o, res) + samplers_md(o, res) + light_selection_md(o, res) + measures_md(o, res) +
         targets_md(o, res) + guided_md(o, res) + ears_md(o, res);
}

}  // namespace

std::string run_bench(const BenchOptions& o) {
  require_in_range("--width", o.width, 8, 16384);
  require_in_range("--memory-width", o.memory_width, 8, 16384);
  require_in_range("--spp", o.spp, 1, 1 << 24);
  require_in_range("--threads", o.threads, 1, 1024);
  require_in_range("--repeats", o.repeats, 1, 100);
  Algorithms::make(o.algorithm, json::object(), "--algorithm");  // an unknown name: one line, exit 2
  // The scene is read (and a bad one reported in one line) before the memory-measuring child renders it.
  SceneDesc d = load_scene_desc(o.scene);
  ensure_writable_directory(o.out);
  const BenchResults res = measure(o, std::move(d));
  const std::string md = bench_md(o, res);
  write_text_atomically(fs::path(o.out) / "bench.csv", bench_csv(o, res));
  write_text_atomically(fs::path(o.out) / "bench.md", md);
  return md;
}

}  // namespace pathlab::experiments
