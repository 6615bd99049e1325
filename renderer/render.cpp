#include "render.h"

#include <oneapi/tbb/global_control.h>
#include <oneapi/tbb/parallel_for.h>
#include <oneapi/tbb/task_arena.h>
#include <pmmintrin.h>
#include <xmmintrin.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <ctime>
#include <map>
#include <mutex>
#include <stdexcept>
#include <tuple>

#include "render_parts.h"
#include "rng.h"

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

// A tile's splats (sample_sink.h) in film-sized buffers, one per layer (0: the image), taken from a
// pool on the tile's first splat and merged into the films in tile order (SplatMerger), so the sums
// run in the same order for any thread count.
struct TileSplats {
  struct Layer {
    std::vector<Color3d> sum, sum_sq;
    std::size_t lo = SIZE_MAX, hi = 0;  // the touched pixel range
  };
  std::vector<Layer> layers;
  TileSplats(std::size_t pixels, std::size_t n_layers) : layers(n_layers) {
    for (auto& l : layers) {
      l.sum.assign(pixels, Color3d::Zero());
      l.sum_sq.assign(pixels, Color3d::Zero());
    }
  }
  void add(std::size_t layer, std::size_t pixel, const Color3d& v) {
    Layer& l = layers[layer];
    l.sum[pixel] += v;
    l.sum_sq[pixel] += v * v;
    l.lo = std::min(l.lo, pixel);
    l.hi = std::max(l.hi, pixel + 1);
  }
};

class SplatMerger {
 public:
  SplatMerger(Film& film, std::vector<Film>* layers, std::size_t n_layers)
      : m_film(film), m_layers(layers), m_n_layers(n_layers) {}
  std::size_t layers() const { return m_n_layers; }
  TileSplats* acquire() {
    std::lock_guard lock(m_mutex);
    if (m_free.empty()) {
      m_all.push_back(std::make_unique<TileSplats>(m_film.pixel_count(), m_n_layers));
      return m_all.back().get();
    }
    TileSplats* t = m_free.back();
    m_free.pop_back();
    return t;
  }
  // Tile `tile` is done (buf null when it splatted nothing): merges every finished tile from the next
  // one in order on, and returns their buffers, cleared, to the pool.
  void finish(int tile, TileSplats* buf) {
    std::lock_guard lock(m_mutex);
    m_pending[tile] = buf;
    for (auto it = m_pending.find(m_next); it != m_pending.end(); it = m_pending.find(m_next)) {
      if (TileSplats* b = it->second) {
        for (std::size_t k = 0; k < b->layers.size(); ++k) {
          TileSplats::Layer& l = b->layers[k];
          Film& target = k == 0 ? m_film : (*m_layers)[k - 1];
          for (std::size_t p = l.lo; p < l.hi; ++p) {
            target.add_splats(p, l.sum[p], l.sum_sq[p]);
            l.sum[p] = l.sum_sq[p] = Color3d::Zero();
          }
          l.lo = SIZE_MAX;
          l.hi = 0;
        }
        m_free.push_back(b);
      }
      m_pending.erase(it);
      ++m_next;
    }
  }

 private:
  Film& m_film;
  std::vector<Film>* m_layers;
  std::size_t m_n_layers;
  std::mutex m_mutex;
  std::vector<std::unique_ptr<TileSplats>> m_all;
  std::vector<TileSplats*> m_free;
  std::map<int, TileSplats*> m_pending;
  int m_next = 0;
};

// One sample's sink entries: those of the image for its own pixel are folded into its value L; the
// others are summed per (layer, pixel), checked, and added to the tile's buffers.
void deliver_splats(SampleSink& sink, int x, int y, const PixelBounds& b, int film_width, Color& L, TileSplats*& buf,
                    SplatMerger& merger, RenderStats& stats) {
  auto& e = sink.entries();
  if (e.empty()) return;
  std::sort(e.begin(), e.end(), [](const SampleSink::Entry& p, const SampleSink::Entry& q) {
    return std::tie(p.layer, p.y, p.x) < std::tie(q.layer, q.y, q.x);
  });
  for (std::size_t i = 0; i < e.size();) {
    Color v = e[i].value;
    std::size_t j = i + 1;
    for (; j < e.size() && e[j].layer == e[i].layer && e[j].x == e[i].x && e[j].y == e[i].y; ++j) v += e[j].value;
    const SampleSink::Entry& at = e[i];
    i = j;
    if (at.layer == 0 && at.x == x && at.y == y) {
      L += v;
      continue;
    }
    if (at.layer >= merger.layers()) continue;                                 // a layer not asked for
    if (at.x < b.x0 || at.x >= b.x1 || at.y < b.y0 || at.y >= b.y1) continue;  // outside the crop
    if (!is_finite(v) || (v < 0.0f).any()) {
      ++stats.invalid_splats;
      continue;
    }
    if (!buf) buf = merger.acquire();
    const std::size_t p = static_cast<std::size_t>(at.y - b.y0) * film_width + static_cast<std::size_t>(at.x - b.x0);
    buf->add(at.layer, p, v.cast<double>());
  }
  sink.clear();
}

