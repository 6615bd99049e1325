// guided's parameters (the key table at the top of guided.cpp): read, validated, and described for the render
// record and the run's fingerprint.
#pragma once

#include <algorithm>
#include <optional>
#include <string>
#include <vector>

#include "../common.h"
#include "../splitting.h"

namespace pathlab::algorithms::guided_detail {

struct GuidedParams {
  MisParams mis;
  double brdf_probability = 0.5, rho = 0.01, spatial_threshold = 12000.0, max_memory_mb = 64.0;
  int max_iterations = 16;
  bool last_only = true;
  bool learn_fraction = true;
  bool variance_loss = false;                      // fraction_loss
  bool box_space = false, box_directions = false;  // spatial_filter, directional_filter
  // splitting: "adrrs" plays the window's roulette below it, "adrrs_split" throughput roulette there.
  enum class Splitting { None, WeightWindow, Adrrs, AdrrsSplit };
  inline static const std::vector<std::string> kSplittingNames = {"none", "weight_window", "adrrs", "adrrs_split"};
  Splitting splitting = Splitting::None;
  bool adrrs() const { return splitting == Splitting::Adrrs || splitting == Splitting::AdrrsSplit; }
  bool next_event = true;
  std::optional<SplittingParams> learnt_rr;  // rr adrrs or ears

  static GuidedParams read(JsonReader& r) {
    GuidedParams p;
    p.mis = MisParams::read(r, /*learnt_rr=*/true);
    p.learnt_rr = SplittingParams::read(r, p.mis.rr, /*iteration_keys=*/false);
    p.brdf_probability = r.number("brdf_probability", p.brdf_probability);
    if (!(p.brdf_probability > 0.0 && p.brdf_probability < 1.0)) r.fail_value("brdf_probability", "a number in (0, 1)");
    p.rho = r.number("rho", p.rho);
    if (!(p.rho > 0.0 && p.rho <= 1.0)) r.fail_value("rho", "a number in (0, 1]");
    p.spatial_threshold = r.positive("spatial_threshold", p.spatial_threshold);
    p.max_iterations = static_cast<int>(r.integer("max_iterations", p.max_iterations, 1, 32));
    p.max_memory_mb = r.in_range("max_memory_mb", p.max_memory_mb, 0.01, 65536.0);
    p.last_only = r.choice("combine", "last", {"last", "inverse_variance"}) == "last";
    const std::string splitting = r.choice("splitting", "none", kSplittingNames);
    p.splitting = static_cast<Splitting>(std::find(kSplittingNames.begin(), kSplittingNames.end(), splitting) -
                                         kSplittingNames.begin());
    if (p.learnt_rr && p.splitting != Splitting::None)
      r.fail("splitting", "expected \"none\" with \"rr\" \"adrrs\" or \"ears\" (the learnt roulette splits)");
    p.next_event = r.boolean("next_event", p.next_event);
    p.learn_fraction = r.boolean("learn_brdf_probability", p.learn_fraction);
    p.variance_loss = r.choice("fraction_loss", "kl", {"kl", "variance"}) == "variance";
    p.box_space = r.choice("spatial_filter", "nearest", {"nearest", "stochastic_box"}) == "stochastic_box";
    p.box_directions = r.choice("directional_filter", "nearest", {"nearest", "box"}) == "box";

    return p;
  }
  json describe(bool every_key = false) const {
    json j = mis.describe(every_key);
    j["brdf_probability"] = brdf_probability;
    j["rho"] = rho;
    j["spatial_threshold"] = spatial_threshold;
    j["max_iterations"] = max_iterations;
    j["max_memory_mb"] = max_memory_mb;
    j["combine"] = last_only ? "last" : "inverse_variance";
    if (every_key || splitting != Splitting::None) j["splitting"] = kSplittingNames[static_cast<int>(splitting)];
    if (every_key || !next_event) j["next_event"] = next_event;
    if (every_key || learn_fraction) j["learn_brdf_probability"] = learn_fraction;
    if (every_key || variance_loss) j["fraction_loss"] = variance_loss ? "variance" : "kl";
    if (every_key || box_space) j["spatial_filter"] = box_space ? "stochastic_box" : "nearest";
    if (every_key || box_directions) j["directional_filter"] = box_directions ? "box" : "nearest";
    if (learnt_rr) learnt_rr->describe(j, /*iteration_keys=*/false);

    return j;
  }
};

}  // namespace pathlab::algorithms::guided_detail
