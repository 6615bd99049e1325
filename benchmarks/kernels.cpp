// Google Benchmark kernels: the random stream, each sampling routine, BRDF evaluation and sampling,
// light sampling, Embree queries on the Cornell box, one path sample per algorithm, and the checksum that
// verifies a cache entry.
// Run: build/release/benchmarks/pathlab_kernels (CI only checks that it runs, with a tiny min time).
#include <benchmark/benchmark.h>

#include <filesystem>
#include <fstream>
#include <optional>
#include <vector>

#include "accel.h"
#include "algorithm.h"
#include "algorithms/guiding/sd_tree.h"
#include "hash.h"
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
  Rng s(1, 2, 3);
  for (auto _ : state) benchmark::DoNotOptimize(s.next_1d());
}
BENCHMARK(BM_Rng);

// The checksum of a file of Arg MiB (a 512 x 512 reference's raw copy is 6 MiB: 3 float32 channels of the
// mean and of the variance); verifying a cache entry hashes its raw copy, both EXRs and its sidecar.
void BM_FileChecksum(benchmark::State& state) {
  const auto file = std::filesystem::temp_directory_path() / "pathlab_bm_checksum.bin";
  const std::size_t bytes = static_cast<std::size_t>(state.range(0)) << 20;
  {
    std::ofstream out(file, std::ios::binary);
    std::vector<char> block(bytes);
    for (std::size_t i = 0; i < bytes; ++i) block[i] = static_cast<char>(i * 2654435761u >> 13);
    out.write(block.data(), static_cast<std::streamsize>(bytes));
  }
  for (auto _ : state) benchmark::DoNotOptimize(experiments::file_checksum(file));
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * bytes));
  std::filesystem::remove(file);
}
BENCHMARK(BM_FileChecksum)->Arg(6)->Unit(benchmark::kMillisecond);

// Each registered sampler: starting a pixel sample and drawing the pixel 2D plus 12 more dimensions
// (6 pairs and 6 single values, about a three-bounce path of v1.1).
void BM_SamplerSample(benchmark::State& state, const std::string& name) {
  const auto s = create_sampler({name, json::object()}, {1, 0, 64});
  std::uint32_t i = 0;
  for (auto _ : state) {
    s->start_pixel_sample(i / 64, i % 64);
    ++i;
    float acc = s->next_2d().x();
    for (int d = 0; d < 6; ++d) acc += s->next_2d().y() + s->next_1d();
    benchmark::DoNotOptimize(acc);
  }
}

// A warping routine of sampling.h on one stream of uniform 2D samples.
template <auto Warp>
void BM_Warp(benchmark::State& state) {
  Rng s(1, 2, 3);
  for (auto _ : state) benchmark::DoNotOptimize(Warp(s.next_2d()));
}
BENCHMARK_TEMPLATE(BM_Warp, sample_cosine_hemisphere);
BENCHMARK_TEMPLATE(BM_Warp, sample_uniform_sphere);
BENCHMARK_TEMPLATE(BM_Warp, sample_uniform_triangle);

// Light selection: the linear scan up to 16 entries, bisection beyond (arg: number of entries).
void BM_DiscreteDistribution(benchmark::State& state) {
  std::vector<double> w(static_cast<std::size_t>(state.range(0)));
  for (std::size_t i = 0; i < w.size(); ++i) w[i] = 1.0 + static_cast<double>(i % 7);
  const DiscreteDistribution d(w);
  Rng s(1, 2, 3);
  for (auto _ : state) benchmark::DoNotOptimize(d.sample_index(s.next_1d()));
}
BENCHMARK(BM_DiscreteDistribution)->Arg(2)->Arg(16)->Arg(1024);

void BM_PowerCosine(benchmark::State& state) {
  Rng s(1, 2, 3);
  const double n = static_cast<double>(state.range(0));
  for (auto _ : state) benchmark::DoNotOptimize(sample_power_cosine(s.next_2d(), n));
}
BENCHMARK(BM_PowerCosine)->Arg(10)->Arg(100000);

