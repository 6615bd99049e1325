#include "render.h"

#include <oneapi/tbb/blocked_range.h>
#include <oneapi/tbb/global_control.h>
#include <oneapi/tbb/parallel_for.h>
#include <oneapi/tbb/task_arena.h>
#include <pmmintrin.h>
#include <xmmintrin.h>

#include <atomic>
#include <chrono>
#include <ctime>
#include <mutex>
#include <stdexcept>

namespace pathlab {

void enable_flush_to_zero() {
  _MM_SET_FLUSH_ZERO_MODE(_MM_FLUSH_ZERO_ON);
  _MM_SET_DENORMALS_ZERO_MODE(_MM_DENORMALS_ZERO_ON);
}

namespace {

double process_cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

// Film pixel (fx, fy) is image pixel (fx + b.x0, fy + b.y0); the random stream is keyed by the image
// pixel, so a crop renders exactly the pixels of the full image. The camera rays of a pixel go to Embree
// in packets of Accel::kPacketSize (coherent: they share the origin and nearly the direction); each
// sample then continues on its own from its hit.
void render_tile(const Scene& scene, const Integrator& integrator, const RenderSettings& st, const Sampler& prototype,
                 const PixelBounds& b, int x0, int y0, int x1, int y1, Film& film, RenderStats& stats,
                 std::vector<RecordedRay>* rays) {
  constexpr int kPacket = Accel::kPacketSize;
  const int w = scene.desc().width, h = scene.desc().height;
  const Camera::Raster raster = scene.camera().raster(w, h);
  std::unique_ptr<Sampler> samplers[kPacket];  // one per sample in flight, made once per tile
  for (auto& s : samplers) s = prototype.clone();
  Ray camera_rays[kPacket];
  std::optional<SurfaceHit> hits[kPacket];
  const std::uint32_t end = st.first_sample + st.spp;
  for (int fy = y0; fy < y1; ++fy) {
    for (int fx = x0; fx < x1; ++fx) {
      const int x = fx + b.x0, y = fy + b.y0;
      const std::size_t image_pixel = static_cast<std::size_t>(y) * w + x;
      const std::size_t pixel = static_cast<std::size_t>(fy) * film.width() + fx;
      for (std::uint32_t s0 = st.first_sample; s0 < end; s0 += kPacket) {
        const int n = static_cast<int>(std::min<std::uint32_t>(kPacket, end - s0));
        for (int i = 0; i < n; ++i) {
          samplers[i]->start_pixel_sample(image_pixel, s0 + static_cast<std::uint32_t>(i));
          const Vec2 u = samplers[i]->next_2d();  // drawn for both filters, so the streams stay aligned
          const Vec2 jitter = st.filter == RenderSettings::PixelFilter::Box ? u : Vec2(0.5f, 0.5f);
          camera_rays[i] = raster.ray(static_cast<float>(x) + jitter.x(), static_cast<float>(y) + jitter.y());
        }
        scene.intersect_packet(camera_rays, n, hits);
        for (int i = 0; i < n; ++i) {
          PathCounters counters;
          counters.recorder = rays;
          const Color L = integrator.radiance(CameraSample{camera_rays[i], hits[i]}, scene, *samplers[i], counters);
          stats.rays.add(counters);
          ++stats.samples;
          ++stats.path_length_histogram[std::min<std::uint64_t>(counters.vertices, RenderStats::kHistogramBins - 1)];
          if (L.isNaN().any())
            ++stats.nan_samples;
          else if (!is_finite(L))
            ++stats.inf_samples;
          else if ((L < 0.0f).any())
            ++stats.negative_samples;
          else
            film.add(pixel, L);
        }
      }
    }
  }
}

}  // namespace

Film make_film(const Scene& scene) {
  const PixelBounds b = scene.pixel_bounds();
  return Film(b.width(), b.height());
}

RenderStats render(const Scene& scene, const Integrator& integrator, const RenderSettings& st, Film& film) {
  const PixelBounds bounds = scene.pixel_bounds();
  if (film.width() != bounds.width() || film.height() != bounds.height())
    throw std::invalid_argument("render: the film does not match the scene's pixel bounds");
  const auto wall0 = std::chrono::steady_clock::now();
  const double cpu0 = process_cpu_seconds();
  const int w = film.width(), h = film.height(), ts = std::max(1, st.tile_size);
  const int tiles_x = (w + ts - 1) / ts, tiles_y = (h + ts - 1) / ts, tiles = tiles_x * tiles_y;
  std::vector<RenderStats> tile_stats(static_cast<std::size_t>(tiles));
  std::vector<std::vector<RecordedRay>> tile_rays(st.record_rays ? static_cast<std::size_t>(tiles) : 0);
  const auto prototype = SamplerRegistry::create(st.sampler, {st.seed, st.first_sample, st.spp});
  std::atomic<int> done{0};
  std::mutex progress_mutex;

  // The recursive estimators go as deep as Russian roulette lets them: give workers a deep stack.
  tbb::global_control stack(tbb::global_control::thread_stack_size, 64u << 20);
  const int threads = st.threads > 0 ? st.threads : tbb::this_task_arena::max_concurrency();
  tbb::task_arena arena(threads);
  arena.execute([&] {
    tbb::parallel_for(tbb::blocked_range<int>(0, tiles, 1), [&](const tbb::blocked_range<int>& range) {
      enable_flush_to_zero();
      for (int t = range.begin(); t != range.end(); ++t) {
        const int x0 = (t % tiles_x) * ts, y0 = (t / tiles_x) * ts;
        render_tile(scene, integrator, st, *prototype, bounds, x0, y0, std::min(x0 + ts, w), std::min(y0 + ts, h), film,
                    tile_stats[static_cast<std::size_t>(t)],
                    st.record_rays ? &tile_rays[static_cast<std::size_t>(t)] : nullptr);
        const int finished = ++done;
        if (st.progress) {
          std::lock_guard lock(progress_mutex);
          st.progress(static_cast<double>(finished) / tiles);
        }
      }
    });
  });

  RenderStats total;
  for (const auto& s : tile_stats) total.merge(s);
  for (auto& r : tile_rays) st.record_rays->insert(st.record_rays->end(), r.begin(), r.end());
  total.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  total.cpu_seconds = process_cpu_seconds() - cpu0;
  return total;
}

}  // namespace pathlab
