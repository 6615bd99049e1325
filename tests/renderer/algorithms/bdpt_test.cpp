// bdpt's pieces on their own (renderer/algorithms/bdpt/bdpt.h): the densities its walks store are those of
// their neighbours, every density integrates to 1 over a closed scene, and the MIS weights of all
// strategies that can make one path sum to 1; then whole renders: the furnace and per-pixel agreement
// with v1.1 on cornell-glossy, veach-mis, cornell-sky and cornell-small-light.
#include "algorithms/bdpt/bdpt.h"

#include <gtest/gtest.h>

#include <fstream>
#include <functional>
#include <iostream>
#include <sstream>

#include "scene_loader.h"
#include "test_util.h"

namespace pathlab {

using algorithms::Heuristic;
using algorithms::PathContext;
using algorithms::Roulette;
using namespace algorithms::bdpt;

namespace {

Scene load(const std::string& name, int resolution) {
  SceneDesc d = load_scene_desc(test::kSourceDir + "/configs/scenes/" + name + ".json");
  d.height = std::max(1, resolution * d.height / d.width);
  d.width = resolution;
  return Scene(std::move(d));
}

Roulette long_walks() {
  Roulette rr;
  rr.mode = Roulette::Mode::Constant;
  rr.q = 0.9;
  rr.max_depth = 50;
  return rr;
}

bool close(float a, float b, float rel) { return std::abs(a - b) <= rel * std::max(std::abs(a), std::abs(b)); }

// Both subpaths of many camera samples, through the algorithm's own walks.
template <typename Visit>
void for_each_subpath(const Scene& scene, int samples, Visit visit) {
  const auto sampler = create_sampler({"independent", json::object()}, {11, 0, 1});
  const CameraModel cam(scene, false);
  const Camera::Raster& raster = cam.raster;
  PathCounters counters;
  PathContext ctx{scene, *sampler, counters};
  std::vector<Vertex> z(kMaxVertices), y(kMaxVertices);
  for (int i = 0; i < samples; ++i) {
    sampler->start_pixel_sample(static_cast<std::uint64_t>(i), 0);
    const Vec2 u = sampler->next_2d();
    const Ray ray =
        raster.ray(u.x() * static_cast<float>(scene.desc().width), u.y() * static_cast<float>(scene.desc().height));
    const CameraSample cs{ray, scene.intersect(ray, true), false};
    const int nz = camera_subpath(ctx, long_walks(), cam, cs, z.data());
    const int ny = light_subpath(ctx, long_walks(), y.data());
    visit(cam, z.data(), nz, y.data(), ny);
  }
}

}  // namespace

// pdf_fwd of vertex i is the density with which vertex i-1 (reached from i-2) samples it; pdf_rev of
// vertex i the density with which i+1 (reached from i+2) samples it: what mis_weight relies on.
TEST(Bdpt, WalksStoreTheDensitiesOfTheirNeighbours) {
  for (const char* name : {"cornell-glossy", "cornell-mirror", "cornell-sky", "veach-mis"}) {
    const Scene scene = load(name, 32);
    int checked = 0, mismatched = 0;
    std::ostringstream first;
    // Densities recomputed from positions differ from the sampled ones by rounding: a ray leaves from
    // an origin offset by offset_scale along the normal, so the direction between the two points differs
    // from the sampled one by ~offset / d, which changes a cosine at either end by that over the cosine;
    // and a glossy lobe's cos^n by n times the cosine's error: ~1e-7 of float rounding plus that of the
    // direction (offset / d, times tan alpha <= 1 in the lobe's core).
    auto check = [&](float stored, float expected, const char* what, int i, const Vertex& cur, const Vertex& other,
                     const Vertex* prev) {
      ++checked;
      float geometric = 0.0f, e = 0.0f;
      if (other.kind != Vertex::Kind::Background && &other != &cur) {
        const Vec3 d = other.p - cur.p;
        const float len = d.norm();
        const float c0 = std::abs(cur.n.dot(d)) / len, c1 = std::abs(other.n.dot(d)) / len;
        e = 8.0f * scene.offset_scale(cur.p) / len;
        geometric = (c0 > 0.0f ? e / c0 : 0.0f) + (c1 > 0.0f ? e / c1 : 0.0f);
      }
      const double n = cur.material && cur.material->kind == MaterialKind::Glossy ? cur.material->exponent : 0.0;
      // wo comes from the previous vertex: its direction's error moves the lobe too.
      const float e_prev = prev && prev->kind != Vertex::Kind::Background
                               ? 8.0f * scene.offset_scale(cur.p) / (prev->p - cur.p).norm()
                               : 0.0f;
      const float tol = 1e-3f + static_cast<float>(n * (1e-6 + e + e_prev)) + geometric;
      if (!close(stored, expected, tol) && mismatched++ < 8)
        first << "\n" << what << " of vertex " << i << ": " << stored << " vs " << expected;
    };
    for_each_subpath(scene, 3000, [&](const CameraModel& cam, Vertex* z, int nz, Vertex* y, int ny) {
      for (Vertex* v : {z, y}) {
        const int n = v == z ? nz : ny;
        if (v == y && n > 0)
          check(v[0].pdf_fwd, light_origin_density(scene, v[0]), "light origin", 0, v[0], v[0], nullptr);
        for (int i = 1; i < n; ++i)
          check(v[i].pdf_fwd, density(scene, cam, i >= 2 ? &v[i - 2] : nullptr, v[i - 1], v[i]), "pdf_fwd", i, v[i - 1],
                v[i], i >= 2 ? &v[i - 2] : nullptr);
        for (int i = 0; i + 2 < n; ++i) {
          if (v == z && i == 0) continue;  // the pinhole is never sampled from the light side
          check(v[i].pdf_rev, density(scene, cam, &v[i + 2], v[i + 1], v[i]), "pdf_rev", i, v[i + 1], v[i], &v[i + 2]);
        }
      }
    });
    EXPECT_GT(checked, 10000) << name;
    EXPECT_EQ(mismatched, 0) << name << " (of " << checked << "): " << first.str();
  }
}

// Each density integrates to 1 over the surfaces of a closed scene (the furnace cube, all of whose faces
// emit): Monte Carlo over the faces, uniform in area, 4 standard errors. A glossy BRDF's integrates to the
// probability that its sampling routine returns a direction (its lobe loses what falls below the
// surface), estimated by drawing from it.
TEST(Bdpt, DensitiesIntegrateToOneOverAClosedScene) {
  for (const bool glossy : {false, true}) {
    SceneDesc d = test::furnace_desc(0.8f, 1.0f, 8);
    if (glossy) d.materials[0] = Material::glossy(Color::Constant(0.2f), Color::Constant(0.6f), 30.0);
    const Scene scene(std::move(d));
    const CameraModel cam(scene, false);
    auto surface_at = [&](const Vec3& p) {  // the cube's point seen from its centre toward p
      const SurfaceHit h = *scene.intersect(Ray{Vec3(0, 0, 0), unit(p), kInf});
      return Vertex{Vertex::Kind::Surface, false, h.p, h.ng, unit(Vec3(0, 0, 0) - h.p), h, Color::Ones(), 1.0f, 1.0f,
                    &scene.material(h),    0};
    };
    const Vertex cur = surface_at(Vec3(0.3f, -1.0f, 0.2f));
    const Vertex prev = surface_at(Vec3(-0.5f, 1.0f, 0.4f)), other = surface_at(Vec3(1.0f, 0.1f, -0.7f));
    Vertex light = cur;
    light.kind = Vertex::Kind::Light;
    light.light = *scene.light_index(cur.hit);
    const Vertex camera{Vertex::Kind::Camera,
                        false,
                        scene.camera().position(),
                        Vec3::Zero(),
                        Vec3::Zero(),
                        cur.hit,
                        Color::Ones(),
                        1.0f,
                        1.0f,
                        nullptr,
                        0};
    const auto sampler = create_sampler({"independent", json::object()}, {5, 0, 1});
    // The probability that the BRDF at cur, reached from `from`, returns a direction.
    auto acceptance = [&](const Vertex& from) {
      const Frame f(face_toward(cur.n, direction(cur, from)));
      constexpr int kDraws = 400000;
      int accepted = 0;
      for (int i = 0; i < kDraws; ++i) {
        sampler->start_pixel_sample(99, static_cast<std::uint32_t>(i));
        accepted += bsdf_sample(*cur.material, f.to_local(direction(cur, from)), sampler->next_2d()).has_value();
      }
      const double p = static_cast<double>(accepted) / kDraws;
      return std::pair{p, std::sqrt(p * (1.0 - p) / kDraws)};
    };
    auto integrate = [&](const std::function<double(const Vertex&)>& f) {
      constexpr int kPerFace = 200000;
      double sum = 0.0, sum2 = 0.0;
      int n = 0;
      for (int face = 0; face < 6; ++face)
        for (int i = 0; i < kPerFace; ++i, ++n) {
          sampler->start_pixel_sample(static_cast<std::uint64_t>(face), static_cast<std::uint32_t>(i));
          const Vec2 u = sampler->next_2d();
          Vec3 p(2.0f * u.x() - 1.0f, 2.0f * u.y() - 1.0f, face % 2 ? 1.0f : -1.0f);
          if (face / 2 == 1) p = Vec3(p.z(), p.x(), p.y());
          if (face / 2 == 2) p = Vec3(p.y(), p.z(), p.x());
          const double v = f(surface_at(p)) * 24.0;  // uniform in the cube's area of 24
          sum += v;
          sum2 += v * v;
        }
      const double m = sum / n;
      return std::pair{m, std::sqrt(std::max(0.0, sum2 / n - m * m) / n)};
    };
    struct Case {
      const char* what;
      std::function<double(const Vertex&)> f;
      std::pair<double, double> expected;
    };
    const Case cases[] = {
        {"BRDF reached from one point", [&](const Vertex& x) { return density(scene, cam, &prev, cur, x); },
         acceptance(prev)},
        {"BRDF reached from another", [&](const Vertex& x) { return density(scene, cam, &other, cur, x); },
         acceptance(other)},
        {"emission", [&](const Vertex& x) { return emission_density(scene, light, x); }, {1.0, 0.0}},
        {"camera", [&](const Vertex& x) { return density(scene, cam, nullptr, camera, x); }, {1.0, 0.0}},
        {"light origin", [&](const Vertex& x) { return light_origin_density(scene, x); }, {1.0, 0.0}},
    };
    for (const Case& c : cases) {
      const auto [m, se] = integrate(c.f);
      const double tol = 4.0 * std::hypot(se, c.expected.second) + 1e-4;
      EXPECT_NEAR(m, c.expected.first, tol) << (glossy ? "glossy " : "diffuse ") << c.what;
    }
  }
}

namespace {

// A path x_0 (on a light) .. x_k (the pinhole), from a camera subpath x_k .. x_1 (BRDF-sampled, so mirror
// vertices reflect exactly) and a light point x_0 (a point of a random emitter, or a background direction).
struct Path {
  std::vector<Vertex> x;  // x[0] light end, x[k] camera
};

Vertex as_light_end(const Scene& scene, const Vertex& x0, bool light_side) {
  Vertex v = x0;
  if (x0.kind == Vertex::Kind::Background) return v;
  if (light_side) {
    v.kind = Vertex::Kind::Light;
    v.light = *scene.light_index(x0.hit);
  }
  return v;
}

// Strategy (s, t) of path x: its subpath arrays with the densities the walks would have stored (the last
// two vertices of each side left as NaN: mis_weight must set them), then its weight.
float strategy_weight(const Scene& scene, const CameraModel& cam, const Path& path, int s, int t, Heuristic h,
                      float light_rate, float inner_rate) {
  const int k = static_cast<int>(path.x.size()) - 1;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  std::vector<Vertex> y(static_cast<std::size_t>(std::max(s, 1))), z(static_cast<std::size_t>(t));
  for (int i = 0; i < s; ++i) y[i] = i == 0 ? as_light_end(scene, path.x[0], true) : path.x[i];
  for (int j = 0; j < t; ++j) z[j] = j == t - 1 && s == 0 ? as_light_end(scene, path.x[0], false) : path.x[k - j];
  for (int i = 0; i < s; ++i) {
    y[i].pdf_fwd = i == 0   ? light_origin_density(scene, y[0])
                   : i == 1 ? emission_density(scene, y[0], y[1])
                            : density(scene, cam, &y[i - 2], y[i - 1], y[i]);
    y[i].pdf_rev = i + 3 <= s ? density(scene, cam, &y[i + 2], y[i + 1], y[i]) : nan;
  }
  for (int j = 1; j < t; ++j) {
    z[j].pdf_fwd = density(scene, cam, j >= 2 ? &z[j - 2] : nullptr, z[j - 1], z[j]);
    z[j].pdf_rev = j + 3 <= t ? density(scene, cam, &z[j + 2], z[j + 1], z[j]) : nan;
  }
  return mis_weight(scene, cam, y.data(), s, z.data(), t, h, light_rate, inner_rate);
}

// The rules, stated here independently of mis_weight: a strategy is usable unless its connection
// touches a delta vertex, joins the pinhole to the background, or is (1, 1).
bool usable(const Path& path, int s, int t) {
  if (s == 0) return true;
  if (s == 1 && t == 1) return false;
  const Vertex& a = path.x[s - 1];
  const Vertex& b = path.x[s];
  if (a.delta || b.delta) return false;
  return !(t == 1 && a.kind == Vertex::Kind::Background);
}

}  // namespace

// For paths of 2 to 6 edges, with and without mirror vertices, ending on area lights and on the
// background: sum over usable strategies of w_{s,t} = 1, for both heuristics.
TEST(Bdpt, MisWeightsOfAllStrategiesOfAPathSumToOne) {
  int with_delta = 0, total = 0;
  for (const char* name : {"cornell-glossy", "cornell-mirror", "cornell-sky", "veach-mis"}) {
    const Scene scene = load(name, 32);
    const auto sampler = create_sampler({"independent", json::object()}, {3, 0, 1});
    for_each_subpath(scene, 1500, [&](const CameraModel& cam, Vertex* z, int nz, Vertex*, int) {
      for (int k = 2; k <= 6; ++k) {
        // x_k .. x_1 from the camera subpath; x_1 must be a non-delta surface to take a light point x_0.
        if (nz < k + 1 || z[k - 1].kind != Vertex::Kind::Surface || z[k - 1].delta) continue;
        bool surfaces = true;
        for (int j = 1; j < k; ++j) surfaces = surfaces && z[j].kind == Vertex::Kind::Surface;
        if (!surfaces) continue;
        Path path;
        path.x.resize(static_cast<std::size_t>(k) + 1);
        for (int j = 0; j < k; ++j) path.x[k - j] = z[j];
        // x_0: the emitter point z[k] if the walk went on to one, else a point of a random light.
        sampler->start_pixel_sample(static_cast<std::uint64_t>(total), 0);
        const auto ls = scene.sample_light(z[k - 1].p, sampler->next_2d());
        if (!ls) continue;
        if (std::isinf(ls->dist)) {
          path.x[0] = Vertex{Vertex::Kind::Background,
                             false,
                             Vec3::Zero(),
                             -ls->wi,
                             Vec3::Zero(),
                             z[k - 1].hit,
                             Color::Ones(),
                             0.0f,
                             0.0f,
                             nullptr,
                             ls->light};
        } else {
          const Light& l = scene.lights()[ls->light];
          const SurfaceHit h{ls->p, ls->n, 0.0f, l.shape, l.prim};
          path.x[0] = Vertex{Vertex::Kind::Surface, false,    ls->p, ls->n, ls->wi, h, Color::Ones(), 0.0f, 0.0f,
                             &scene.material(h),    ls->light};
        }
        // Only paths that carry light have to be weighted consistently: x_0 emits toward x_1, and x_1
        // reflects from x_0 toward x_2 (the camera walk made the rest).
        const Vertex& x1 = path.x[1];
        const Vec3 to_x0 = direction(x1, path.x[0]), to_x2 = unit(path.x[2].p - x1.p);
        if (path.x[0].kind != Vertex::Kind::Background && path.x[0].n.dot(-to_x0) <= 0.0f) continue;
        if (x1.n.dot(to_x0) * x1.n.dot(to_x2) <= 0.0f) continue;
        const Frame f1(face_toward(x1.n, to_x2));
        if (is_black(bsdf_eval(*x1.material, f1.to_local(to_x2), f1.to_local(to_x0)))) continue;
        bool delta = false;
        for (const Vertex& v : path.x) delta = delta || v.delta;
        for (Heuristic h : {Heuristic::Balance, Heuristic::Power})
          for (const auto& [rate, inner] : {std::pair{1.0f, 1.0f}, {0.25f, 0.25f}, {1.0f, 0.2f}, {0.5f, 0.05f}}) {
            double sum = 0.0;
            for (int s = 0; s <= k; ++s)
              if (usable(path, s, k + 1 - s)) sum += strategy_weight(scene, cam, path, s, k + 1 - s, h, rate, inner);
            std::ostringstream ws;
            for (int s = 0; s <= k; ++s)
              ws << " (" << s << "," << k + 1 - s << ")"
                 << (usable(path, s, k + 1 - s) ? strategy_weight(scene, cam, path, s, k + 1 - s, h, rate, inner)
                                                : -1.0f);
            EXPECT_NEAR(sum, 1.0, 1e-4) << name << " k " << k << " light rate " << rate << " inner rate " << inner
                                        << (delta ? " with a mirror" : "") << ws.str();
          }
        ++total;
        with_delta += delta;
      }
    });
  }
  EXPECT_GT(total, 2000);
  EXPECT_GT(with_delta, 100);
}

// The white furnace: Le / (1 - a) within 3 standard errors, for both heuristics and both pixel filters
// (the point filter leaves out light tracing, and the other strategies' weights must still sum to 1), with
// a light subpath per camera sample and (once per heuristic) with one per four on average (light_paths:
// weights with sample counts, the light strategies divided by their rate). Then with the connection
// roulette at a threshold above most connections' contributions, so that most shadow rays are skipped.
TEST(Bdpt, FurnaceGivesLeOverOneMinusA) {
  const Scene scene(test::furnace_desc(0.7f, 0.5f, 8));
  for (const char* heuristic : {"balance", "power"})
    for (const double light_paths : {1.0, 0.25})
      for (const auto filter : {RenderSettings::PixelFilter::Box, RenderSettings::PixelFilter::Point}) {
        const bool balance = std::string(heuristic) == "balance";
        // The thinned light subpaths once per heuristic: balance under the box filter, power under the point.
        if (light_paths < 1.0 && balance != (filter == RenderSettings::PixelFilter::Box)) continue;
        const auto algorithm =
            Algorithms::make("bdpt", {{"heuristic", heuristic}, {"light_paths", light_paths}}, "test");
        Film film = make_film(scene);
        RenderSettings st;
        st.spp = 512;
        st.seed = 4;
        st.filter = filter;
        const RenderStats stats = render(scene, *algorithm, st, film);
        const auto m = test::image_mean(film);
        const bool box = filter == RenderSettings::PixelFilter::Box;
        EXPECT_NEAR(m.mean, 0.5 / 0.3, 3.0 * m.standard_error)
            << heuristic << (box ? " box" : " point") << " light_paths " << light_paths;
        EXPECT_EQ(stats.invalid_samples() + stats.invalid_splats, 0u);
        EXPECT_EQ(film.has_splats(), box);  // no light tracing under the point filter
      }
  // The inner connections thinned on their own (their weights with sample counts light_paths x
  // inner_connections): with every light subpath, and with one per two.
  for (const double light_paths : {1.0, 0.5}) {
    const auto algorithm = Algorithms::make("bdpt", {{"inner_connections", 0.2}, {"light_paths", light_paths}}, "test");
    Film film = make_film(scene);
    RenderSettings st;
    st.spp = 512;
    st.seed = 6;
    const RenderStats stats = render(scene, *algorithm, st, film);
    const auto m = test::image_mean(film);
    EXPECT_NEAR(m.mean, 0.5 / 0.3, 3.0 * m.standard_error) << "inner_connections 0.2, light_paths " << light_paths;
    EXPECT_EQ(stats.invalid_samples() + stats.invalid_splats, 0u);
  }
  for (const double light_paths : {1.0, 0.25}) {
    const auto algorithm = Algorithms::make("bdpt", {{"connection_rr", 0.5}, {"light_paths", light_paths}}, "test");
    const auto plain = Algorithms::make("bdpt", {{"light_paths", light_paths}}, "test");
    Film film = make_film(scene), plain_film = make_film(scene);
    RenderSettings st;
    st.spp = 512;
    st.seed = 5;
    const RenderStats stats = render(scene, *algorithm, st, film);
    const RenderStats plain_stats = render(scene, *plain, st, plain_film);
    const auto m = test::image_mean(film);
    EXPECT_NEAR(m.mean, 0.5 / 0.3, 3.0 * m.standard_error) << "connection_rr 0.5, light_paths " << light_paths;
    EXPECT_EQ(stats.invalid_samples() + stats.invalid_splats, 0u);
    // The roulette skips shadow rays: fewer than 60% of those of the same render without it.
    EXPECT_LT(static_cast<double>(stats.paths.shadow_rays), 0.6 * static_cast<double>(plain_stats.paths.shadow_rays))
        << "light_paths " << light_paths;
  }
}

}  // namespace pathlab

