// # bdpt: bidirectional path tracing with multiple importance sampling (Veach 1997, ch. 10)
//
// Per camera sample, one camera subpath and (with probability light_paths) one light subpath (a point and
// a direction drawn from the emitters in proportion to power: triangles and spheres uniform in area with
// cosine-distributed directions, the background uniform in direction from a disk of the scene's radius). Every connection
// strategy (s, t) is evaluated: s = 0 (the camera subpath hits an emitter), s = 1 (a luminaire sample from
// a camera vertex, as the ladder's L ray), t = 1 (light tracing: a light vertex joined to the pinhole and
// splatted to the pixel it projects to) and the inner connections, each weighted by the balance or power
// heuristic over all strategies that could have made the same path (bdpt.h). Delta vertices (mirrors)
// are never connected, which is what lets s >= 2 and light tracing reach the caustics a mirror throws.
//
// | key             | type                    | default | meaning                                                |
// |-----------------|-------------------------|---------|--------------------------------------------------------|
// | rr, q, q_min, q_max | as the ladder (algorithms/common.h) | | Russian roulette of each subpath; the throughput mode sees the throughput relative to the subpath's first vertex |
// | max_depth       | integer in [1, 10000]   | 10000   | safety cap of each subpath's bounces; each hit is counted (it is bias) |
// | heuristic       | "balance" or "power"    | balance | MIS weighting of the strategies                        |
// | light_sampling  | "area" or "solid_angle" | area    | how the s = 1 strategy samples triangle lights         |
// | light_selection | "uniform", "power" or "bvh" | power | how the s = 1 strategy chooses its light (lights.h); the light subpaths start by power, and the MIS weights take s = 1's light vertex at that density (as pbrt-v4's), which keeps them summing to 1 |
// | light_paths     | number in [0.001, 1]    | 1       | the probability that a camera sample also traces a light subpath; the strategies with s >= 2 are then weighted by their sample count (bdpt_weights.cpp) and divided by it |
// | inner_connections | number in [0.001, 1]  | 1       | the probability that a camera sample with a light subpath also evaluates its inner connections (s >= 2, t >= 2); they are then weighted by their sample count light_paths x inner_connections and divided by it. Light tracing (t = 1) keeps its rate light_paths |
// | connection_rr   | number in [0, 1e6]      | 0       | roulette of connections whose weighted contribution is small: below this value (channel mean, in radiance) a shadow ray is traced with probability contribution / value and its contribution divided by it; 0 traces every one |
// | sds_photons     | number in [0, 64]       | 0       | light subpaths per camera sample for the photon map of the paths no connection samples (bdpt_photons.h); 0: none, and the estimator is unbiased. Otherwise it is consistent, not unbiased, and the samples of a render call share the map (Algorithm::independent_samples) |
// | sds_radius      | number in [1e-6, 1]     | 0.01    | the photon map's radius r_0 as a fraction of the scene's bounding radius, shrunk as n^(-1/6) with the render call's last sample index n |
// | light_edges     | boolean                 | false   | in the pixels that a directly seen emitter's outline crosses and where light tracing lands enough points (bdpt.h, EdgePixels), its light comes from light tracing, (1, 1), instead of the camera ray, (0, 2) |
// | strategy_images | boolean                 | false   | also write each strategy's image for paths of 1 to 4 edges, weighted and unweighted (Veach's figure 10.4) |
//
// The photon map's estimates are not in the strategy images (nor the s = 0 terms it replaces), nor are
// light_edges' (1, 1) terms (nor the (0, 2) terms they replace).
//
// light_edges: for a path of one edge, pinhole to emitter, the camera ray (0, 2) has no variance where the
// emitter covers the whole pixel, and only the pixel's coverage noise, Le^2 c (1 - c) per sample for a
// pixel a fraction c covered, at its outline; light tracing (1, 1) lands about light_paths x (film pixels /
// emitter pixels) points in such a pixel per sample of its own, each pixel's coverage exact in expectation.
// The weights w(0,2) = 1 - e(pixel), w(1,1) = e(pixel), with e the fixed edge-pixel mask, sum to 1 for every
// path, so the estimate stays unbiased; the balance heuristic would instead give (1, 1) nearly all of every
// emitter pixel, the interior ones too, where (0, 2) is exact.
//
// Splats: t = 1 contributions go to the render loop's sink (sample_sink.h), divided like every splat by
// the samples per pixel. Under the point pixel filter the camera ray is a delta in direction, light
// tracing cannot reach it, and the t = 1 strategies are left out (the others' weights still sum to 1).
#include "bdpt.h"

