// bdpt's subpaths (bdpt.h): the camera subpath, the light subpath from a point and direction on the emitters,
// and the random walk that extends either by BRDF sampling.
#include "../../sampling.h"
#include "bdpt.h"

namespace pathlab::algorithms::bdpt {

namespace {

Vertex surface_vertex(const Scene& scene, const SurfaceHit& hit, const Vec3& wo, const Color& beta, float pdf_fwd) {
  return Vertex::surface(hit, scene.material(hit), wo, beta, pdf_fwd);
}

int random_walk(PathContext& ctx, const Roulette& rr, Vertex* v, int n, bool light, bool delta_edges_only = false);

}  // namespace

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

// The light subpath: a point and direction from the emitters (LightSet::sample_emission), then a random walk.
// Returns the count.
int light_subpath(PathContext& ctx, const Roulette& rr, Vertex* y, bool delta_edges_only) {
  const Scene& scene = ctx.scene;
  if (!scene.has_lights()) return 0;
  const Vec2 u_pos = ctx.sampler.next_2d();
  const Vec2 u_dir = ctx.sampler.next_2d();
  ++ctx.counters.light_vertices;
  const std::optional<EmittedRay> e = scene.sample_emission(u_pos, u_dir);
  if (!e) return 0;
  const Light& light = scene.lights()[e->light];
  Ray ray;
  Color beta1;
  if (light.kind == Light::Kind::Background) {
    // From the disk of radius R facing the sky direction w, toward the scene; pdf is the direction's density.
    const float R = scene.radius();
    ray = Ray{e->p, -e->w, kInf};
    y[0] = Vertex::background(-e->w, scene.background() / e->pdf, e->pdf, e->light);
    beta1 = scene.background() * (kPi * R * R / e->pdf);
  } else {
    const SurfaceHit at{e->p, e->n, 0.0f, light.shape, e->prim};
    y[0] = Vertex::emitter(e->p, e->n, at, light.Le / e->pdf, e->pdf, e->light);
    ray = scene.spawn_ray(at, e->w);
    beta1 = light.Le * (kPi / e->pdf);  // Le cos / (p_pos cos / pi)
  }
  ++ctx.counters.light_rays;
  const auto hit = scene.intersect(ray);
  if (!hit) return 1;
  y[1] = surface_vertex(scene, *hit, -ray.d, beta1, 0.0f);
  y[1].pdf_fwd = emission_density(scene, y[0], y[1]);
  ++ctx.counters.light_vertices;
  return random_walk(ctx, rr, y, 2, /*light=*/true, delta_edges_only);
}

namespace {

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

}  // namespace

}  // namespace pathlab::algorithms::bdpt
