#include "plan.h"

#include <cmath>
#include <fstream>
#include <iterator>

#include "fileio.h"
#include "reference.h"
#include "rng.h"
#include "scene_loader.h"

namespace pathlab::experiments {

namespace fs = std::filesystem;

namespace {
// Trials of one point share their seeds across the algorithms (common random numbers): every algorithm sees
// the same camera jitter, so differences between algorithms are not swamped by the pixel-coverage noise
// they all share. Seeds have the top bit clear; references set it (reference_seed), so the two never meet.
std::uint64_t trial_seed(const ExperimentConfig& c, std::size_t point, int trial) {
  return mix64(mix64(c.seed) ^ (point * 0x9e3779b97f4a7c15ULL + static_cast<std::uint64_t>(trial))) & ~(1ull << 63);
}

}  // namespace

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

namespace {

// The reference job of scene si, whose fingerprint is its cache key (both references' when there are two).
Job reference_job_for(const ExperimentConfig& c, const ExperimentPlan& p, std::size_t si) {
  const SceneDesc& d = p.scenes[si];
  Job j;
  j.kind = Job::Kind::Reference;
  j.scene = si;
  j.seed = reference_seed(c.reference.seed);
  j.fingerprint = p.reference_keys[si];
  if (c.reference.second_seed)  // the job renders both references
    j.fingerprint = hash_text(j.fingerprint + " " +
                              reference_key(p.scene_hashes[si], d.width, d.height, d.crop, c.point_filter,
                                            second_reference_spec(c.reference)));
  return j;
}

// A run's fingerprint: the hash of everything its result depends on.
std::string run_fingerprint(const ExperimentConfig& c, const ExperimentPlan& p, const Job& j) {
  const std::string& name = p.scene_names[j.scene];
  const auto& a = c.algorithms[j.algorithm];
  const std::size_t si = j.scene, pi = j.point;
  const int t = j.trial;
  json fp = {{"scene", p.scene_hashes[si]},
             {"algorithm", a.algorithm},
             {"params", a.effective},
             {"w", c.width},
             {"h", c.height},
             {"crop", c.crop.count(name) ? json(c.crop.at(name)) : json()},
             {"spp", p.point_of(j).spp},
             {"budget", p.points[pi].budget},
             {"seed", j.seed},
             {"reference", c.reference.analytic ? json(*c.reference.analytic) : json(c.reference.effective)},
             {"ref_spp", c.reference.spp},
             {"point_filter", c.point_filter},
             {"ref_seed", c.reference.seed},
             {"use_analytic", c.reference.use_analytic},
             {"label", a.label},
             {"experiment", c.name},
             {"sampler", a.sampler.describe()},
             {"trial", t},
             {"images", c.write_images}};
  // A named window (regions) determines the region_* columns; it is hashed only where a scene has
  // one, so other runs keep the fingerprints they had before it existed.
  // The equal-time pass schedule determines the spp reached (next_equal_time_pass).
  if (c.equal_time) fp["schedule"] = "double-then-fill";
  // Time to error: the target, the cap and the pass schedule (an eighth of the samples so far) determine the run.
  if (c.time_to_error) {
    fp["target"] = p.points[pi].target;
    fp["max_seconds"] = c.max_seconds;
    fp["schedule"] = "grow-by-an-eighth";
  }
  // Adaptive sampling's settings (hashed only where an entry has them, as the regions).
  if (a.adaptive.enabled()) fp["adaptive"] = a.adaptive.describe(p.point_of(j).spp);
  if (const auto r = c.regions.find(name); r != c.regions.end())
    fp["region"] = {{"name", r->second.name}, {"window", r->second.window}};
  return hash_text(fp.dump());
}

}  // namespace

ExperimentPlan plan_experiment(const ExperimentConfig& c) {
  ExperimentPlan p;
  if (c.time_to_error) {
    for (double t : c.targets) p.points.push_back({0, 0.0, t});
  } else if (c.equal_time) {
    for (double b : c.time_budgets) p.points.push_back({0, b});
  } else {
    for (auto s : c.spp) p.points.push_back({s, 0.0});
  }
  std::vector<std::optional<std::size_t>> reference_job(c.scenes.size());
  for (std::size_t si = 0; si < c.scenes.size(); ++si) {
    p.scenes.push_back(load_at_resolution(c, c.scenes[si]));
    const SceneDesc& d = p.scenes.back();
    p.scene_hashes.push_back(scene_content_hash(c.scenes[si]));
    p.scene_names.push_back(c.scenes[si].stem().string());
    const auto scale = c.spp_scale.find(p.scene_names.back());
    p.spp_scale.push_back(scale == c.spp_scale.end() ? 1 : scale->second);
    if (analytic_reference_value(c, d)) {
      p.reference_keys.push_back("analytic");
      continue;
    }
    p.reference_keys.push_back(
        reference_key(p.scene_hashes[si], d.width, d.height, d.crop, c.point_filter, c.reference));
    reference_job[si] = p.jobs.size();
    p.jobs.push_back(reference_job_for(c, p, si));
  }
  p.reference_jobs = p.jobs.size();
  for (std::size_t si = 0; si < c.scenes.size(); ++si) {
    for (std::size_t ai = 0; ai < c.algorithms.size(); ++ai)
      for (std::size_t pi = 0; pi < p.points.size(); ++pi)
        for (int t = 0; t < c.trials; ++t) {
          Job j;
          j.scene = si;
          j.algorithm = ai;
          j.point = pi;
          j.trial = t;
          j.seed = trial_seed(c, pi, t);
          j.needs = reference_job[si];
          j.fingerprint = run_fingerprint(c, p, j);
          p.jobs.push_back(j);
        }
  }
  return p;
}

json plan_to_json(const ExperimentConfig& c, const ExperimentPlan& p) {
  json jobs = json::array();
  for (std::size_t i = 0; i < p.jobs.size(); ++i) {
    const Job& j = p.jobs[i];
    const bool ref = j.kind == Job::Kind::Reference;
    jobs.push_back({{"job", i},
                    {"kind", ref ? "reference" : "run"},
                    {"scene", p.scene_names[j.scene]},
                    {"algorithm", ref ? c.reference.algorithm : c.algorithms[j.algorithm].algorithm},
                    {"label", ref ? "reference" : c.algorithms[j.algorithm].label},
                    {"sampler", ref ? "independent" : c.algorithms[j.algorithm].sampler.name},
                    {"spp", ref ? c.reference.spp : p.point_of(j).spp},
                    {"budget_s", ref ? 0.0 : p.points[j.point].budget},
                    {"trial", ref ? json() : json(j.trial)},
                    {"seed", j.seed},
                    {"needs", j.needs ? json(*j.needs) : json()},
                    {"fingerprint", j.fingerprint}});
    if (c.time_to_error && !ref) jobs.back()["target_relmse"] = p.points[j.point].target;
  }
  json refs = json::object();
  for (std::size_t si = 0; si < p.scene_names.size(); ++si) refs[p.scene_names[si]] = p.reference_keys[si];
  return {{"experiment", c.name},
          {"config_file", fs::absolute(c.file).lexically_normal().string()},
          {"config", c.source},
          {"reference_jobs", p.reference_jobs},
          {"run_jobs", p.run_jobs()},
          {"references", refs},
          {"jobs", jobs}};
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

}  // namespace pathlab::experiments