#include <array>
#include <string>

#include "../../sampling.h"
#include "bdpt_photons.h"

namespace pathlab::algorithms {

using bdpt::CameraModel;
using bdpt::Vertex;

namespace {

using bdpt::kMaxDepth;
using bdpt::kMaxVertices;
constexpr int kStrategyEdges = 4;  // strategy images: paths of 1 to 4 edges

// The strategy-image layers: for paths of k = 1..kStrategyEdges edges, s = 0..k (t = k + 1 - s), without
// (1, 1); each weighted, then unweighted. -1: no layer.
int strategy_layer(int s, int t) {
  const int k = s + t - 1;
  if (k < 1 || k > kStrategyEdges || (s == 1 && t == 1)) return -1;
  int index = 0;
  for (int kk = 1; kk < k; ++kk) index += kk == 1 ? 1 : kk + 1;
  index += k == 1 ? 0 : s;
  return 1 + 2 * index;
}

Vertex surface_vertex(const Scene& scene, const SurfaceHit& hit, const Vec3& wo, const Color& beta, float pdf_fwd) {
  return Vertex::surface(hit, scene.material(hit), wo, beta, pdf_fwd);
}

// The BRDF of a surface vertex toward its wo, two-sided: the frame faces wo, and f is zero for wi on the
// other side. Made once for the many directions of a photon-map query.
class VertexBrdf {
 public:
  explicit VertexBrdf(const Vertex& v) : m_frame(face_toward(v.n, v.wo)), m_wo(m_frame.to_local(v.wo)), m_v(v) {}
  // f(wo, wi), and cos wi in cos_wi.
  Color f(const Vec3& wi, float& cos_wi) const {
    const Vec3 wi_local = m_frame.to_local(wi);
    cos_wi = wi_local.z();
    return cos_wi > 0.0f ? bsdf_eval(*m_v.material, m_wo, wi_local) : Color(Color::Zero());
  }

