// Google Benchmark kernels: the random stream, each sampling routine, BRDF evaluation and sampling,
// light sampling, Embree queries on the Cornell box, and one path sample per version.
// Run: build/release/benchmarks/pathlab_kernels (CI only checks that it runs, with a tiny min time).
#include <benchmark/benchmark.h>

#include "integrator.h"
#include "material.h"
#include "render.h"
#include "rng.h"
#include "sampling.h"
#include "scene_loader.h"

namespace pathlab {
namespace {

const Scene& cornell() {
  static const Scene scene = [] {
    SceneDesc d = load_scene_desc(PATHLAB_SOURCE_DIR "/configs/scenes/cornell-box.json");
    d.width = d.height = 64;
    return Scene(std::move(d));
  }();
  return scene;
}

void BM_Rng(benchmark::State& state) {
  Sampler s(1, 2, 3);
  for (auto _ : state) benchmark::DoNotOptimize(s.next_1d());
}
BENCHMARK(BM_Rng);

void BM_SamplerConstruction(benchmark::State& state) {
  std::uint64_t i = 0;
  for (auto _ : state) {
    Sampler s(1, i++, 7);
    benchmark::DoNotOptimize(s.next_u32());
  }
}
BENCHMARK(BM_SamplerConstruction);

void BM_CosineHemisphere(benchmark::State& state) {
  Sampler s(1, 2, 3);
  for (auto _ : state) benchmark::DoNotOptimize(sample_cosine_hemisphere(s.next_2d()));
}
BENCHMARK(BM_CosineHemisphere);

void BM_PowerCosine(benchmark::State& state) {
  Sampler s(1, 2, 3);
  const double n = static_cast<double>(state.range(0));
  for (auto _ : state) benchmark::DoNotOptimize(sample_power_cosine(s.next_2d(), n));
}
BENCHMARK(BM_PowerCosine)->Arg(10)->Arg(100000);

void BM_UniformCone(benchmark::State& state) {
  Sampler s(1, 2, 3);
  for (auto _ : state) benchmark::DoNotOptimize(sample_uniform_cone(s.next_2d(), 1e-3));
}
BENCHMARK(BM_UniformCone);

void BM_BrdfSampleGlossy(benchmark::State& state) {
  const Material m = Material::glossy(Color::Constant(0.2f), Color::Constant(0.7f), 1000.0);
  const Vec3 wo = Vec3(0.3f, 0.1f, 0.9f).normalized();
  Sampler s(1, 2, 3);
  for (auto _ : state) benchmark::DoNotOptimize(bsdf_sample(m, wo, s.next_2d(), s.next_1d()));
}
BENCHMARK(BM_BrdfSampleGlossy);

void BM_BrdfEvalGlossy(benchmark::State& state) {
  const Material m = Material::glossy(Color::Constant(0.2f), Color::Constant(0.7f), 1000.0);
  const Vec3 wo = Vec3(0.3f, 0.1f, 0.9f).normalized();
  Sampler s(1, 2, 3);
  for (auto _ : state) {
    const Vec3 wi = sample_cosine_hemisphere(s.next_2d());
    benchmark::DoNotOptimize(bsdf_eval(m, wo, wi) + bsdf_pdf(m, wo, wi));
  }
}
BENCHMARK(BM_BrdfEvalGlossy);

void BM_LightSample(benchmark::State& state) {
  const Scene& scene = cornell();
  Sampler s(1, 2, 3);
  const Vec3 p(278, 0.01f, 279);
  for (auto _ : state) benchmark::DoNotOptimize(scene.sample_light(p, s.next_1d(), s.next_2d()));
}
BENCHMARK(BM_LightSample);

void BM_EmbreeIntersect(benchmark::State& state) {
  const Scene& scene = cornell();
  Sampler s(1, 2, 3);
  const Vec3 o(278, 273, 279);
  for (auto _ : state) benchmark::DoNotOptimize(scene.accel().intersect(Ray{o, sample_uniform_sphere(s.next_2d()), kInf}));
}
BENCHMARK(BM_EmbreeIntersect);

void BM_EmbreeOccluded(benchmark::State& state) {
  const Scene& scene = cornell();
  Sampler s(1, 2, 3);
  const Vec3 o(278, 273, 279);
  for (auto _ : state) benchmark::DoNotOptimize(scene.accel().occluded(o, sample_uniform_sphere(s.next_2d()), 200.0f));
}
BENCHMARK(BM_EmbreeOccluded);

void BM_PathSample(benchmark::State& state, const char* version) {
  const Scene& scene = cornell();
  const auto integ = Registry::create(version, std::string(version) == "v0" ? json{{"max_depth", 5}} : json::object(), "bench");
  std::uint64_t i = 0;
  for (auto _ : state) {
    Sampler s(1, i % 4096, i / 4096);
    ++i;
    PathCounters c;
    const Ray ray = scene.camera().generate_ray(static_cast<float>(i % 64) + 0.5f, static_cast<float>((i / 64) % 64) + 0.5f, 64, 64);
    benchmark::DoNotOptimize(integ->radiance(ray, scene, s, c));
  }
}
BENCHMARK_CAPTURE(BM_PathSample, v0, "v0");
BENCHMARK_CAPTURE(BM_PathSample, v0_5, "v0.5");
BENCHMARK_CAPTURE(BM_PathSample, v0_75, "v0.75");
BENCHMARK_CAPTURE(BM_PathSample, v1_0, "v1.0");
BENCHMARK_CAPTURE(BM_PathSample, v1_0m, "v1.0m");
BENCHMARK_CAPTURE(BM_PathSample, v1_1, "v1.1");

}  // namespace
}  // namespace pathlab

BENCHMARK_MAIN();