void BM_UniformCone(benchmark::State& state) {
  Rng s(1, 2, 3);
  for (auto _ : state) benchmark::DoNotOptimize(sample_uniform_cone(s.next_2d(), 1e-3));
}
BENCHMARK(BM_UniformCone);

// BRDF sampling and evaluation per material: arg 0 diffuse, 1 glossy (n = 1000).
Material bench_material(std::int64_t kind) {
  return kind == 0 ? Material::diffuse(Color::Constant(0.7f))
                   : Material::glossy(Color::Constant(0.2f), Color::Constant(0.7f), 1000.0);
}
const Vec3 kBenchWo = Vec3(0.3f, 0.1f, 0.9f).normalized();

void BM_BrdfSample(benchmark::State& state) {
  const Material m = bench_material(state.range(0));
  Rng s(1, 2, 3);
  for (auto _ : state) benchmark::DoNotOptimize(bsdf_sample(m, kBenchWo, s.next_2d()));
}
BENCHMARK(BM_BrdfSample)->ArgName("glossy")->Arg(0)->Arg(1);

void BM_BrdfEval(benchmark::State& state) {
  const Material m = bench_material(state.range(0));
  Rng s(1, 2, 3);
  for (auto _ : state) {
    const Vec3 wi = sample_cosine_hemisphere(s.next_2d());
    benchmark::DoNotOptimize(bsdf_eval(m, kBenchWo, wi) + bsdf_pdf(m, kBenchWo, wi));
  }
}
BENCHMARK(BM_BrdfEval)->ArgName("glossy")->Arg(0)->Arg(1);

// The Cornell box's light (one rectangle) from a floor point, by area (0) and by solid angle (1: spherical-
// rectangle sampling); the MIS density of a hit on it is BM_LightPdf.
void BM_LightSample(benchmark::State& state) {
  const Scene& scene = cornell();
  const auto strategy = state.range(0) ? LightSampling::SolidAngle : LightSampling::Area;
  Rng s(1, 2, 3);
  const Vec3 p(278, 0.01f, 279);
  for (auto _ : state) benchmark::DoNotOptimize(scene.sample_light(p, s.next_2d(), strategy));
}
BENCHMARK(BM_LightSample)->ArgName("solid_angle")->Arg(0)->Arg(1);

void BM_LightPdf(benchmark::State& state) {
  const Scene& scene = cornell();
  const auto strategy = state.range(0) ? LightSampling::SolidAngle : LightSampling::Area;
  const Vec3 p(278, 0.01f, 279);
  const auto hit = scene.intersect(Ray{p, Vec3(0, 1, 0), kInf});
  for (auto _ : state) benchmark::DoNotOptimize(scene.light_pdf(p, *hit, strategy));
}
BENCHMARK(BM_LightPdf)->ArgName("solid_angle")->Arg(0)->Arg(1);

// A luminaire sample on cornell-many-lights (64 quads) from a floor point, the light chosen uniformly (0), by
// power (1) or through the light BVH (2); then the density of a hit on a light (what a BRDF ray's MIS weight
// needs: for bvh, the choice's probability recomputed along the tree).
const Scene& many_lights() {
  static const Scene scene(load_scene_desc(PATHLAB_SOURCE_DIR "/configs/scenes/cornell-many-lights.json"));
  return scene;
}
LightSelection bench_selection(std::int64_t k) {
  return k == 0 ? LightSelection::Uniform : k == 1 ? LightSelection::Power : LightSelection::Bvh;
}

void BM_LightSampleManyLights(benchmark::State& state) {
  const Scene& scene = many_lights();
  const LightStrategy strategy(LightSampling::Area, bench_selection(state.range(0)));
  Rng s(1, 2, 3);
  const Vec3 p(278, 0.01f, 279), n(0, 1, 0);
  for (auto _ : state) benchmark::DoNotOptimize(scene.sample_light(p, s.next_2d(), strategy, n));
}
BENCHMARK(BM_LightSampleManyLights)->ArgName("selection")->Arg(0)->Arg(1)->Arg(2);