 private:
  Frame m_frame;
  Vec3 m_wo;
  const Vertex& m_v;
};

// f(wo, wi) |cos wi| at a surface vertex.
Color scatter(const Vertex& v, const Vec3& wi) {
  float cos_wi = 0.0f;
  const Color f = VertexBrdf(v).f(wi, cos_wi);
  return f * std::max(cos_wi, 0.0f);
}

}  // namespace

namespace bdpt {

namespace {
// The expected light-tracing points per camera sample in a pixel (light_rate x film pixels x the chance that
// one light subpath starts in the pixel's footprint): lambda = r N pmf min(A_fp, A) / A, with the
// footprint A_fp = (pixel solid angle) d^2 / |cos| = a cos_cam^3 d^2 / |cos_light| (a: the pixel's area on
// the film plane at distance 1). A pixel a fraction c covered has variance Le^2 c (1 - c) per camera ray and
// about Le^2 c / lambda from light tracing, so light tracing is better when lambda > 1 / (1 - c), taken at
// c = 1/2: lambda > 2.
struct LightPoints {
  static constexpr float kMin = 2.0f;
  const Scene& scene;
  float rate;  // light_rate x film pixels
  float operator()(std::uint32_t li, float footprint) const {
    const Light& light = scene.lights()[li];
    if (!(light.area > 0.0f)) return 0.0f;
    return rate * scene.light_power_selection().pmf(li) * std::min(footprint, light.area) / light.area;
  }
};

// The film's (w + 1) x (h + 1) corners, row-major: 0 where a corner's ray does not first hit the front of an
// emitter, else 1 + (whether light tracing is better there, by the footprint of a pixel around the corner).
struct Corners {
  int w = 0;
  std::vector<std::uint8_t> lit;
  std::uint8_t operator()(int x, int y) const {
    return lit[static_cast<std::size_t>(y) * static_cast<std::size_t>(w + 1) + static_cast<std::size_t>(x)];
  }
};

Corners lit_corners(const Scene& scene, const CameraModel& cam, const LightPoints& points, PathCounters& counters) {
  const int w = cam.bounds.width(), h = cam.bounds.height();
  Corners c{w, {}};
  c.lit.reserve(static_cast<std::size_t>(w + 1) * static_cast<std::size_t>(h + 1));
  for (int y = 0; y <= h; ++y)
    for (int x = 0; x <= w; ++x) {
      const Ray ray = cam.raster.ray(static_cast<float>(cam.bounds.x0 + x), static_cast<float>(cam.bounds.y0 + y));
      ++counters.camera_rays;
      const auto hit = scene.intersect(ray);
      std::uint8_t v = 0;
      if (hit && !is_black(scene.emitted(*hit, -ray.d))) {
        v = 1;
        if (const auto li = scene.light_index(*hit)) {
          const float d2 = (hit->p - ray.o).squaredNorm(), cos_cam = ray.d.dot(cam.raster.f);
          const float cos_light = std::abs(hit->ng.dot(ray.d));
          const float footprint =
              cos_light > 0.0f ? cam.raster.pixel_area() * cos_cam * cos_cam * cos_cam * d2 / cos_light : kInf;
          if (points(*li, footprint) > LightPoints::kMin) v = 2;
        }
      }
      c.lit.push_back(v);
    }
  return c;
}

std::size_t pixel_index(const EdgePixels& e, int x, int y) {
  return static_cast<std::size_t>(y) * static_cast<std::size_t>(e.bounds.width()) + static_cast<std::size_t>(x);
}

// An emitter smaller than a pixel can fall between the corners: a pixel that none of its corners sees lit
// and that one of its vertices (a triangle's corners, a sphere's centre) projects into is an edge pixel too
// (occluded or not), the whole emitter in its footprint.
void mark_emitters_between_corners(const Scene& scene, const CameraModel& cam, const LightPoints& points,
                                   const Corners& corner, EdgePixels& e) {
  auto mark = [&](const Vec3& p) {
    const auto px = cam.pixel_of(p);
    if (!px) return;
    const int x = (*px)[0] - cam.bounds.x0, y = (*px)[1] - cam.bounds.y0;
    if (corner(x, y) || corner(x + 1, y) || corner(x, y + 1) || corner(x + 1, y + 1)) return;
    e.edge[pixel_index(e, x, y)] = 1;
  };
  for (std::uint32_t li = 0; li < scene.lights().size(); ++li) {
    const Light& light = scene.lights()[li];
    if (light.kind == Light::Kind::Background || !(points(li, kInf) > LightPoints::kMin)) continue;
    if (light.kind == Light::Kind::Triangle || light.kind == Light::Kind::Quad) {
      mark(light.a);
      mark(light.a + light.e1);
      mark(light.a + light.e2);
      if (light.kind == Light::Kind::Quad) mark(light.a + light.e1 + light.e2);
    } else {
      mark(scene.desc().shapes[light.shape].center);
    }
  }
}
}  // namespace

// Edge pixels: those whose corners are mixed (some see an emitter's front, some not) with light tracing
// better at every lit one (LightPoints), and those an emitter between the corners projects into.
EdgePixels find_edge_pixels(const Scene& scene, const CameraModel& cam, float light_rate, PathCounters& counters) {
  EdgePixels e{cam.bounds, {}};
  const int w = cam.bounds.width(), h = cam.bounds.height();
  if (w <= 0 || h <= 0 || !scene.has_lights()) return e;
  const LightPoints points{scene, light_rate * static_cast<float>(w) * static_cast<float>(h)};
  const Corners corner = lit_corners(scene, cam, points, counters);
  e.edge.resize(static_cast<std::size_t>(w) * static_cast<std::size_t>(h));
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const std::uint8_t c[4] = {corner(x, y), corner(x + 1, y), corner(x, y + 1), corner(x + 1, y + 1)};
      int on = 0, better = 0;
      for (const std::uint8_t v : c) {
        on += v > 0;
        better += v == 2;
      }
      e.edge[pixel_index(e, x, y)] = on > 0 && on < 4 && better == on ? 1 : 0;
    }
  mark_emitters_between_corners(scene, cam, points, corner, e);
  return e;
}

int random_walk(PathContext& ctx, const Roulette& rr, Vertex* v, int n, bool light, bool delta_edges_only = false);

// The camera subpath: the pinhole, the camera ray's hit (or the background it escapes to), then a
// random walk. Returns the vertex count.
int camera_subpath(PathContext& ctx, const Roulette& rr, const CameraModel& cam, const CameraSample& camera,
                   Vertex* z) {
  const Scene& scene = ctx.scene;
  z[0] = Vertex::camera(camera.ray.o, cam.delta);
  const float pdf_dir = cam.pdf(camera.ray.d);
  const auto& hit = camera_hit(ctx, camera);
  if (!hit) {
    if (!scene.background_light()) return 1;
    z[1] = Vertex::background(-camera.ray.d, Color::Ones(), pdf_dir, *scene.background_light());
    return 2;
  }
  z[1] = surface_vertex(scene, *hit, -camera.ray.d, Color::Ones(), 0.0f);
  z[1].pdf_fwd = to_area(pdf_dir, z[0], z[1]);
  return random_walk(ctx, rr, z, 2, /*light=*/false);
}

// The light subpath: a point and direction from the emitters, then a random walk. Returns the count.
int light_subpath(PathContext& ctx, const Roulette& rr, Vertex* y, bool delta_edges_only) {
  const Scene& scene = ctx.scene;
  if (!scene.has_lights()) return 0;
  // The light is chosen with the position sample's first value, which is then rescaled for the position.
  Vec2 u_pos = ctx.sampler.next_2d();
  const Vec2 u_dir = ctx.sampler.next_2d();
  const std::uint32_t li = static_cast<std::uint32_t>(scene.light_power_selection().sample(u_pos.x()));
  const float pmf = scene.light_power_selection().pmf(li);
  const Light& light = scene.lights()[li];
  ++ctx.counters.light_vertices;
  Ray ray;
  Color beta1;
  if (light.kind == Light::Kind::Background) {
    // Direction w toward the sky uniform on the sphere; the ray starts on the disk of radius R facing it.
    const Vec3 w = sample_uniform_sphere(u_dir);
    const float R = scene.radius(), pdf_dir = pmf * kUniformSpherePdf;
    const Frame f(w);
    const float r = R * std::sqrt(u_pos.x()), phi = 2.0f * kPi * u_pos.y();
    ray = Ray{scene.center() + R * w + r * std::cos(phi) * f.s + r * std::sin(phi) * f.t, -w, kInf};
    y[0] = Vertex::background(-w, scene.background() / pdf_dir, pdf_dir, li);
    beta1 = scene.background() * (kPi * R * R / pdf_dir);
  } else {
    Vec3 p, n;
    std::uint32_t prim = light.prim;
    if (light.kind == Light::Kind::Triangle || light.kind == Light::Kind::Quad) {
      const Vec2 b = light.kind == Light::Kind::Triangle ? sample_uniform_triangle(u_pos) : u_pos;
      p = light.a + b.x() * light.e1 + b.y() * light.e2;
      n = light.n;
      if (light.kind == Light::Kind::Quad) prim = b.y() > b.x() ? 1 : 0;  // triangles p0 p1 p2, p0 p2 p3
    } else {
      const ShapeDesc& sphere = scene.desc().shapes[light.shape];
      n = sample_uniform_sphere(u_pos);
      p = sphere.center + sphere.radius * n;
    }
    const float pdf_pos = light.area > 0.0f ? pmf / light.area : 0.0f;
    const Vec3 w_local = sample_cosine_hemisphere(u_dir);
    if (!(pdf_pos > 0.0f) || w_local.z() <= 0.0f) return 0;
    const SurfaceHit at{p, n, 0.0f, light.shape, prim};
    y[0] = Vertex::emitter(p, n, at, light.Le / pdf_pos, pdf_pos, li);
    ray = scene.spawn_ray(at, Frame(n).to_world(w_local));
    beta1 = light.Le * (kPi / pdf_pos);  // Le cos / (p_pos cos / pi)
  }
  ++ctx.counters.light_rays;
  const auto hit = scene.intersect(ray);
  if (!hit) return 1;
  y[1] = surface_vertex(scene, *hit, -ray.d, beta1, 0.0f);
  y[1].pdf_fwd = emission_density(scene, y[0], y[1]);
  ++ctx.counters.light_vertices;
  return random_walk(ctx, rr, y, 2, /*light=*/true, delta_edges_only);
}

// Extends a subpath whose last of n vertices is a surface hit, by BRDF sampling, each vertex after the
// first passing the roulette; sets each new vertex's pdf_fwd and its predecessor's pdf_rev.
// delta_edges_only: it ends at a vertex that is, like its predecessor, not delta.
int random_walk(PathContext& ctx, const Roulette& rr, Vertex* v, int n, bool light, bool delta_edges_only) {
  const Scene& scene = ctx.scene;
  const float scale = 1.0f / std::max(v[n - 1].beta.maxCoeff(), 1e-30f);  // the roulette's relative throughput
  for (int depth = 0; n < kMaxVertices; ++depth) {
    Vertex& cur = v[n - 1];
    if (delta_edges_only && !cur.delta && !v[n - 2].delta) break;
    Color beta = cur.beta;
    if (depth > 0) {
      const auto q = rr.survive(ctx, depth, beta * scale, *cur.material);
      if (!q) break;
      beta /= *q;
    }
    if (!light) ++ctx.counters.bounces;
    const Frame frame(face_toward(cur.n, cur.wo));
    const Vec3 wo_local = frame.to_local(cur.wo);
    const auto bs = bsdf_sample(*cur.material, wo_local, ctx.sampler.next_2d());
    if (!bs) break;
    const Vec3 wi = bs->delta ? unit(frame.to_world(bs->wi)) : frame.to_world(bs->wi);
    const float pdf_fwd = bs->delta ? 1.0f : bs->pdf;
    const float pdf_rev = bs->delta ? 1.0f : bsdf_pdf(*cur.material, bs->wi, wo_local);
    beta = beta * bs->weight;
    const Ray ray = scene.spawn_ray(cur.hit, wi);
    std::optional<SurfaceHit> hit;
    if (light) {
      ++ctx.counters.light_rays;
      hit = scene.intersect(ray);
      if (hit) ++ctx.counters.light_vertices;
    } else {
      hit = trace_indirect(ctx, ray);
    }
    if (!hit) {
      if (light || !scene.background_light()) break;
      v[n] = Vertex::background(-wi, beta, pdf_fwd, *scene.background_light());
      if (n >= 2) v[n - 2].pdf_rev = to_area(pdf_rev, cur, v[n - 2]);
      ++n;
      break;
    }
    v[n] = surface_vertex(scene, *hit, -wi, beta, 0.0f);
    v[n].pdf_fwd = to_area(pdf_fwd, cur, v[n]);
    if (n >= 2) v[n - 2].pdf_rev = to_area(pdf_rev, cur, v[n - 2]);
    ++n;
  }
  return n;
}

}  // namespace bdpt

