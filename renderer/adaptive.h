// Adaptive sampling: each pixel stops taking samples once its estimated error is below a noise threshold.
//
// The criterion is Cycles' (blender/intern/cycles: kernel/film/adaptive_sampling.h for the error,
// kernel/film/light_passes.h for the half buffer, integrator/integrator.cpp for the defaults; it follows
// Dammertz et al. 2010, "A hierarchical automatic stopping condition for Monte Carlo global illumination",
// section 2.1, per pixel). A pixel's samples split into two classes by their index, class A holding sample
// i when popcount(i & 0xaaaaaaaa) is odd (Christensen et al. 2018, "Progressive multi-jittered sample
// sequences", section 10.2.1): half of every aligned block of 4 indices, and a well-spread half of an
// Owen-scrambled Sobol' prefix. With I the mean of the pixel's N samples and A the mean of its class-A ones,
//   e = sum_c |I_c - A_c| / (1e-4 + s),   s = sqrt(sum_c I_c) where sum_c I_c < 1, else sum_c I_c,
// and the pixel has converged when e < 5 t, t the user's threshold (Cycles multiplies it by 5 so that its
// values stay those of its older criterion). The check runs after n samples whenever n is a multiple of the
// step and at least min_spp (Cycles checks from sample index min_spp on, so one step later where min_spp is a
// multiple of the step; here a pixel whose samples all agree stops at min_spp itself); after it, every pixel
// that has not converged reopens its 8 neighbours (Cycles' two one-pixel passes, along x and then along y).
// Rendering ends when no pixel is open or at max_spp.
//
// Modes:
// - cycles: the pixels stop on their own samples, so the image is biased: a pixel stops early when its
//   samples happen to agree, which is when they are low (or high: the error is an absolute difference).
//   Its per-pixel variance of the mean, s^2 / N, is that of a sample whose size depended on the samples.
// - two_stage: a pilot of min_spp samples per pixel with a seed of its own decides each pixel's count,
//   N_p = min_spp (e_p / 5t)^2 rounded up to a multiple of the step (e falls as N^-1/2), within [min_spp,
//   max_spp], then the largest over the pixel's 3 x 3 neighbourhood (the reopening rule). The pilot is
//   discarded and the image renders samples 0 .. N_p - 1 of the render's own seed: its samples are independent
//   of the pilot's, so N_p is fixed with respect to them and the image is unbiased.
//
// Samplers: a pixel's samples are always the prefix 0 .. N - 1 of its sequence, N a multiple of the step. The
// independent sampler's samples are independent; sobol's prefix is a (0, m, 2)-net per pair where N = 2^m,
// and between powers of two a part of the next one. stratified's strata need the pixel's count before its
// first sample, so adaptive rendering refuses it.
#pragma once

#include <bit>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>

#include "config.h"
#include "math.h"

namespace pathlab {

struct AdaptiveSettings {
  enum class Mode { Off, Cycles, TwoStage };
  Mode mode = Mode::Off;
  double threshold = 0.01;    // the user's noise threshold t (Cycles' default 0.01)
  std::uint32_t min_spp = 0;  // 0: Cycles' automatic minimum, ceil(16 / t^0.3) and at least 4
  std::uint32_t step = 16;    // the check interval (Cycles': 16)
  bool enabled() const { return mode != Mode::Off; }
  json describe(std::uint32_t max_spp) const;
};

// "off", "cycles", "two_stage"; nullopt for another name.
std::optional<AdaptiveSettings::Mode> adaptive_mode_of(const std::string& name);
const char* adaptive_mode_name(AdaptiveSettings::Mode mode);

// Cycles' automatic minimum for threshold t: ceil(16 / t^0.3), at least 4 ("Threshold 0.1 -> 32, 0.01 -> 64,
// 0.001 -> 128").
std::uint32_t automatic_min_spp(double threshold);
// The minimum a render uses: min_spp, or the automatic one, rounded up to a multiple of the step (the halves
// are equal there), never above max_spp.
std::uint32_t effective_min_spp(const AdaptiveSettings& settings, std::uint32_t max_spp);

// What a front end calls a settings key (threshold, min_spp, step) in its one-line messages: "--adaptive-step",
// or "FILE: /adaptive/step".
using AdaptiveKeyName = std::function<std::string(const std::string& key)>;
// Raises ConfigError "NAME: expected ..., got ..." for a threshold that is not a positive finite number, a
// step that is not a multiple of 4 in [4, 4096] (the two halves are equal at every check), or a min_spp
// above max_spp.
void validate_adaptive(const AdaptiveSettings& settings, std::uint32_t max_spp, const AdaptiveKeyName& name);

// The settings from a JSON object {"mode", "threshold", "min_spp", "step"} (every key optional; mode defaults
// to cycles), validated against max_spp.
AdaptiveSettings read_adaptive(JsonReader& reader, std::uint32_t max_spp);

// Whether sample index i belongs to class A (the half buffer).
inline bool sample_is_class_a(std::uint32_t i) { return (std::popcount(i & 0xaaaaaaaau) & 1) != 0; }

// The criterion's error e of a pixel from its N samples' sum and its class-A samples' sum (whose count is N / 2
// when N is a multiple of 4): A's mean is 2 sum_a / N.
double adaptive_error(const Color3d& sum, const Color3d& sum_a, std::uint64_t n);

// The pilot's prediction for two_stage: the sample count at which an error e measured after n samples falls
// below 5t, rounded up to a multiple of step, within [min_spp, max_spp].
std::uint32_t predicted_spp(double error, std::uint64_t n, const AdaptiveSettings& settings, std::uint32_t min_spp,
                            std::uint32_t max_spp);

}  // namespace pathlab
