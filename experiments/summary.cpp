#include "summary.h"

#include <algorithm>
#include <cmath>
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

// The median of v and its distribution-free interval [x_(l), x_(n + 1 - l)] (order statistics, 1-based), l the
// largest with P(B < l) <= 0.025 for B ~ Binomial(n, 1/2): at least 95% coverage, which needs n >= 6; below
// that, the whole range.
struct MedianCi {
  double median, lo, hi;
};
MedianCi median_ci95(std::vector<double> v) {
  if (v.empty()) return {0.0, 0.0, 0.0};
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  const double median = n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
  // P(B <= k), the terms C(n, k) / 2^n from their logarithms; P(B <= l - 1) <= 0.025 allows x_(l).
  const double dn = static_cast<double>(n);
  std::size_t l = 1;
  double cdf = 0.0;
  for (std::size_t k = 0; k < n; ++k) {
    const double dk = static_cast<double>(k);
    cdf += std::exp(std::lgamma(dn + 1.0) - std::lgamma(dk + 1.0) - std::lgamma(dn - dk + 1.0) - dn * std::log(2.0));
    if (cdf > 0.025) break;
    l = k + 1;
  }
  l = std::min(l, (n + 1) / 2);
  return {median, v[l - 1], v[n - l]};
}
// Columns added after a runs.csv was written (region_mse, the light columns) read as 0 there.
double num_or_zero(const Table& t, std::size_t row, const std::string& col) {
  return t.has(col) ? num(t, row, col) : 0.0;
}
}  // namespace

Table summarise_runs(const Table& runs) {
  Table s;
  const bool to_error = !runs.rows.empty() && runs.rows[0][runs.column("mode")] == "time-to-error";
  s.columns = {"scene", "algorithm", "label", "sampler", "mode", "budget_s", "point_spp", "trials"};
  if (to_error) s.columns.insert(s.columns.begin() + 6, "target_relmse");  // after budget_s, in that mode only
  for (const auto& m : kSummarised) {
    s.columns.push_back(m + "_mean");
    s.columns.push_back(m + "_ci95");
  }
  // Time to error: the runs that reached their target, and the medians over trials of the time and the spp it
  // took, with their distribution-free 95% intervals (a run stopped at max_seconds counts at its stop: the
  // median is right while fewer than half stopped).
  if (to_error)
    for (const char* c : {"reached", "wall_s_median", "wall_s_median_lo", "wall_s_median_hi", "spp_median",
                          "spp_median_lo", "spp_median_hi"})
      s.columns.push_back(c);
  if (runs.rows.empty()) return s;
  const bool equal_time = runs.rows[0][runs.column("mode")] == "equal-time";
  // In equal-time mode the spp reached differs between trials: group by the budget alone; in time-to-error mode
  // by the target.
  const auto groups = group_rows(runs, equal_time ? std::vector<std::string>{"scene", "label", "budget_s"}
                                       : to_error ? std::vector<std::string>{"scene", "label", "target_relmse"}
                                                  : std::vector<std::string>{"scene", "label", "spp"});
  for (const auto& g : groups) {
    std::map<std::string, std::string> row;
    for (const char* k : {"scene", "algorithm", "label", "sampler", "mode", "budget_s"})
      row[k] = runs.rows[g[0]][runs.column(k)];
    if (to_error) row["target_relmse"] = runs.rows[g[0]][runs.column("target_relmse")];
    row["point_spp"] = equal_time || to_error ? "0" : runs.rows[g[0]][runs.column("spp")];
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
    if (to_error) {
      double reached = 0;
      for (auto r : g) reached += num(runs, r, "reached");
      row["reached"] = fmt(static_cast<std::uint64_t>(reached));
      for (const char* m : {"wall_s", "spp"}) {
        const MedianCi ci = median_ci95(column(m));
        row[std::string(m) + "_median"] = fmt(ci.median);
        row[std::string(m) + "_median_lo"] = fmt(ci.lo);
        row[std::string(m) + "_median_hi"] = fmt(ci.hi);
      }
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