// The render call's pass and the tile's record of it.
struct TilePass {
  const RenderPass* pass;
  TileRecord* record;
};

// Film pixel (fx, fy) is image pixel (fx + b.x0, fy + b.y0); the random stream is keyed by the image
// pixel, so a crop renders exactly the pixels of the full image. The camera rays of a pixel go to Embree
// in packets of Accel::kPacketSize (coherent: they share the origin and nearly the direction); each
// sample then continues on its own from its hit.
TileSplats* render_tile(const Scene& scene, const Algorithm& algorithm, const RenderSettings& st,
                        const Sampler& prototype, TilePass pass, const PixelBounds& b, int x0, int y0, int x1, int y1,
                        Film& film, RenderStats& stats, std::vector<RecordedRay>* rays, SampleSink& sink,
                        SplatMerger& merger) {
  constexpr int kPacket = Accel::kPacketSize;
  const int w = scene.desc().width, h = scene.desc().height;
  const Camera::Raster raster = scene.camera().raster(w, h);
  std::unique_ptr<Sampler> samplers[kPacket];  // one per sample in flight, made once per tile
  for (auto& s : samplers) s = prototype.clone();
  Ray camera_rays[kPacket];
  std::optional<SurfaceHit> hits[kPacket];
  TileSplats* splats = nullptr;
  const bool point_filter = st.filter == RenderSettings::PixelFilter::Point;
  const bool class_a = film.tracks_class_a();
  for (int fy = y0; fy < y1; ++fy) {
    for (int fx = x0; fx < x1; ++fx) {
      const int x = fx + b.x0, y = fy + b.y0;
      const std::size_t image_pixel = static_cast<std::size_t>(y) * w + x;
      const std::size_t pixel = static_cast<std::size_t>(fy) * film.width() + fx;
      const std::uint32_t end = st.first_sample + (st.pixel_spp ? std::min(st.spp, (*st.pixel_spp)[pixel]) : st.spp);
      for (std::uint32_t s0 = st.first_sample; s0 < end; s0 += kPacket) {
        if (st.cancel && st.cancel->load(std::memory_order_relaxed)) return splats;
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
          Color L =
              algorithm.radiance(CameraSample{camera_rays[i], hits[i], point_filter, pass.pass, pass.record, pixel},
                                 scene, *samplers[i], counters, sink);
          deliver_splats(sink, x, y, b, film.width(), L, splats, merger, stats);
          stats.paths.add(counters);
          ++stats.samples;
          ++stats.path_length_histogram[std::min<std::uint64_t>(counters.vertices, RenderStats::kHistogramBins - 1)];
          if (L.isNaN().any())
            ++stats.nan_samples;
          else if (!is_finite(L))
            ++stats.inf_samples;
          else if ((L < 0.0f).any())
            ++stats.negative_samples;
          else {
            film.add(pixel, L);
            if (class_a && sample_is_class_a(s0 + static_cast<std::uint32_t>(i))) film.add_class_a(pixel, L);
          }
        }
      }
    }
  }
  return splats;
}

}  // namespace

Film make_film(const Scene& scene) {
  const PixelBounds b = scene.pixel_bounds();
  return Film(b.width(), b.height());
}