namespace pathlab {

// Per-pixel agreement with v1.1 (test::pixel_z_test, Sidak-corrected alpha = 0.01 over pixels and
// channels, at most 1% of pixels failing), box filter, on the scenes with glossy lobes, sphere lights and
// the background; cornell-box is in agreement_test.cpp with every algorithm. v1.1's glossy caustics are
// heavy-tailed (its 1024-spp images sit below its 16384-spp ones there), so its reference has 16 times
// bdpt's samples.
class BdptAgreementTest : public ::testing::TestWithParam<std::string> {};

TEST_P(BdptAgreementTest, PerPixelZTestAgainstV11) {
  constexpr int kRes = 16;
  SceneDesc d = load_scene_desc(test::kSourceDir + "/configs/scenes/" + GetParam() + ".json");
  d.height = std::max(1, kRes * d.height / d.width);
  d.width = kRes;
  const Scene scene(std::move(d));
  const auto ref = test::render_scene(scene, "v1.1", json::object(), 32768, 1000);
  const auto r = test::render_scene(scene, "bdpt", json::object(), 2048, 7);
  const int pixels = static_cast<int>(r.film.pixel_count());
  const auto z = test::pixel_z_test(r.film, ref.film, test::sidak(0.01, 3.0 * pixels));
  EXPECT_EQ(r.stats.invalid_samples() + r.stats.invalid_splats, 0u);
  EXPECT_LE(z.failed, pixels / 100) << GetParam() << ": " << z.failed << " pixels failed" << z.report;
}

INSTANTIATE_TEST_SUITE_P(Scenes, BdptAgreementTest,
                         ::testing::Values("cornell-glossy", "veach-mis", "cornell-sky", "cornell-small-light"),
                         [](const auto& info) { return test::gtest_name(info.param); });

}  // namespace pathlab

