// Adaptive sampling's render call (adaptive.h): render calls of one step each for the open pixels (cycles), or
// a pilot and then one call with each pixel's count (two_stage).
#include <algorithm>
#include <vector>

#include "render_parts.h"
#include "rng.h"

namespace pathlab {

namespace {

// Each pixel's largest value over its 3 x 3 block (the reopening of unconverged pixels' neighbours: of marks,
// the pixels within one pixel of a marked one; of counts, the largest count around).
template <typename T>
std::vector<T> block_max(const std::vector<T>& values, int w, int h) {
  std::vector<T> out(values.size(), T{});
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      T n{};
      for (int v = std::max(0, y - 1); v <= std::min(h - 1, y + 1); ++v)
        for (int u = std::max(0, x - 1); u <= std::min(w - 1, x + 1); ++u)
          n = std::max(n, values[static_cast<std::size_t>(v) * w + u]);
      out[static_cast<std::size_t>(y) * w + x] = n;
    }
  return out;
}

// The salt of two_stage's pilot seed: its samples are those of another render, independent of the image's.
constexpr std::uint64_t kPilotSalt = 0x70696c6f74ull;  // "pilot"

// What one adaptive render did: each pixel's samples, the checks it made, the pilot's samples (two_stage).
struct AdaptiveRun {
  std::vector<std::uint32_t> rendered;
  int checks = 0;
  std::uint64_t pilot_samples = 0;
};

// two_stage: a pilot of min_spp samples from another seed decides each pixel's count (the largest of its 3 x 3
// block's predictions) and is discarded; then one call renders every pixel's count.
AdaptiveRun two_stage(const Scene& scene, const Algorithm& algorithm, const RenderSettings& st, RenderSettings call,
                      std::vector<std::uint32_t>& counts, Film& film, RenderStats& total) {
  const AdaptiveSettings& a = st.adaptive;
  const std::uint32_t max_spp = st.spp, min_spp = effective_min_spp(a, max_spp);
  const int w = film.width(), h = film.height();
  Film pilot(w, h);
  pilot.track_class_a();
  RenderSettings p = call;
  p.pixel_spp = nullptr;
  p.seed = hash_key(st.seed, kPilotSalt);
  p.spp = min_spp;
  p.progress = nullptr;
  RenderStats pilot_stats;
  detail::render_samples(scene, algorithm, p, PassSetup{}, pilot, pilot_stats);
  std::vector<std::uint32_t> want(film.pixel_count());
  for (std::size_t q = 0; q < want.size(); ++q)
    want[q] = predicted_spp(adaptive_error(pilot.sum(q), pilot.sum_class_a(q), pilot.count(q)), pilot.count(q), a,
                            min_spp, max_spp);
  counts = block_max(want, w, h);  // the reopening rule: a pixel takes the largest count of its 3 x 3 block
  detail::render_samples(scene, algorithm, call, PassSetup{}, film, total);
  total.merge(pilot_stats);
  return {counts, 0, pilot_stats.samples};
}

// cycles (Cycles' criterion): calls of one step each for the open pixels; after each, a pixel whose error
// estimate is not below the limit stays open and reopens its 3 x 3 block.
AdaptiveRun cycles(const Scene& scene, const Algorithm& algorithm, const RenderSettings& st, RenderSettings call,
                   std::vector<std::uint32_t>& counts, Film& film, RenderStats& total) {
  const AdaptiveSettings& a = st.adaptive;
  const std::uint32_t max_spp = st.spp, min_spp = effective_min_spp(a, max_spp);
  const std::size_t pixels = film.pixel_count();
  const double limit = 5.0 * a.threshold;
  AdaptiveRun run{std::vector<std::uint32_t>(pixels, 0)};
  film.track_class_a();
  std::vector<std::uint8_t> open(pixels, 1);
  std::uint32_t done = 0;
  while (done < max_spp) {
    // The next check: after n samples, n the smallest multiple of the step above done and at least min_spp
    // (itself a multiple of the step, or max_spp).
    const std::uint32_t next = std::min(max_spp, std::max(min_spp, (done / a.step + 1) * a.step));
    for (std::size_t q = 0; q < pixels; ++q) {
      counts[q] = open[q] ? next - done : 0;
      run.rendered[q] += counts[q];
    }
    call.first_sample = done;
    call.spp = next - done;
    if (st.progress)
      call.progress = [&, done, next](double f) { st.progress((done + f * (next - done)) / double(max_spp)); };
    detail::render_samples(scene, algorithm, call, PassSetup{}, film, total);
    done = next;
    if (done >= max_spp) break;
    ++run.checks;
    std::vector<std::uint8_t> unconverged(pixels, 0);
    bool any = false;
    for (std::size_t q = 0; q < pixels; ++q) {
      unconverged[q] = open[q] && !(adaptive_error(film.sum(q), film.sum_class_a(q), film.count(q)) < limit);
      any = any || unconverged[q];
    }
    if (!any) break;
    open = block_max(unconverged, film.width(), film.height());
  }
  return run;
}

}  // namespace

namespace detail {

void render_adaptive(const Scene& scene, const Algorithm& algorithm, const RenderSettings& st, Film& film,
                     RenderStats& total) {
  const AdaptiveSettings& a = st.adaptive;
  const std::size_t pixels = film.pixel_count();
  std::vector<std::uint32_t> counts(pixels, 0);
  RenderSettings call = st;
  call.adaptive = {};
  call.pixel_spp = &counts;
  const AdaptiveRun run = a.mode == AdaptiveSettings::Mode::TwoStage
                              ? two_stage(scene, algorithm, st, call, counts, film, total)
                              : cycles(scene, algorithm, st, call, counts, film, total);
  json info = a.describe(st.spp);
  std::uint64_t sum = 0;
  for (std::uint32_t n : run.rendered) sum += n;
  const auto [lo, hi] = std::minmax_element(run.rendered.begin(), run.rendered.end());
  info["checks"] = run.checks;
  info["pilot_samples"] = run.pilot_samples;
  info["spp"] = {{"min", pixels ? *lo : 0u},
                 {"mean", pixels ? static_cast<double>(sum) / static_cast<double>(pixels) : 0.0},
                 {"max", pixels ? *hi : 0u}};
  total.adaptive = info;
}

}  // namespace detail

}  // namespace pathlab
