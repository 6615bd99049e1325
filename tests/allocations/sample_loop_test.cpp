// No allocation in the sample loop, checked rather than claimed: this binary
// replaces the global operator new with one that counts, and a render's count of heap allocations must
// not depend on its sample count. Its own executable, so the counting new serves only this test.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdint>
#include <cstdlib>
#include <new>

#include "render.h"
#include "scene_loader.h"

namespace {
std::atomic<std::uint64_t> allocations{0};

void* counted_alloc(std::size_t n) {
  allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
}  // namespace

void* operator new(std::size_t n) { return counted_alloc(n); }
void* operator new[](std::size_t n) { return counted_alloc(n); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }

namespace pathlab {

// Allocations made by one render of `spp` samples per pixel (the film is made before counting).
std::uint64_t allocations_of_render(const Scene& scene, const Algorithm& integ, const std::string& sampler,
                                    std::uint32_t spp, int threads) {
  Film film = make_film(scene);
  RenderSettings st;
  st.sampler.name = sampler;
  st.spp = spp;
  st.threads = threads;
  st.seed = 3;
  const std::uint64_t before = allocations.load();
  const RenderStats stats = render(scene, integ, st, film);
  const std::uint64_t made = allocations.load() - before;
  EXPECT_EQ(stats.samples, static_cast<std::uint64_t>(spp) * film.pixel_count());
  return made;
}

// 16 x 16 pixels at 4 and at 64 spp (16 times the samples, bounces and rays): the same count for every
// algorithm with every sampler on the box and on Veach's scene (sphere lights, glossy plates), on one
// thread and on two; the samplers are made per tile, before its sample loop. (An
// allocation per v1.1 bounce, put in to try the test, turned 1860 allocations into 31025.)
TEST(Allocations, NoneInTheSampleLoop) {
  for (const char* file : {"cornell-box.json", "veach-mis.json"}) {
    SceneDesc d = load_scene_desc(std::string(PATHLAB_SOURCE_DIR) + "/configs/scenes/" + file);
    d.width = d.height = 16;
    d.crop = {0.0f, 1.0f, 0.0f, 1.0f};
    const Scene scene(std::move(d));
    for (const auto& [name, info] : Algorithms::entries()) {
      // A learning algorithm gets a fixed number of iterations, 3: then 4 spp render as 1, 1, 2 and 64 as
      // 1, 1, 62, with the same recorded iterations and trees, and differ only in the last iteration's
      // samples (which record nothing).
      json params = probe_params(info.traits);
      if (info.traits.learns) params["max_iterations"] = 3;
      const auto integ = Algorithms::make(name, params, "test");
      for (const auto& sampler : Samplers::names())
        for (int threads : {1, 2}) {
          allocations_of_render(scene, *integ, sampler, 1, threads);  // warm-up: first-use allocations of the pool
          const std::uint64_t few = allocations_of_render(scene, *integ, sampler, 4, threads);
          const std::uint64_t many = allocations_of_render(scene, *integ, sampler, 64, threads);
          EXPECT_EQ(few, many) << file << " " << name << " " << sampler << " threads " << threads;
          EXPECT_LT(many, 16u * 16u) << file << " " << name;  // fewer than one per pixel: per-render records only
        }
    }
  }
}

}  // namespace pathlab
