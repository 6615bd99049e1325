// The files `pathlab bench` writes: bench.csv (one metric per line) and bench.md (its tables and the
// performance targets judged on the run), from one BenchResults.
#include "report.h"

#include <filesystem>
#include <sstream>

#include "algorithm.h"
#include "metadata.h"

namespace pathlab::bench {

namespace {

// The performance targets, each declared once: the headline algorithm's rays/s over raw Embree's on the same
// rays, thread scaling, its samples/s, peak memory of a 512 x 512 render, guided's samples/s over the headline's
// (its last iteration, its training), a luminaire sample through the light BVH over one chosen by power.
constexpr double kOverRawEmbree = 0.70, kThreadScaling = 1.9, kSamplesPerSecond = 3e6, kPeakMemoryMB = 64;
constexpr double kGuidedLast = 0.85, kGuidedTraining = 0.8, kBvhCost = 2.5;

const char* verdict(bool met) { return met ? "met" : "not met"; }

// The scene as the headings name it: its file's stem.
std::string scene_name(const BenchOptions& o) { return std::filesystem::path(o.scene).stem().string(); }

}  // namespace

namespace {

// bench.csv's lines of raw Embree on the recorded mix and of every algorithm's throughput and paths.
void csv_throughput(std::ostream& csv, const BenchOptions& o, const BenchResults& res) {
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
}

// The headline algorithm with each sampler, light sampling strategy and light selection.
void csv_samplers_and_lights(std::ostream& csv, const BenchOptions& o, const BenchResults& res) {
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
}

// The learners' iterations against the headline algorithm.
void csv_learners(std::ostream& csv, const BenchOptions& o, const BenchResults& res) {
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
}

// The ratios the targets judge, and memory.
void csv_measures(std::ostream& csv, const BenchOptions& o, const BenchResults& res) {
  csv << "renderer_over_raw_embree," << o.algorithm << "," << o.threads << ","
      << res.headline(o.algorithm).rays_per_s / res.raw << "\n";
  csv << "thread_scaling," << o.algorithm << "," << o.threads << "," << res.one.seconds / res.two.seconds << "\n";
  csv << "peak_memory_mib_rendering_" << o.memory_width << "," << o.algorithm << "," << o.threads << ","
      << res.memory.rendering_mib << "\n";
  csv << "peak_memory_mib_process_" << o.memory_width << "," << o.algorithm << "," << o.threads << ","
      << res.memory.process_mib << "\n";
  csv << "image_module_load_mib,none,1," << res.image_module.added_mib << "\n";
  csv << "image_module_shared_objects,none,1," << res.image_module.added_shared_objects << "\n";
}

}  // namespace

std::string bench_csv(const BenchOptions& o, const BenchResults& res) {
  std::ostringstream csv;
  csv << "metric,algorithm,threads,value\n";
  csv_throughput(csv, o, res);
  csv_samplers_and_lights(csv, o, res);
  csv_learners(csv, o, res);
  csv_measures(csv, o, res);
  return csv.str();
}

namespace {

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
  md << "\nTarget: a luminaire sample through bvh costs at most " << kBvhCost
     << " times one by power: " << bvh_ns / power_ns << ", " << verdict(bvh_ns <= kBvhCost * power_ns) << ".\n";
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
  const AlgorithmRun& headline = res.headline(o.algorithm);
  const double ratio = headline.rays_per_s / res.raw, scaling = res.one.seconds / res.two.seconds;
  const double mb = 1e6 / (1024.0 * 1024.0);  // MiB per MB
  const double limit_mib = kPeakMemoryMB * mb;
  std::ostringstream md;
  md << "\n| target (" << scene_name(o) << ", " << o.threads << " threads) | measured | met? |\n|---|---|---|\n"
     << "| " << o.algorithm << " rays/s >= " << kOverRawEmbree << " x raw Embree on the same rays | " << ratio << " | "
     << verdict(ratio >= kOverRawEmbree) << " |\n"
     << "| " << o.threads << " threads >= " << kThreadScaling << " x as fast as 1 | " << scaling << " | "
     << verdict(scaling >= kThreadScaling) << " |\n"
     << "| " << o.algorithm << " >= " << kSamplesPerSecond * 1e-6 << " million samples/s | "
     << headline.samples_per_s * 1e-6 << " million | " << verdict(headline.samples_per_s >= kSamplesPerSecond) << " |\n"
     << "| peak resident memory <= " << kPeakMemoryMB << " MB (" << limit_mib << " MiB), " << o.memory_width << " x "
     << o.memory_width << " render: while rendering | " << memory.rendering_mib << " MiB | "
     << verdict(memory.rendering_mib <= limit_mib) << " |\n"
     << "| the same, whole process (with OpenImageIO loaded for the EXR and PNG) | " << memory.process_mib << " MiB | "
     << verdict(memory.process_mib <= limit_mib)
     << (res.image_module.added_mib > limit_mib ? " (loading OpenImageIO alone exceeds it)" : "") << " |\n";
  return md.str();
}

// guided's iterations against the headline algorithm, and their targets.
std::string guided_md(const BenchOptions& o, const BenchResults& res) {
  if (res.guided.last_ratios.empty()) return "";
  const auto& g = res.guided;
  const double last = median_of_sorted(g.last_ratios), training = median_of_sorted(g.training_ratios);
  std::ostringstream md;
  md << "\nguided (default parameters) against " << o.algorithm << ", timed back to back in each of " << o.repeats
     << " repetitions: its last iteration (the image's samples, which record nothing) at " << g.last * 1e-6
     << " million samples/s and its training iterations (preparations included) at " << g.training * 1e-6
     << " million (best of each); per repetition, over " << o.algorithm << "'s: median [min, max]\n\n"
     << "| target (" << scene_name(o) << ", " << o.threads << " threads) | measured | met? |\n|---|---|---|\n"
     << "| guided's last iteration >= " << kGuidedLast << " x " << o.algorithm << "'s samples/s | " << last << " ["
     << g.last_ratios.front() << ", " << g.last_ratios.back() << "] | " << verdict(last >= kGuidedLast) << " |\n"
     << "| guided's training iterations >= " << kGuidedTraining << " x " << o.algorithm << "'s samples/s | " << training
     << " [" << g.training_ratios.front() << ", " << g.training_ratios.back() << "] | "
     << verdict(training >= kGuidedTraining) << " |\n";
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

}  // namespace

std::string bench_md(const BenchOptions& o, const BenchResults& res) {
  return algorithms_md(o, res) + samplers_md(o, res) + light_selection_md(o, res) + measures_md(o, res) +
         targets_md(o, res) + guided_md(o, res) + ears_md(o, res);
}

}  // namespace pathlab::bench