// What the samples of one render call share: the photon map (sds_photons) and the edge pixels
// (light_edges).
class BdptPass final : public RenderPass {
 public:
  std::unique_ptr<bdpt::PhotonMap> photons;
  std::optional<bdpt::EdgePixels> edges;
};

struct BdptParams {
  Roulette rr;
  Heuristic heuristic = Heuristic::Balance;
  LightStrategy light = {};
  float light_paths = 1.0f;
  float inner_connections = 1.0f;
  float connection_rr = 0.0f;
  float sds_photons = 0.0f;  // 0: no photon map
  float sds_radius = 0.01f;
  bool light_edges = false;
  bool strategy_images = false;
  // The sample count of the inner connections (s >= 2, t >= 2) per camera sample.
  float inner_rate() const { return light_paths * inner_connections; }
  static BdptParams read(JsonReader& r) {
    BdptParams p{Roulette::read(r, kMaxDepth, kMaxDepth), read_heuristic(r), read_light_strategy(r)};
    p.light_paths = static_cast<float>(r.in_range("light_paths", 1.0, 0.001, 1.0));
    p.inner_connections = static_cast<float>(r.in_range("inner_connections", 1.0, 0.001, 1.0));
    p.connection_rr = static_cast<float>(r.in_range("connection_rr", 0.0, 0.0, 1e6));
    p.sds_photons = static_cast<float>(r.in_range("sds_photons", 0.0, 0.0, 64.0));
    p.sds_radius = static_cast<float>(r.in_range("sds_radius", 0.01, 1e-6, 1.0));
    p.light_edges = r.boolean("light_edges", false);
    p.strategy_images = r.boolean("strategy_images", false);
    return p;
  }
  // every_key: also the keys that are left out at their defaults, so that earlier runs keep their
  // fingerprints (Algorithm::parameters).
  json describe(bool every_key = false) const {
    json j = rr.describe();
    j["heuristic"] = to_string(heuristic);
    algorithms::describe(light, j, every_key);
    if (every_key || light_paths < 1.0f) j["light_paths"] = light_paths;
    if (every_key || inner_connections < 1.0f) j["inner_connections"] = inner_connections;
    if (every_key || connection_rr > 0.0f) j["connection_rr"] = connection_rr;
    if (every_key || sds_photons > 0.0f) {
      j["sds_photons"] = sds_photons;
      j["sds_radius"] = sds_radius;
    }
    if (every_key || light_edges) j["light_edges"] = light_edges;
    j["strategy_images"] = strategy_images;
    return j;
  }
};