void BM_LightPdfManyLights(benchmark::State& state) {
  const Scene& scene = many_lights();
  const LightStrategy strategy(LightSampling::Area, bench_selection(state.range(0)));
  const Vec3 p(278, 0.01f, 279), n(0, 1, 0);
  Rng s(1, 2, 3);
  std::optional<SurfaceHit> hit;
  while (!hit || !scene.is_emitter(*hit)) hit = scene.intersect(Ray{p, sample_cosine_hemisphere(s.next_2d()), kInf});
  for (auto _ : state) benchmark::DoNotOptimize(scene.light_pdf(p, *hit, strategy, n));
}
BENCHMARK(BM_LightPdfManyLights)->ArgName("selection")->Arg(0)->Arg(1)->Arg(2);

void BM_EmbreeIntersect(benchmark::State& state) {
  const Scene& scene = cornell();
  Rng s(1, 2, 3);
  const Vec3 o(278, 273, 279);
  for (auto _ : state)
    benchmark::DoNotOptimize(scene.accel().intersect(Ray{o, sample_uniform_sphere(s.next_2d()), kInf}));
}
BENCHMARK(BM_EmbreeIntersect);

// Camera rays of a 64 x 64 image, 8 jittered per pixel, made before timing.
constexpr int kPacketPixels = 64 * 64;
const std::vector<Ray>& camera_rays() {
  static const std::vector<Ray> rays = [] {
    std::vector<Ray> r;
    r.reserve(Accel::kPacketSize * kPacketPixels);
    Rng s(1, 2, 3);
    for (int p = 0; p < kPacketPixels; ++p)
      for (int i = 0; i < Accel::kPacketSize; ++i)
        r.push_back(cornell().camera().generate_ray(static_cast<float>(p % 64) + s.next_1d(),
                                                    static_cast<float>(p / 64) + s.next_1d(), 64, 64));
    return r;
  }();
  return rays;
}

// Those camera rays one at a time (rtcIntersect1, coherent flag); items are rays.
void BM_EmbreeIntersectCamera(benchmark::State& state) {
  const std::vector<Ray>& rays = camera_rays();
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(cornell().accel().intersect(rays[i], /*coherent=*/true));
    i = (i + 1) % rays.size();
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_EmbreeIntersectCamera);

// The same rays a pixel's 8 at a time in one packet (rtcIntersect8), as the render loop traces them;
// items are rays, so items/s compare with BM_EmbreeIntersectCamera's.
void BM_EmbreeIntersectPacket(benchmark::State& state) {
  const std::vector<Ray>& rays = camera_rays();
  std::optional<RayHit> hits[Accel::kPacketSize];
  int p = 0;
  for (auto _ : state) {
    cornell().accel().intersect_packet(rays.data() + Accel::kPacketSize * p, Accel::kPacketSize, hits);
    benchmark::DoNotOptimize(hits);
    p = (p + 1) % kPacketPixels;
  }
  state.SetItemsProcessed(state.iterations() * Accel::kPacketSize);
}
BENCHMARK(BM_EmbreeIntersectPacket);

void BM_EmbreeOccluded(benchmark::State& state) {
  const Scene& scene = cornell();
  Rng s(1, 2, 3);
  const Vec3 o(278, 273, 279);
  for (auto _ : state) benchmark::DoNotOptimize(scene.accel().occluded(o, sample_uniform_sphere(s.next_2d()), 200.0f));
}
BENCHMARK(BM_EmbreeOccluded);

// guided's SD-tree as it is after learning the Cornell box (64 x 64, 64 spp, the default parameters but a
// spatial_threshold of 100, which splits it about as a megapixel render at the default does), and the
// points and directions of that box's first hits.
struct LearntGuide {
  std::unique_ptr<RenderPass> pass;
  const guiding::SDTree* tree = nullptr;
  std::vector<Vec3> points, directions;
};
const LearntGuide& learnt_guide() {
  static const LearntGuide g = [] {
    LearntGuide out;
    const auto algorithm = Algorithms::make("guided", json{{"spatial_threshold", 100}}, "bench");
    Film film = make_film(cornell());
    RenderSettings st;
    st.spp = 64;
    st.last_pass = &out.pass;
    render(cornell(), *algorithm, st, film);
    out.tree = &dynamic_cast<const guiding::GuidePass&>(*out.pass).tree();
    Rng rng(5, 0, 0);
    for (int i = 0; i < 4096; ++i) {
      const Ray ray = cornell().camera().generate_ray(rng.next_1d() * 64, rng.next_1d() * 64, 64, 64);
      if (const auto hit = cornell().intersect(ray)) {
        out.points.push_back(hit->p);
        out.directions.push_back(sample_uniform_sphere(rng.next_2d()));
      }
    }
    return out;
  }();
  return g;
}

