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
#include "bdpt_strategies.h"

namespace pathlab::algorithms {

using bdpt::CameraModel;
using bdpt::SampleStrategies;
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
    SampleStrategies x;
    x.inner = inner;
    x.light_tracing = !cam.delta;
    x.own_edge = edges && edges->contains(own_pixel(cam, camera));
    x.light_edge = edges && traced && ny > 0 && y[0].kind == Vertex::Kind::Light && [&] {
      const auto px = cam.pixel_of(y[0].p);
      return px && edges->contains(*px);
    }();
    x.photons = photons != nullptr;
    bool delta_edges = true, inner_non_delta = false;
    for (int t = 1; t <= nz; ++t) {
      if (t >= 2) {
        delta_edges = delta_edges && (z[t - 2].delta || z[t - 1].delta);
        if (t >= 3) inner_non_delta = inner_non_delta || !z[t - 2].delta;
        if (photons && delta_edges && !inner_non_delta && !z[t - 1].delta && z[t - 1].kind == Vertex::Kind::Surface)
          L += merge(*photons, z[t - 1]);
      }
      for (int s = 0; s <= ny; ++s) {
        if (!bdpt::evaluates(x, z, s, t, delta_edges && inner_non_delta)) continue;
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