class Bdpt final : public ParamsAlgorithm<BdptParams> {
 public:
  static constexpr AlgorithmTraits kTraits{.samples_lights = true, .light_tracing = true};
  using ParamsAlgorithm::ParamsAlgorithm;

  std::unique_ptr<RenderPass> prepare(const Scene& scene, const PassSetup& setup,
                                      PathCounters& counters) const override {
    if (!(m_p.sds_photons > 0.0f) && !m_p.light_edges) return nullptr;
    auto pass = std::make_unique<BdptPass>();
    if (m_p.sds_photons > 0.0f)
      pass->photons = bdpt::trace_photons(scene, m_p.rr, setup, m_p.sds_photons, m_p.sds_radius, counters);
    if (m_p.light_edges)
      pass->edges = bdpt::find_edge_pixels(scene, CameraModel(scene, false), m_p.light_paths, counters);
    return pass;
  }
  bool independent_samples() const override { return !(m_p.sds_photons > 0.0f); }

  std::vector<std::string> layers() const override {
    std::vector<std::string> names;
    if (!m_p.strategy_images) return names;
    for (int k = 1; k <= kStrategyEdges; ++k)
      for (int s = 0; s <= k; ++s) {
        const int t = k + 1 - s;
        if (s == 1 && t == 1) continue;
        const std::string base = "k" + std::to_string(k) + "-s" + std::to_string(s) + "-t" + std::to_string(t);
        names.push_back(base);
        names.push_back(base + "-unweighted");
      }
    return names;
  }