namespace {

// Tiles' records merged into their pass in tile order (as SplatMerger does for splats, so that what the pass
// learns does not depend on the thread count), without a worker ever waiting for another: a finished tile's
// record is published in its tile's slot, and the worker that finds no other merging takes the merge flag and
// merges every published record from the next unmerged tile on. One that finds the flag taken goes back to
// rendering; the holder, after releasing the flag, looks once more at the next slot, so that a record
// published meanwhile is not left behind. Records are made per tile and freed once merged.
class RecordMerger {
 public:
  RecordMerger(RenderPass* pass, int tiles) : m_pass(pass), m_slots(static_cast<std::size_t>(tiles)) {}
  ~RecordMerger() {
    for (auto& slot : m_slots)
      if (TileRecord* r = slot.load(); r != &m_empty) delete r;
  }
  std::unique_ptr<TileRecord> acquire() const { return m_pass ? m_pass->make_tile_record() : nullptr; }
  void finish(int tile, std::unique_ptr<TileRecord> record) {
    if (!m_pass) return;
    m_slots[static_cast<std::size_t>(tile)].store(record ? record.release() : &m_empty);
    for (;;) {
      if (m_merging.exchange(true)) return;  // the holder will take it
      int next = m_next.load(std::memory_order_relaxed);
      for (; next < static_cast<int>(m_slots.size()); ++next) {
        TileRecord* r = m_slots[static_cast<std::size_t>(next)].exchange(nullptr);
        if (!r) break;
        if (r != &m_empty) {
          m_pass->merge(*r);
          delete r;
        }
      }
      m_next.store(next);
      m_merging.store(false);
      if (next >= static_cast<int>(m_slots.size()) || !m_slots[static_cast<std::size_t>(next)].load()) return;
    }
  }

 private:
  struct Empty final : TileRecord {};
  // Sequentially consistent throughout: a record published while the holder releases the flag is seen
  // either by the holder's second look or by the publisher's own attempt at the flag.
  RenderPass* m_pass;
  std::vector<std::atomic<TileRecord*>> m_slots;  // published, not yet merged (&m_empty: a tile without one)
  Empty m_empty;
  std::atomic<bool> m_merging{false};
  std::atomic<int> m_next{0};
};

// After a call's tiles: the cancellation and the splat guard, the splats' normalisation, and the tiles'
// stats and recorded rays in tile order.
void finish_samples(const RenderSettings& st, Film& film, std::uint64_t dropped, const std::vector<RenderStats>& tiles,
                    const PathCounters& pass_counters, std::vector<std::vector<RecordedRay>>& tile_rays,
                    RenderStats& total) {
  if (st.cancel && st.cancel->load()) throw RenderCancelled();
  film.add_splat_spp(st.spp);
  if (st.layers)
    for (auto& l : *st.layers) l.add_splat_spp(st.spp);
  if (dropped) throw std::runtime_error("render: a sample made more than SampleSink::kCapacity splats");
  for (const auto& s : tiles) total.merge(s);
  total.paths.add(pass_counters);
  for (auto& r : tile_rays) st.record_rays->insert(st.record_rays->end(), r.begin(), r.end());
}

// algorithm.prepare() for `setup` in the render's arena (flush to zero on, as in the tiles), the seconds it took
// in *seconds.
std::unique_ptr<RenderPass> prepare_pass(tbb::task_arena& arena, const Scene& scene, const Algorithm& algorithm,
                                         const PassSetup& setup, PathCounters& counters, double* seconds) {
  const auto start = std::chrono::steady_clock::now();
  std::unique_ptr<RenderPass> pass;
  arena.execute([&] {
    enable_flush_to_zero();
    pass = algorithm.prepare(scene, setup, counters);
  });
  if (seconds) *seconds = seconds_since(start);
  return pass;
}

}  // namespace