// The guide's parts per bounce: the spatial leaf of a point, a direction's square, its density, a sample.
void BM_GuideLeafOf(benchmark::State& state) {
  const auto& g = learnt_guide();
  std::size_t i = 0;
  for (auto _ : state) benchmark::DoNotOptimize(g.tree->leaf_of(g.points[i++ % g.points.size()]));
  state.counters["leaves"] = static_cast<double>(g.tree->leaves());
}
BENCHMARK(BM_GuideLeafOf);

void BM_GuideDirectionToSquare(benchmark::State& state) {
  const auto& g = learnt_guide();
  std::size_t i = 0;
  for (auto _ : state) benchmark::DoNotOptimize(guiding::direction_to_square(g.directions[i++ % g.directions.size()]));
}
BENCHMARK(BM_GuideDirectionToSquare);

void BM_GuidePdf(benchmark::State& state) {
  const auto& g = learnt_guide();
  std::vector<std::uint32_t> leaves;
  for (const Vec3& p : g.points) leaves.push_back(g.tree->leaf_of(p));
  std::size_t i = 0;
  for (auto _ : state) {
    const std::size_t k = i++ % g.points.size();
    benchmark::DoNotOptimize(g.tree->leaf(leaves[k]).sampling.pdf(guiding::direction_to_square(g.directions[k])));
  }
}
BENCHMARK(BM_GuidePdf);

void BM_GuideSample(benchmark::State& state) {
  const auto& g = learnt_guide();
  std::vector<std::uint32_t> leaves;
  for (const Vec3& p : g.points) leaves.push_back(g.tree->leaf_of(p));
  Rng rng(9, 0, 0);
  std::size_t i = 0;
  float pdf = 0.0f;
  for (auto _ : state) {
    const std::size_t k = i++ % g.points.size();
    benchmark::DoNotOptimize(g.tree->leaf(leaves[k]).sampling.sample(rng.next_2d(), &pdf));
  }
}
BENCHMARK(BM_GuideSample);

// One path sample of an algorithm (required parameters at their probe values: v0 capped at 5 bounces).
void BM_PathSample(benchmark::State& state, const std::string& algorithm) {
  const Scene& scene = cornell();
  const auto integ = Algorithms::make(algorithm, probe_params(Algorithms::info(algorithm).traits), "bench");
  const auto s = create_sampler({"independent", json::object()}, {1, 0, 1u << 20});
  std::uint32_t i = 0;
  for (auto _ : state) {
    s->start_pixel_sample(i % 4096, i / 4096);
    ++i;
    PathCounters c;
    const Ray ray = scene.camera().generate_ray(static_cast<float>(i % 64) + 0.5f,
                                                static_cast<float>((i / 64) % 64) + 0.5f, 64, 64);
    benchmark::DoNotOptimize(integ->radiance(ray, scene, *s, c));
  }
}
}  // namespace
}  // namespace pathlab

// The per-algorithm and per-sampler kernels come from the registries.
int main(int argc, char** argv) {
  for (const auto& s : pathlab::Samplers::names())
    benchmark::RegisterBenchmark(("BM_SamplerSample/" + s).c_str(),
                                 [s](benchmark::State& st) { pathlab::BM_SamplerSample(st, s); });
  for (const auto& v : pathlab::Algorithms::names())
    benchmark::RegisterBenchmark(("BM_PathSample/" + v).c_str(),
                                 [v](benchmark::State& st) { pathlab::BM_PathSample(st, v); });
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