  // L = sum over strategies (s, t) of w_{s,t} C_{s,t}: C the strategy's contribution (its path's f / p_{s,t}),
  // w the MIS weight; t = 1 terms are splatted to their pixels. With light_paths = r < 1 the light subpath
  // is traced with probability r, and its strategies (s >= 2) count B / r times (B = 1 if it was traced):
  // E[B / r] = 1, and the weights with sample counts still sum to 1 over each path's strategies. The inner
  // connections (s >= 2, t >= 2) are evaluated with a further probability c (inner_connections), so they
  // count B B' / (r c) times, and their sample count in the weights is r c. Unbiased up to the counted cap
  // hits, without the photon map; with it, the paths of the map (bdpt_photons.h) are its estimate instead
  // of s = 0's.
  Color radiance(const CameraSample& camera, const Scene& scene, Sampler& sampler, PathCounters& counters,
                 SampleSink& sink) const override {
    PathContext ctx{scene, sampler, counters, m_p.light};
    const CameraModel cam(scene, camera.pixel_centre);
    // The subpath arrays: the worker's, kept across its samples.
    Vertex* const z = sink.workspace<Vertex>(2 * kMaxVertices);
    Vertex* const y = z + kMaxVertices;
    const int nz = bdpt::camera_subpath(ctx, m_p.rr, cam, camera, z);
    const bool traced = m_p.light_paths >= 1.0f || sampler.next_1d() < m_p.light_paths;
    const bool inner = traced && (m_p.inner_connections >= 1.0f || sampler.next_1d() < m_p.inner_connections);
    // The strategies run to s = ny light vertices; without a light subpath s = 0 and s = 1 remain (s = 1
    // draws its own light point).
    const int ny = traced ? bdpt::light_subpath(ctx, m_p.rr, y) : (scene.has_lights() ? 1 : 0);
    Color L = Color::Zero();
    // With the photon map (bdpt_photons.h), over the camera prefix z_0..z_{t-1}: delta_edges, every edge
    // has a delta end; inner_non_delta, one of z_1..z_{t-2} is not delta. A prefix with both that ends on
    // an emitter is one of the map's paths (its s = 0 term is left out); the map's estimate is added at the
    // first non-delta vertex of a prefix with delta_edges, the one nearest the camera.
    const auto* pass = dynamic_cast<const BdptPass*>(camera.pass);
    const bdpt::PhotonMap* photons = pass ? pass->photons.get() : nullptr;
    // light_edges: in an edge pixel, (1, 1) replaces (0, 2) (weights 1 and 0 for paths of one edge).
    const bdpt::EdgePixels* edges = pass && pass->edges && !cam.delta ? &*pass->edges : nullptr;
    const bool own_edge = edges && edges->contains(own_pixel(cam, camera));
    const bool light_edge = edges && traced && ny > 0 && y[0].kind == Vertex::Kind::Light && [&] {
      const auto px = cam.pixel_of(y[0].p);
      return px && edges->contains(*px);
    }();
    bool delta_edges = true, inner_non_delta = false;
    for (int t = 1; t <= nz; ++t) {
      if (t >= 2) {
        delta_edges = delta_edges && (z[t - 2].delta || z[t - 1].delta);
        if (t >= 3) inner_non_delta = inner_non_delta || !z[t - 2].delta;
        if (photons && delta_edges && !inner_non_delta && !z[t - 1].delta && z[t - 1].kind == Vertex::Kind::Surface)
          L += merge(*photons, z[t - 1]);
      }
      for (int s = 0; s <= ny; ++s) {
        if (s + t < 2 || (s == 1 && t == 1 && !light_edge) || (t == 1 && cam.delta) || (s >= 2 && t >= 2 && !inner))
          continue;
        // (the background has no (1, 1): a camera ray that escapes keeps its weight 1)
        if (s == 0 && t == 2 && own_edge && z[1].kind == Vertex::Kind::Surface) continue;
        if (s == 0 && photons && delta_edges && inner_non_delta) continue;
        std::array<int, 2> pixel{};
        float weight = 0.0f;
        Color c = connect(ctx, cam, y, s, z, t, pixel, weight);
        if (is_black(c)) continue;
        const Color wc = c * weight;
        if (t == 1)
          sink.add(0, pixel[0], pixel[1], wc);
        else
          L += wc;
        if (const int layer = m_p.strategy_images ? strategy_layer(s, t) : -1; layer > 0) {
          const auto at = t == 1 ? pixel : own_pixel(cam, camera);
          sink.add(static_cast<std::uint32_t>(layer), at[0], at[1], wc);
          sink.add(static_cast<std::uint32_t>(layer + 1), at[0], at[1], c);
        }
      }
    }
    return L;
  }