namespace detail {

// One call's samples [st.first_sample, st.first_sample + st.spp) into `film`, with the pass that
// algorithm.prepare() builds for `setup` (returned, every tile's record merged into it; the seconds
// prepare() took in *prepare_seconds).
std::unique_ptr<RenderPass> render_samples(const Scene& scene, const Algorithm& algorithm, const RenderSettings& st,
                                           PassSetup setup, Film& film, RenderStats& total, double* prepare_seconds) {
  const PixelBounds bounds = scene.pixel_bounds();
  const int w = film.width(), h = film.height(), ts = std::max(1, st.tile_size);
  const int tiles_x = (w + ts - 1) / ts, tiles_y = (h + ts - 1) / ts, tiles = tiles_x * tiles_y;
  std::vector<RenderStats> tile_stats(static_cast<std::size_t>(tiles));
  std::vector<std::vector<RecordedRay>> tile_rays(st.record_rays ? static_cast<std::size_t>(tiles) : 0);
  const auto prototype = create_sampler(st.sampler, {st.seed, st.first_sample, st.spp});
  std::atomic<int> done{0};
  std::mutex progress_mutex;
  std::uint64_t dropped = 0;

  const int threads = st.threads > 0 ? st.threads : tbb::this_task_arena::max_concurrency();
  tbb::task_arena arena(threads);
  // Workers take tiles in order from one counter, so a finished tile's splats wait for at most the
  // tiles other workers are still on before they are merged (SplatMerger).
  const std::size_t n_layers = st.layers ? 1 + algorithm.layers().size() : 1;
  if (st.layers) st.layers->assign(n_layers - 1, Film(w, h));
  SplatMerger merger(film, st.layers, n_layers);
  std::atomic<int> next_tile{0};
  PathCounters pass_counters;
  setup = {st.seed,         st.first_sample, st.spp,        film.pixel_count(), static_cast<std::size_t>(w),
           setup.iteration, setup.last,      setup.previous};
  std::unique_ptr<RenderPass> pass = prepare_pass(arena, scene, algorithm, setup, pass_counters, prepare_seconds);
  RecordMerger records(pass.get(), tiles);
  arena.execute([&] {
    tbb::parallel_for(0, threads, 1, [&](int) {
      enable_flush_to_zero();
      SampleSink sink(SampleSink::kCapacity);
      const auto cancelled = [&] { return st.cancel && st.cancel->load(std::memory_order_relaxed); };
      for (int t = next_tile++; t < tiles && !cancelled(); t = next_tile++) {
        const int x0 = (t % tiles_x) * ts, y0 = (t / tiles_x) * ts;
        RenderStats& stats = tile_stats[static_cast<std::size_t>(t)];
        std::unique_ptr<TileRecord> record = records.acquire();
        TileSplats* splats =
            render_tile(scene, algorithm, st, *prototype, {pass.get(), record.get()}, bounds, x0, y0,
                        std::min(x0 + ts, w), std::min(y0 + ts, h), film, stats,
                        st.record_rays ? &tile_rays[static_cast<std::size_t>(t)] : nullptr, sink, merger);
        merger.finish(t, splats);
        records.finish(t, std::move(record));
        const int finished = ++done;
        if (st.progress) {
          std::lock_guard lock(progress_mutex);
          st.progress(static_cast<double>(finished) / tiles);
        }
      }
      if (sink.dropped()) {
        std::lock_guard lock(progress_mutex);
        dropped += sink.dropped();
      }
    });
  });
  finish_samples(st, film, dropped, tile_stats, pass_counters, tile_rays, total);
  return pass;
}

}  // namespace detail

std::uint32_t next_equal_time_pass(std::uint32_t done, double seconds, double budget) {
  constexpr std::uint32_t kMaxSpp = 1u << 24;
  if (done == 0) return 1;
  if (done >= kMaxSpp || !(seconds < budget)) return 0;
  const double fit = std::floor((budget - seconds) / (seconds / done));
  const std::uint32_t next = std::min(done, kMaxSpp - done);
  if (fit >= next) return next;
  return fit >= std::max(1.0, done / 16.0) ? static_cast<std::uint32_t>(fit) : 0;
}

RenderStats render(const Scene& scene, const Algorithm& algorithm, const RenderSettings& st, Film& film) {
  const PixelBounds bounds = scene.pixel_bounds();
  if (film.width() != bounds.width() || film.height() != bounds.height())
    throw std::invalid_argument("render: the film does not match the scene's pixel bounds");
  const bool learns = algorithm.traits().learns;
  if (st.time_budget > 0.0 && !learns)
    throw std::invalid_argument("render: a time budget is for learning algorithms only");
  if (st.adaptive.enabled()) {
    if (learns || algorithm.traits().light_tracing)
      throw std::invalid_argument("render: adaptive sampling is not for a learning or light-tracing algorithm");
    if (st.first_sample != 0) throw std::invalid_argument("render: adaptive sampling starts at sample 0");
    if (st.sampler.name == "stratified")
      throw std::invalid_argument("render: adaptive sampling cannot use the stratified sampler");
  }
  const auto wall0 = std::chrono::steady_clock::now();
  const double cpu0 = process_cpu_seconds();
  // The recursive estimators go as deep as Russian roulette lets them: give workers a deep stack.
  tbb::global_control stack(tbb::global_control::thread_stack_size, 64u << 20);
  RenderStats total;
  if (learns)
    detail::render_iterations(scene, algorithm, st, film, total);
  else if (st.adaptive.enabled())
    detail::render_adaptive(scene, algorithm, st, film, total);
  else
    detail::render_samples(scene, algorithm, st, PassSetup{}, film, total);
  total.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  total.cpu_seconds = process_cpu_seconds() - cpu0;
  return total;
}

}  // namespace pathlab