namespace pathlab {

// cornell-mirror, where v1.1 cannot be the reference (its caustics are fireflies): bdpt against a bdpt
// reference of 8 times its samples (seeds apart), per pixel as above. Then v1.1 against the same reference
// outside its firefly-dominated pixels: those that receive more than 10% of their light through a mirror
// (the reference minus a bdpt render with the mirrors made black), where v1.1's samples rarely find the
// light and its variance estimate misses the tail that carries the mean (at 8192 spp its images there sit
// 8-10% low, with relative standard errors below 5%), and those with a relative standard error above 5%.
// Most of the scene is lit through its mirrors, so few pixels remain; they must all agree.
TEST(BdptMirror, AgreesWithItselfAndWithV11OutsideItsFireflies) {
  constexpr int kRes = 16;
  SceneDesc d = load_scene_desc(test::kSourceDir + "/configs/scenes/cornell-mirror.json");
  d.width = d.height = kRes;
  const Scene scene(std::move(d));
  const auto ref = test::render_scene(scene, "bdpt", json::object(), 8192, 1000);
  const auto r = test::render_scene(scene, "bdpt", json::object(), 1024, 7);
  const double alpha = test::sidak(0.01, 3.0 * kRes * kRes);
  const auto z = test::pixel_z_test(r.film, ref.film, alpha);
  EXPECT_LE(z.failed, kRes * kRes / 100) << z.failed << " pixels failed" << z.report;
  // A light subpath for one camera sample in three: the caustics come from the rarer light subpaths.
  const auto thinned = test::render_scene(scene, "bdpt", {{"light_paths", 0.3}}, 2048, 13);
  const auto zt = test::pixel_z_test(thinned.film, ref.film, alpha);
  EXPECT_LE(zt.failed, kRes * kRes / 100) << "light_paths 0.3: " << zt.failed << " pixels failed" << zt.report;
  // The inner connections for one camera sample in ten, light tracing for three in four.
  const auto inner = test::render_scene(scene, "bdpt", {{"light_paths", 0.75}, {"inner_connections", 0.1}}, 2048, 19);
  const auto zi = test::pixel_z_test(inner.film, ref.film, alpha);
  EXPECT_LE(zi.failed, kRes * kRes / 100) << "inner_connections 0.1: " << zi.failed << " pixels failed" << zi.report;
  // The connection roulette, at a threshold near this scene's median pixel value (0.05).
  const auto rouletted = test::render_scene(scene, "bdpt", {{"light_paths", 0.5}, {"connection_rr", 0.05}}, 2048, 17);
  const auto zr = test::pixel_z_test(rouletted.film, ref.film, alpha);
  EXPECT_LE(zr.failed, kRes * kRes / 100) << "connection_rr 0.05: " << zr.failed << " pixels failed" << zr.report;

  SceneDesc black = load_scene_desc(test::kSourceDir + "/configs/scenes/cornell-mirror.json");
  black.width = black.height = kRes;
  for (auto& m : black.materials)
    if (m.is_delta()) m = Material::diffuse(Color::Zero());
  const auto no_mirror = test::render_scene(Scene(std::move(black)), "bdpt", json::object(), 1024, 11);
  const auto v11 = test::render_scene(scene, "v1.1", json::object(), 8192, 9);
  auto calm = [&](std::size_t p) {
    const double m = v11.film.mean(p).mean(), se = std::sqrt(v11.film.variance_of_mean(p).mean());
    const double through_mirrors = ref.film.mean(p).mean() - no_mirror.film.mean(p).mean();
    return !(m > 0.0 && se / m > 0.05) && through_mirrors <= 0.1 * ref.film.mean(p).mean();
  };
  int kept = 0;
  for (std::size_t p = 0; p < v11.film.pixel_count(); ++p) kept += calm(p);
  // Most of this scene is lit through its mirrors: 18 of the 256 pixels are not.
  EXPECT_GE(kept, 16) << "too few pixels outside v1.1's fireflies to compare";
  const auto zv = test::pixel_z_test(v11.film, ref.film, alpha, calm);
  EXPECT_EQ(zv.failed, 0) << zv.failed << " of " << kept << " pixels failed" << zv.report;
  std::cout << "v1.1 against the bdpt reference: " << zv.failed << " of " << kept
            << " pixels outside its fireflies failed\n";
}

}  // namespace pathlab