 private:
  static std::array<int, 2> own_pixel(const CameraModel& cam, const CameraSample& camera) {
    const auto r = cam.raster.project(camera.ray.o + camera.ray.d);
    return {static_cast<int>(std::floor(r->x())), static_cast<int>(std::floor(r->y()))};
  }

  // The photon map's estimate at camera vertex v (bdpt_photons.h).
  static Color merge(const bdpt::PhotonMap& photons, const Vertex& v) {
    const VertexBrdf brdf(v);
    float cos_wi = 0.0f;
    return v.beta * photons.estimate(v.p, v.n, [&](const Vec3& wi) { return brdf.f(wi, cos_wi); });
  }

  // The unweighted contribution C_{s,t} of one strategy (zero when it cannot contribute or is occluded; for
  // s >= 2 divided by its rate), with its MIS weight; for t = 1 also the pixel it lands in.
  //
  // Connection roulette (connection_rr = tau > 0): a connection whose unoccluded weighted contribution
  // has channel mean m < tau traces its shadow ray only with probability q = m / tau, and is divided by q
  // when it does, so E[B V w C / q] = V w C (B the roulette's outcome, V the visibility). It adds the
  // variance V (w C)^2 (1 / q - 1), m (tau - m) in the channel mean, and saves the shadow rays of the
  // smallest terms (Arvo and Kirk 1990's roulette, applied to visibility tests). It is drawn in two
  // stages, first on the unweighted mean M (q1 = min(1, M / tau)), then on the weighted mean of what
  // survived (w M / q1, q2 = min(1, w M / (q1 tau))): q1 q2 = min(1, m / tau) as above, and the MIS
  // weight is computed only for the connections that pass the first.
  Color connect(PathContext& ctx, const CameraModel& cam, Vertex* y, int s, Vertex* z, int t, std::array<int, 2>& pixel,
                float& weight) const {
    const Vertex& pt = z[t - 1];
    Vertex sampled;  // s = 1: the light point drawn from pt
    Vertex* light = s == 1 ? &sampled : y;
    std::optional<Ray> shadow;  // the connection's visibility ray (none for s = 0)
    Color c = s == 0   ? emission(ctx.scene, pt)
              : t == 1 ? light_tracing(ctx.scene, cam, y[s - 1], pt, pixel, shadow)
              : s == 1 ? luminaire_sample(ctx, pt, sampled, shadow)
                       : inner(ctx.scene, y[s - 1], pt, shadow);
    if (is_black(c)) return c;
    if (t == 1)  // light tracing, (1, 1) included: light_paths subpaths per camera sample
      c /= m_p.light_paths;
    else if (s >= 2)
      c /= m_p.inner_rate();
    auto mis = [&] {
      return bdpt::mis_weight(ctx.scene, cam, light, s, z, t, m_p.heuristic, m_p.light_paths, m_p.inner_rate());
    };
    if (shadow && m_p.connection_rr > 0.0f) {
      // Two stages, so that the weight is computed only for connections that pass the first.
      auto roulette = [&](float mean) {
        if (mean >= m_p.connection_rr) return true;
        const float q = mean / m_p.connection_rr;
        if (!(ctx.sampler.next_1d() < q)) return false;
        c /= q;
        return true;
      };
      if (!roulette(c.mean())) return Color::Zero();
      weight = mis();
      if (!roulette((c * weight).mean())) return Color::Zero();
      ++ctx.counters.shadow_rays;
      return ctx.scene.occluded(*shadow) ? Color::Zero() : c;
    }
    if (shadow) {  // otherwise the weight only for a connection that is not occluded
      ++ctx.counters.shadow_rays;
      if (ctx.scene.occluded(*shadow)) return Color::Zero();
    }
    weight = mis();
    return c;
  }

