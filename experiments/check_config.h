// The grammar of an experiment's "check" and "agreement" blocks: what `pathlab check` and `pathlab agreement`
// test (analysis/expectations.py and analysis/agreement.py document the tests), read strictly when the
// experiment starts so that a typo fails before any run; their defaults, which `pathlab catalog --json` gives
// the Python, and what pre-registration records of them.
#pragma once

#include <set>
#include <string>

#include "config.h"
#include "experiment_config.h"

namespace pathlab::experiments {

// "check": alpha, margin (a not_worse test's), min_spp; kSlopeMargin is a slope test's margin either side of
// its "expected" slope.
inline constexpr double kCheckAlpha = 0.01, kCheckMargin = 0.10, kSlopeMargin = 0.05;
inline constexpr int kCheckMinSpp = 4;
// "agreement": alpha, and a tolerance in [0, kAgreementToleranceMax] of the region mean.
inline constexpr double kAgreementAlpha = 0.01, kAgreementTolerance = 0.0, kAgreementToleranceMax = 0.01;

// Validate the config's "check" and "agreement" (each absent: nothing to read); the agreement block also
// makes the driver record region means (c.region_means).
void read_check(JsonReader& r, const std::set<std::string>& scene_names, const ExperimentConfig& c);
void read_agreement(JsonReader& r, const std::set<std::string>& scene_names, ExperimentConfig& c);

// The expectations `pathlab check` tests when an experiment's "check" names none ({scene stem or "*":
// [expectation, ...]}). Each applies where its algorithms ran.
const json& default_expectations();
// The expectations in force for a config's JSON (its "check"'s, else the defaults), and the settings of
// their tests ({alpha, margin, min_spp}, defaults filled in).
json effective_expectations(const json& config_source);
json check_settings(const json& config_source);
// The agreement test's settings ({alpha, tolerance}, the defaults filled in), and what pre-registration
// records of it: the config's "agreement" block without its comments (null without one).
json agreement_settings(const json& config_source);
json agreement_registration(const json& config_source);

}  // namespace pathlab::experiments