namespace pathlab {

// light_edges: in the pixels that a directly seen light's outline crosses, light tracing (1, 1) replaces the
// camera ray (0, 2). The edge mask is the corner-ray test (one ray per film corner); the renders with it agree
// with v1.1 per pixel (at most 1% failing over the image, none of the edge pixels at Sidak alpha = 0.01 over
// them), and the edge pixels' summed variance of the mean (independent sampler, so that it is the variance of
// the mean) falls to less than half of the same render's without it (measured: 0.011 on cornell-box, 6e-5 on
// cornell-small-light, whose light lies inside 2 pixels).
TEST(BdptLightEdgesAgreement, AgreeWithV11AndLowerTheEdgePixelsVariance) {
  constexpr int kRes = 16;
  // Also a sphere light against the sky, whose outline pixels mix the two: the background, which has no
  // (1, 1) strategy, keeps its camera ray there.
  const json sky = {{"camera", {{"position", {0, 1, -4}}, {"look_at", {0, 1, 0}}, {"fov_y", 40}}},
                    {"film", {{"width", 16}, {"height", 16}}},
                    {"background", {0.5, 0.5, 0.5}},
                    {"materials", {{"white", {{"type", "diffuse"}, {"albedo", {0.7, 0.7, 0.7}}}}}},
                    {"shapes",
                     {{{"type", "sphere"},
                       {"name", "light"},
                       {"material", "white"},
                       {"emission", {8, 8, 8}},
                       {"center", {0.3, 1.2, 0}},
                       {"radius", 0.45}},
                      {{"type", "quad"},
                       {"name", "floor"},
                       {"material", "white"},
                       {"vertices", {{-3, 0, -3}, {-3, 0, 3}, {3, 0, 3}, {3, 0, -3}}}}}}};
  const auto dir = test::scratch_dir("bdpt_light_edges");
  std::ofstream(dir / "sphere-sky.json") << sky.dump();
  for (const std::string name : {"cornell-box", "cornell-small-light", "sphere-sky"}) {
    SceneDesc d = load_scene_desc(name == "sphere-sky" ? (dir / "sphere-sky.json").string()
                                                       : test::kSourceDir + "/configs/scenes/" + name + ".json");
    d.height = std::max(1, kRes * d.height / d.width);
    d.width = kRes;
    const Scene scene(std::move(d));
    PathCounters counters;
    const auto edges =
        algorithms::bdpt::find_edge_pixels(scene, algorithms::bdpt::CameraModel(scene, false), 1.0f, counters);
    EXPECT_EQ(counters.camera_rays, static_cast<std::uint64_t>((kRes + 1) * (scene.desc().height + 1))) << name;
    std::vector<std::size_t> edge_pixels;
    for (std::size_t p = 0; p < edges.edge.size(); ++p)
      if (edges.edge[p]) edge_pixels.push_back(p);
    if (name != "sphere-sky") {
      ASSERT_GT(edge_pixels.size(), 0u) << name;
    }

    const json params = {{"light_edges", true}};
    const auto ref = test::render_scene(scene, "v1.1", json::object(), 32768, 1000);
    const auto on = test::render_scene(scene, "bdpt", params, 2048, 7);
    const auto off = test::render_scene(scene, "bdpt", json::object(), 2048, 7);
    const int pixels = static_cast<int>(on.film.pixel_count());
    const auto z = test::pixel_z_test(on.film, ref.film, test::sidak(0.01, 3.0 * pixels));
    EXPECT_LE(z.failed, pixels / 100) << name << ": " << z.failed << " pixels failed" << z.report;
    const std::function<bool(std::size_t)> is_edge = [&](std::size_t p) { return edges.edge[p] != 0; };
    const auto z_edges = test::pixel_z_test(on.film, ref.film,
                                            test::sidak(0.01, 3.0 * static_cast<double>(edge_pixels.size())), is_edge);
    EXPECT_EQ(z_edges.failed, 0) << name << z_edges.report;
    EXPECT_EQ(on.stats.invalid_samples() + on.stats.invalid_splats, 0u);

    double v_on = 0.0, v_off = 0.0, image_on = 0.0, image_off = 0.0;
    for (std::size_t p = 0; p < on.film.pixel_count(); ++p) {
      image_on += on.film.variance_of_mean(p).mean();
      image_off += off.film.variance_of_mean(p).mean();
      if (edges.edge[p]) {
        v_on += on.film.variance_of_mean(p).mean();
        v_off += off.film.variance_of_mean(p).mean();
      }
    }
    if (name == "sphere-sky") {
      // The sky takes 85% of the light subpaths: light tracing lands fewer than 2 points per camera sample in
      // the outline's pixels, which keep their camera rays (but for a sliver or two), and the image's variance
      // does not grow.
      EXPECT_LE(edge_pixels.size(), 2u) << name;
      EXPECT_LT(image_on, 1.05 * image_off) << name;
    } else {
      EXPECT_LT(v_on, 0.5 * v_off) << name;
    }
    std::cout << name << ": " << edge_pixels.size()
              << " edge pixels; their variance with light_edges / without: " << v_on / v_off << ", the image's "
              << image_on / image_off << "\n";
  }
}

// The same renders at 64 spp are byte-identical for 1 and 2 threads (with the photon map too).
TEST(BdptLightEdges, ThreadCountDoesNotChangeTheImage) {
  SceneDesc d = load_scene_desc(test::kSourceDir + "/configs/scenes/cornell-mirror.json");
  d.width = d.height = 16;
  const Scene scene(std::move(d));
  for (const json& params : {json{{"light_edges", true}}, json{{"light_edges", true}, {"sds_photons", 1.0}}}) {
    const auto one = test::render_scene(scene, "bdpt", params, 64, 5, 1);
    const auto two = test::render_scene(scene, "bdpt", params, 64, 5, 2);
    for (std::size_t p = 0; p < one.film.pixel_count(); ++p)
      ASSERT_TRUE((one.film.mean(p) == two.film.mean(p)).all()) << params.dump() << " pixel " << p;
  }
}

}  // namespace pathlab
