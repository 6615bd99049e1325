// A learning algorithm's render call (AlgorithmTraits::learns): iterations of doubling sample counts, each
// prepared from the one before, their films combined with the algorithm's weights (render.h).
#include <algorithm>
#include <chrono>
#include <memory>

#include "render_parts.h"
#include "stats.h"

namespace pathlab {

namespace {

// The iterations' films combined with the algorithm's weights (Algorithm::iteration_weight): per pixel,
// sum_k w_k I_k / W and sum_k w_k^2 V_k / W^2 with W = sum_k w_k over the iterations that have a valid
// sample there.
class IterationCombiner {
 public:
  explicit IterationCombiner(std::size_t pixels)
      : m_mean(pixels, Color3d::Zero()), m_var(pixels, Color3d::Zero()), m_weight(pixels, 0.0), m_count(pixels, 0) {}
  void add(const Film& f, double weight) {
    if (!(weight > 0.0)) return;
    for (std::size_t p = 0; p < m_mean.size(); ++p) {
      if (!f.count(p)) continue;
      m_mean[p] += weight * f.mean(p);
      m_var[p] += weight * weight * f.variance_of_mean(p);
      m_weight[p] += weight;
      m_count[p] += f.count(p);
    }
  }
  void write(Film& film) const {
    for (std::size_t p = 0; p < m_mean.size(); ++p)
      if (m_weight[p] > 0.0)
        film.set_estimate(p, m_mean[p] / m_weight[p], m_var[p] / (m_weight[p] * m_weight[p]), m_count[p]);
  }

 private:
  std::vector<Color3d> m_mean, m_var;
  std::vector<double> m_weight;
  std::vector<std::uint64_t> m_count;
};

}  // namespace

IterationPlan next_iteration(std::uint32_t done, std::uint32_t spp, int k, int max_iterations) {
  if (done >= spp) return {0, true};
  const std::uint32_t rest = spp - done, next = std::max<std::uint32_t>(done, 1);
  if (k + 1 >= max_iterations || next >= rest || rest - next < 2 * next) return {rest, true};
  return {next, false};
}

IterationPlan next_timed_iteration(std::uint32_t done, double seconds, double budget, int k, int max_iterations,
                                   double seconds_per_spp, double prepare_seconds) {
  constexpr double kMaxSpp = 1u << 24;
  if (done == 0) return {1, false};
  if (!(seconds < budget)) return {0, true};
  const double rate = seconds_per_spp > 0.0 ? seconds_per_spp : seconds / done;
  const double fit = std::min(std::floor((budget - seconds - prepare_seconds) / rate), kMaxSpp - done);
  if (fit < 1.0) return {0, true};
  return next_iteration(done, done + static_cast<std::uint32_t>(fit), k, max_iterations);
}

namespace detail {

// The iterations of a learning algorithm (render.h).
void render_iterations(const Scene& scene, const Algorithm& algorithm, const RenderSettings& st, Film& film,
                       RenderStats& total) {
  const auto t0 = std::chrono::steady_clock::now();
  const bool timed = st.time_budget > 0.0;
  const int max_iterations = algorithm.max_iterations();
  IterationCombiner combined(film.pixel_count());
  std::unique_ptr<RenderPass> pass;
  std::unique_ptr<Film> previous;  // the previous iteration's film, for the next one's weight
  std::uint32_t previous_spp = 0;
  std::uint32_t done = 0;
  double seconds_per_spp = 0.0, prepare = 0.0;  // of the latest iteration: its samples' rate, its preparation
  for (int k = 0;; ++k) {
    const IterationPlan next = timed ? next_timed_iteration(done, seconds_since(t0), st.time_budget, k, max_iterations,
                                                            seconds_per_spp, prepare)
                                     : next_iteration(done, st.spp, k, max_iterations);
    if (next.spp == 0) break;
    RenderSettings it = st;
    it.first_sample = st.first_sample + done;
    it.spp = next.spp;
    if (st.progress && !timed) it.progress = [&](double f) { st.progress((done + f * it.spp) / double(st.spp)); };
    Film iteration(film.width(), film.height());
    RenderStats stats;
    const double start = seconds_since(t0);
    pass = render_samples(scene, algorithm, it, PassSetup{.iteration = k, .last = next.last, .previous = pass.get()},
                          iteration, stats, &prepare);
    done += next.spp;
    stats.wall_seconds = seconds_since(t0) - start;
    seconds_per_spp = std::max(stats.wall_seconds - prepare, 0.0) / next.spp;
    total.merge(stats);
    const double weight = algorithm.iteration_weight(previous.get(), previous_spp, next.spp, next.last);
    total.iterations.push_back({next.spp, stats.wall_seconds, prepare, weight});
    combined.add(iteration, weight);
    if (next.last) break;
    previous = std::make_unique<Film>(std::move(iteration));
    previous_spp = next.spp;
  }
  combined.write(film);
  double sum = 0.0;
  for (const auto& it : total.iterations) sum += it.weight;
  for (auto& it : total.iterations) it.weight = sum > 0.0 ? it.weight / sum : 0.0;
  if (pass) total.pass = pass->describe();
  if (st.last_pass) *st.last_pass = std::move(pass);
}

}  // namespace detail

}  // namespace pathlab