  // The strategies' unweighted, unoccluded contributions C_{s,t}; each sets the visibility ray it needs.
  // (s = 0) The camera subpath's last vertex is on an emitter or is the background.
  static Color emission(const Scene& scene, const Vertex& pt) {
    if (pt.kind == Vertex::Kind::Background) return pt.beta * scene.background();
    if (pt.kind == Vertex::Kind::Surface) return pt.beta * scene.emitted(pt.hit, pt.wo);
    return Color::Zero();
  }

  // (t = 1) The light subpath's last vertex qs seen from the pinhole pt: importance W = pdf of the direction,
  // C = beta_qs f(qs -> pinhole) W / d^2, splatted to the pixel it falls into.
  Color light_tracing(const Scene& scene, const CameraModel& cam, const Vertex& qs, const Vertex& pt,
                      std::array<int, 2>& pixel, std::optional<Ray>& shadow) const {
    if (qs.kind == Vertex::Kind::Background || qs.delta) return Color::Zero();
    const auto px = cam.pixel_of(qs.p);
    if (!px) return Color::Zero();
    pixel = *px;
    const Vec3 to_cam = bdpt::direction(qs, pt);
    const float d2 = (pt.p - qs.p).squaredNorm();
    const float cos_q = qs.n.dot(to_cam);
    const Color f =
        qs.kind == Vertex::Kind::Light ? Color(Color::Constant(cos_q > 0.0f ? cos_q : 0.0f)) : scatter(qs, to_cam);
    shadow = scene.spawn_ray_to(qs.p, qs.n, pt.p, pt.n);
    return qs.beta * f * (cam.pdf_inside(-to_cam) / d2);
  }

  // (s = 1) A luminaire sample from pt (next-event estimation): C = beta_pt f Le / p(light point), and the
  // sampled point becomes the light subpath's only vertex for the MIS weight.
  Color luminaire_sample(PathContext& ctx, const Vertex& pt, Vertex& sampled, std::optional<Ray>& shadow) const {
    if (pt.kind != Vertex::Kind::Surface || pt.delta) return Color::Zero();
    ++ctx.counters.light_samples;
    const auto ls = ctx.scene.sample_light(pt.p, ctx.sampler.next_2d(), m_p.light, face_toward(pt.n, pt.wo));
    if (!ls) return Color::Zero();
    const bool sky = std::isinf(ls->dist);
    sampled = sky ? Vertex::background(-ls->wi, ls->Le / ls->pdf, 0.0f, ls->light)
                  : Vertex::emitter(ls->p, ls->n, Vertex::no_hit(), ls->Le / ls->pdf, 0.0f, ls->light);
    sampled.pdf_fwd = bdpt::light_origin_density(ctx.scene, sampled);
    shadow = ctx.scene.shadow_ray(pt.hit, *ls);
    return pt.beta * scatter(pt, ls->wi) * ls->Le / ls->pdf;
  }

  // (s >= 2, t >= 2) An inner connection of qs and pt: C = beta_qs f_qs G f_pt beta_pt, G = 1 / d^2 here (the
  // cosines are inside scatter()).
  static Color inner(const Scene& scene, const Vertex& qs, const Vertex& pt, std::optional<Ray>& shadow) {
    if (pt.kind != Vertex::Kind::Surface || pt.delta || qs.delta) return Color::Zero();
    const Vec3 d = pt.p - qs.p;
    const float d2 = d.squaredNorm();
    if (!(d2 > 0.0f)) return Color::Zero();
    const Vec3 w = d / std::sqrt(d2);  // from qs toward pt
    shadow = scene.spawn_ray_to(qs.p, qs.n, pt.p, pt.n);
    return qs.beta * scatter(qs, w) * scatter(pt, -w) * pt.beta / d2;
  }
};

PATHLAB_REGISTER_ALGORITHM(Bdpt, "bdpt",
                           "bidirectional path tracing: camera and light subpaths, every connection strategy "
                           "(s, t) combined by MIS, light tracing splatted");

}  // namespace pathlab::algorithms
