#include "adaptive.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace pathlab {

std::optional<AdaptiveSettings::Mode> adaptive_mode_of(const std::string& name) {
  if (name == "off") return AdaptiveSettings::Mode::Off;
  if (name == "cycles") return AdaptiveSettings::Mode::Cycles;
  if (name == "two_stage") return AdaptiveSettings::Mode::TwoStage;
  return std::nullopt;
}

const char* adaptive_mode_name(AdaptiveSettings::Mode mode) {
  switch (mode) {
    case AdaptiveSettings::Mode::Cycles:
      return "cycles";
    case AdaptiveSettings::Mode::TwoStage:
      return "two_stage";
    case AdaptiveSettings::Mode::Off:
      break;
  }
  return "off";
}

std::uint32_t automatic_min_spp(double threshold) {
  const double n = std::ceil(16.0 / std::pow(threshold, 0.3));
  return static_cast<std::uint32_t>(std::clamp(n, 4.0, double(1u << 24)));
}

std::uint32_t effective_min_spp(const AdaptiveSettings& s, std::uint32_t max_spp) {
  const std::uint32_t n = s.min_spp > 0 ? s.min_spp : automatic_min_spp(s.threshold);
  const std::uint64_t rounded = (static_cast<std::uint64_t>(n) + s.step - 1) / s.step * s.step;
  return static_cast<std::uint32_t>(std::min<std::uint64_t>(rounded, max_spp));
}

json AdaptiveSettings::describe(std::uint32_t max_spp) const {
  return {{"mode", adaptive_mode_name(mode)},
          {"threshold", threshold},
          {"min_spp", effective_min_spp(*this, max_spp)},
          {"step", step},
          {"max_spp", max_spp}};
}

void validate_adaptive(const AdaptiveSettings& s, std::uint32_t max_spp, const AdaptiveKeyName& name) {
  if (!(s.threshold > 0.0) || !std::isfinite(s.threshold))
    throw ConfigError(name("threshold") + ": expected a positive number, got " + describe_value(s.threshold));
  if (s.step < 4 || s.step > 4096 || s.step % 4 != 0)
    throw ConfigError(name("step") + ": expected a multiple of 4 in [4, 4096], got " + std::to_string(s.step));
  if (s.min_spp > max_spp)
    throw ConfigError(name("min_spp") + ": expected at most the maximum spp " + std::to_string(max_spp) + ", got " +
                      std::to_string(s.min_spp));
}

AdaptiveSettings read_adaptive(JsonReader& r, std::uint32_t max_spp) {
  AdaptiveSettings s;
  s.mode = AdaptiveSettings::Mode::Cycles;
  if (r.has("mode")) {
    const json& m = r.raw("mode");
    const auto mode = m.is_string() ? adaptive_mode_of(m.get<std::string>()) : std::nullopt;
    if (!mode) r.fail_value("mode", "\"cycles\", \"two_stage\" or \"off\"");
    s.mode = *mode;
  }
  s.threshold = r.positive("threshold", s.threshold);
  s.min_spp = static_cast<std::uint32_t>(r.integer("min_spp", 0, 0, 1 << 24));
  s.step = static_cast<std::uint32_t>(r.integer("step", s.step, 4, 4096));
  validate_adaptive(s, max_spp, [&](const std::string& key) { return r.file() + ": " + r.key_path(key); });
  return s;
}

double adaptive_error(const Color3d& sum, const Color3d& sum_a, std::uint64_t n) {
  if (n == 0) return std::numeric_limits<double>::infinity();
  const double inv_n = 1.0 / static_cast<double>(n);
  const Color3d mean = sum * inv_n, mean_a = 2.0 * sum_a * inv_n;
  const double difference = (mean - mean_a).abs().sum();
  const double intensity = mean.sum();
  const double normalise = intensity < 1.0 ? std::sqrt(std::max(intensity, 0.0)) : intensity;
  return difference / (1e-4 + normalise);
}

std::uint32_t predicted_spp(double error, std::uint64_t n, const AdaptiveSettings& s, std::uint32_t min_spp,
                            std::uint32_t max_spp) {
  const double target = 5.0 * s.threshold;
  double want = static_cast<double>(n) * (error / target) * (error / target);
  if (!std::isfinite(want)) want = static_cast<double>(max_spp);
  want = std::clamp(want, static_cast<double>(min_spp), static_cast<double>(max_spp));
  const double steps = std::ceil(want / s.step);
  return static_cast<std::uint32_t>(std::min(steps * s.step, static_cast<double>(max_spp)));
}

}  // namespace pathlab
