#include "common.h"

#include <algorithm>

#include "../sampling.h"

namespace pathlab::algorithms {

ShadingPoint make_shading_point(const Scene& scene, const SurfaceHit& hit, const Vec3& wo) {
  const Vec3 n = face_toward(hit.ng, wo);
  ShadingPoint x{hit, Frame(n), Vec3::Zero(), &scene.material(hit)};
  x.wo_local = x.frame.to_local(wo);
  return x;
}

namespace {
void record(PathContext& ctx, const Ray& r, RecordedRay::Kind kind) {
  if (!ctx.counters.recorder) return;
  ctx.counters.recorder->push_back({{r.o.x(), r.o.y(), r.o.z()}, {r.d.x(), r.d.y(), r.d.z()}, r.tmax, kind});
}
}  // namespace

const std::optional<SurfaceHit>& camera_hit(PathContext& ctx, const CameraSample& camera) {
  record(ctx, camera.ray, RecordedRay::Kind::Camera);
  ++ctx.counters.camera_rays;
  if (camera.hit) ++ctx.counters.vertices;
  return camera.hit;
}

std::optional<SurfaceHit> trace_indirect(PathContext& ctx, const Ray& ray, bool path_vertex) {
  record(ctx, ray, RecordedRay::Kind::Indirect);
  ++ctx.counters.indirect_rays;
  auto hit = ctx.scene.intersect(ray);
  if (hit && path_vertex) ++ctx.counters.vertices;
  return hit;
}

Color emitted_toward(const Scene& scene, const std::optional<SurfaceHit>& hit, const Vec3& d) {
  return hit ? scene.emitted(*hit, -d) : scene.background();
}

std::optional<DirectionSample> sample_brdf(PathContext& ctx, const ShadingPoint& x) {
  const auto bs = bsdf_sample(*x.material, x.wo_local, ctx.sampler.next_2d());
  if (!bs) return std::nullopt;
  // A unit vector in an orthonormal frame stays unit to a few ulps, and each bounce samples afresh, so
  // nothing accumulates; only a delta lobe's direction derives from the previous one (a chain of
  // mirrors), and it is renormalised.
  const Vec3 wi = x.frame.to_world(bs->wi);
  return DirectionSample{bs->delta ? unit(wi) : wi, bs->weight, bs->pdf, bs->delta};
}

std::optional<DirectionSample> sample_projected_solid_angle(PathContext& ctx, const ShadingPoint& x) {
  const Vec3 wi = sample_cosine_hemisphere(ctx.sampler.next_2d());
  if (wi.z() <= 0.0f) return std::nullopt;
  // f cos / (cos / pi) = f pi; a delta lobe has f = 0 off its direction, so it reflects nothing here.
  const Color weight = bsdf_eval(*x.material, x.wo_local, wi) * kPi;
  return DirectionSample{x.frame.to_world(wi), weight, pdf_cosine_hemisphere(wi), false};  // unit: see above
}

std::optional<DirectLightSample> draw_direct_light(PathContext& ctx, const ShadingPoint& x) {
  if (x.material->is_delta()) return std::nullopt;
  const Scene& scene = ctx.scene;
  ++ctx.counters.light_samples;
  const auto ls = scene.sample_light(x.hit.p, ctx.sampler.next_2d(), ctx.light, x.frame.n);
  if (!ls) return std::nullopt;
  const Vec3 wi = x.frame.to_local(ls->wi);
  const Color f = bsdf_eval(*x.material, x.wo_local, wi);
  if (is_black(f) || wi.z() <= 0.0f) return std::nullopt;  // no contribution: no shadow ray
  return DirectLightSample{f * ls->Le * (wi.z() / ls->pdf), ls->pdf, bsdf_pdf(*x.material, x.wo_local, wi), ls->wi,
                           scene.shadow_ray(x.hit, *ls)};
}

bool unoccluded(PathContext& ctx, const DirectLightSample& ls) {
  ++ctx.counters.shadow_rays;
  record(ctx, ls.shadow, RecordedRay::Kind::Shadow);
  return !ctx.scene.occluded(ls.shadow);
}

EmissionFound emission_found(const PathContext& ctx, const ShadingPoint& x, const std::optional<SurfaceHit>& y,
                             const Vec3& wi) {
  const Scene& scene = ctx.scene;
  if (!y) return {scene.background(), scene.background_pdf(ctx.light.selection)};
  const Color Le = scene.emitted(*y, -wi);
  return {Le, is_black(Le) ? 0.0f : scene.light_pdf(x.hit.p, *y, ctx.light, x.frame.n)};
}

Heuristic read_heuristic(JsonReader& r) {
  return r.choice("heuristic", "balance", {"balance", "power"}) == "power" ? Heuristic::Power : Heuristic::Balance;
}

const char* to_string(Heuristic h) { return h == Heuristic::Power ? "power" : "balance"; }

namespace {
// The value of Enum that `name` is among `names` (the enum's values in order); name is one of them.
template <typename Enum, std::size_t N>
Enum named(const std::string& name, const std::array<const char*, N>& names) {
  return static_cast<Enum>(std::find_if(names.begin(), names.end(), [&](const char* n) { return name == n; }) -
                           names.begin());
}
}  // namespace

LightStrategy read_light_strategy(JsonReader& r) {
  LightStrategy s{
      named<LightSampling>(r.choice("light_sampling", "area", {kLightSamplingNames.begin(), kLightSamplingNames.end()}),
                           kLightSamplingNames),
      named<LightSelection>(
          r.choice("light_selection", "power", {kLightSelectionNames.begin(), kLightSelectionNames.end()}),
          kLightSelectionNames)};
  if (s.sampling == LightSampling::Auto)
    s.auto_threshold =
        static_cast<float>(r.in_range("solid_angle_threshold", LightStrategy::kDefaultAutoThreshold, 1e-6, 4.0 * M_PI));
  else if (r.has("solid_angle_threshold"))
    r.fail("solid_angle_threshold", "expected no \"solid_angle_threshold\" unless \"light_sampling\" is \"auto\"");
  return s;
}

// The threshold is described only with auto, so that no other configuration's parameters change.
void describe(const LightStrategy& s, json& j, bool every_key) {
  j["light_sampling"] = to_string(s.sampling);
  if (s.sampling == LightSampling::Auto) j["solid_angle_threshold"] = s.auto_threshold;
  if (every_key || s.selection != LightSelection::Power) j["light_selection"] = to_string(s.selection);
}

Roulette Roulette::read(JsonReader& r, int default_max_depth, int largest_max_depth, bool learnt) {
  Roulette rr;
  std::vector<std::string> modes = {"constant", "throughput", "albedo"};
  if (learnt) modes.insert(modes.end(), {"adrrs", "ears"});
  const std::string mode = r.choice("rr", "throughput", modes);
  rr.mode = mode == "constant" ? Mode::Constant
            : mode == "albedo" ? Mode::Albedo
            : mode == "adrrs"  ? Mode::Adrrs
            : mode == "ears"   ? Mode::Ears
                               : Mode::Throughput;
  rr.q_max = r.in_range("q_max", rr.q_max, 0.0, 1.0, /*hi_open=*/true);
  rr.q_min = r.in_range("q_min", rr.q_min, 1e-6, rr.q_max);
  if (rr.mode == Mode::Constant) {
    rr.q = r.in_range("q", rr.q, 1e-6, 1.0, /*hi_open=*/true);
  } else if (r.has("q")) {
    r.fail("q", "expected no \"q\" unless \"rr\" is \"constant\"");
  }
  rr.max_depth = static_cast<int>(r.integer("max_depth", default_max_depth, 1, largest_max_depth));
  return rr;
}

json Roulette::describe() const {
  json j = {{"rr", mode == Mode::Constant ? "constant"
                   : mode == Mode::Albedo ? "albedo"
                   : mode == Mode::Adrrs  ? "adrrs"
                   : mode == Mode::Ears   ? "ears"
                                          : "throughput"},
            {"max_depth", max_depth}};
  if (mode == Mode::Constant)
    j["q"] = q;
  else {
    j["q_min"] = q_min;
    j["q_max"] = q_max;
  }
  return j;
}

}  // namespace pathlab::algorithms
