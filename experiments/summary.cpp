#include "summary.h"

#include <map>

#include "metrics.h"

namespace pathlab::experiments {

namespace {
const std::vector<std::string> kSummarised = {"mse",    "rmse",          "relmse",          "mae",
                                              "bias",   "mse_corrected", "region_mse",      "spp",
                                              "wall_s", "rays_pp",       "efficiency_time", "efficiency_rays"};

// Groups row indices by the values of `keys`, in order of first appearance.
std::vector<std::vector<std::size_t>> group_rows(const Table& t, const std::vector<std::string>& keys) {
  std::vector<std::size_t> idx;
  for (const auto& k : keys) idx.push_back(t.column(k));
  std::map<std::vector<std::string>, std::size_t> slot;
  std::vector<std::vector<std::size_t>> groups;
  for (std::size_t r = 0; r < t.rows.size(); ++r) {
    std::vector<std::string> key;
    for (auto i : idx) key.push_back(t.rows[r][i]);
    auto [it, inserted] = slot.emplace(key, groups.size());
    if (inserted) groups.emplace_back();
    groups[it->second].push_back(r);
  }
  return groups;
}

double num(const Table& t, std::size_t row, const std::string& col) { return std::stod(t.rows[row][t.column(col)]); }
// Columns added after a runs.csv was written (region_mse, the light columns) read as 0 there.
double num_or_zero(const Table& t, std::size_t row, const std::string& col) {
  return t.has(col) ? num(t, row, col) : 0.0;
}
}  // namespace

Table summarise_runs(const Table& runs) {
  Table s;
  s.columns = {"scene", "algorithm", "label", "sampler", "mode", "budget_s", "point_spp", "trials"};
  for (const auto& m : kSummarised) {
    s.columns.push_back(m + "_mean");
    s.columns.push_back(m + "_ci95");
  }
  if (runs.rows.empty()) return s;
  const bool equal_time = runs.rows[0][runs.column("mode")] == "equal-time";
  // In equal-time mode the spp reached differs between trials: group by the budget alone.
  const auto groups = group_rows(runs, equal_time ? std::vector<std::string>{"scene", "label", "budget_s"}
                                                  : std::vector<std::string>{"scene", "label", "spp"});
  for (const auto& g : groups) {
    std::map<std::string, std::string> row;
    for (const char* k : {"scene", "algorithm", "label", "sampler", "mode", "budget_s"})
      row[k] = runs.rows[g[0]][runs.column(k)];
    row["point_spp"] = equal_time ? "0" : runs.rows[g[0]][runs.column("spp")];
    row["trials"] = std::to_string(g.size());
    auto column = [&](const std::string& m) {
      std::vector<double> v;
      for (auto r : g) v.push_back(num_or_zero(runs, r, m));
      return v;
    };
    for (const auto& m : kSummarised) {
      // Efficiencies from the means of their parts (metrics.h), the rest as trial means.
      const MeanCi ci = m == "efficiency_time"   ? efficiency_ci95(column("mse"), column("wall_s"))
                        : m == "efficiency_rays" ? efficiency_ci95(column("mse"), column("rays_pp"))
                                                 : mean_ci95(column(m));
      row[m + "_mean"] = fmt(ci.mean);
      row[m + "_ci95"] = fmt(ci.half_width);
    }
    s.add(row);
  }
  return s;
}

Table cost_table(const Table& runs) {
  Table c;
  c.columns = {"scene",
               "algorithm",
               "label",
               "sampler",
               "runs",
               "samples",
               "camera_rays_per_sample",
               "shadow_rays_per_sample",
               "indirect_rays_per_sample",
               "light_rays_per_sample",
               "rays_per_sample",
               "rays_per_bounce",
               "shadow_rays_per_bounce",
               "mean_path_length",
               "light_path_length",
               "mrays_per_s",
               "msamples_per_s"};
  for (const auto& g : group_rows(runs, {"scene", "label"})) {
    double samples = 0, camera = 0, shadow = 0, indirect = 0, light = 0, wall = 0, rpb = 0, len = 0, srpb = 0,
           light_len = 0;
    for (auto r : g) {
      const double px = num(runs, r, "width") * num(runs, r, "height");
      samples += num(runs, r, "samples");
      camera += num(runs, r, "camera_rays_pp") * px;
      shadow += num(runs, r, "shadow_rays_pp") * px;
      indirect += num(runs, r, "indirect_rays_pp") * px;
      light += num_or_zero(runs, r, "light_rays_pp") * px;
      wall += num(runs, r, "wall_s");
      rpb += num(runs, r, "rays_per_bounce") * num(runs, r, "samples");
      srpb += num(runs, r, "shadow_rays_per_bounce") * num(runs, r, "samples");
      len += num(runs, r, "mean_path_length") * num(runs, r, "samples");
      light_len += num_or_zero(runs, r, "light_path_length") * num(runs, r, "samples");
    }
    const double total = camera + shadow + indirect + light;
    c.add({{"scene", runs.rows[g[0]][runs.column("scene")]},
           {"algorithm", runs.rows[g[0]][runs.column("algorithm")]},
           {"label", runs.rows[g[0]][runs.column("label")]},
           {"sampler", runs.rows[g[0]][runs.column("sampler")]},
           {"runs", std::to_string(g.size())},
           {"samples", fmt(samples)},
           {"camera_rays_per_sample", fmt(camera / samples)},
           {"shadow_rays_per_sample", fmt(shadow / samples)},
           {"indirect_rays_per_sample", fmt(indirect / samples)},
           {"light_rays_per_sample", fmt(light / samples)},
           {"rays_per_sample", fmt(total / samples)},
           {"rays_per_bounce", fmt(rpb / samples)},
           {"shadow_rays_per_bounce", fmt(srpb / samples)},
           {"mean_path_length", fmt(len / samples)},
           {"light_path_length", fmt(light_len / samples)},
           {"mrays_per_s", fmt(wall > 0 ? total / wall * 1e-6 : 0.0)},
           {"msamples_per_s", fmt(wall > 0 ? samples / wall * 1e-6 : 0.0)}});
  }
  return c;
}

}  // namespace pathlab::experiments
