// The pieces of bidirectional path tracing (bdpt.cpp) that tests check on their own: the subpath vertex,
// the densities of sampling one vertex from its neighbour (forward and reverse, in area measure), and
// the MIS weight of one connection strategy (Veach 1997, ch. 10.2).
//
// A path x_0 .. x_k runs from the light (x_0) to the camera (x_k). Strategy (s, t), s + t = k + 1, builds
// it from s light-subpath vertices y_0..y_{s-1} = x_0..x_{s-1} and t camera-subpath vertices
// z_0..z_{t-1} = x_k..x_s, joined by one connection (s = 0: the camera subpath ends on an emitter; t = 1:
// the light vertex is joined to the pinhole and splatted to the pixel it projects to). Its density is
//   p_s(x) = prod_{i<s} p_L(x_i) prod_{i>=s} p_E(x_i),
// p_L the density of x_i sampled from the light side given x_{i-1}, x_{i-2}, p_E from the camera side. Each
// vertex stores the density it was sampled with (pdf_fwd) and the one the other side would have (pdf_rev),
// so p_{s+1} / p_s = p_L(x_s) / p_E(x_s) is a ratio of two stored numbers.
//
// Measures: area at surface points; solid angle for the background at infinity (its "position" is a
// direction), whose neighbour's light-side density is the disk density of the emitted ray times |cos|.
// Delta vertices (mirrors): a mirror's sampled direction is given density 1 in solid angle, converted to
// area like any other. Every strategy that does not connect at a mirror carries exactly one delta factor
// per mirror, once on either side of it, so the factors cancel in every ratio and what remains (the
// Jacobians of the two sides) is the true ratio. Strategies that connect at a mirror have density 0 and
// weight 0.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <vector>

#include "../common.h"
#include "camera_model.h"

namespace pathlab::algorithms::bdpt {

// Each vertex is written whole when it is made (the subpath arrays are the worker's, reused across
// samples: SampleSink::workspace).
struct Vertex {
  enum class Kind : std::uint8_t { Camera, Light, Background, Surface };
  Kind kind;
  bool delta;                // a mirror vertex (or the camera under the point filter): never connected
  Vec3 p;                    // position (the background: unused)
  Vec3 n;                    // unit geometric normal as modelled; zero at the pinhole; the background: the
                             // direction its light travels
  Vec3 wo;                   // Surface: unit direction toward the previous vertex of its subpath
  SurfaceHit hit;            // Surface and surface lights: where rays leave from
  Color beta;                // the subpath's throughput up to and including this vertex
  float pdf_fwd;             // density with which this vertex was sampled from its subpath's side
  float pdf_rev;             // density the other side would have for it
  const Material* material;  // Surface
  std::uint32_t light;       // Light, Background: the light entry

  // One constructor per kind, each setting the fields that kind uses (pdf_rev starts at 0; the others unused by
  // a kind are zero).
  static Vertex camera(const Vec3& pinhole, bool delta) {
    return {Kind::Camera, delta, pinhole, Vec3::Zero(), Vec3::Zero(), no_hit(), Color::Ones(), 1.0f, 0.0f, nullptr, 0};
  }
  // The background as an emitter: `toward` is the direction its light travels at this vertex.
  static Vertex background(const Vec3& toward, const Color& beta, float pdf_fwd, std::uint32_t light) {
    return {Kind::Background, false, Vec3::Zero(), toward, Vec3::Zero(), no_hit(), beta, pdf_fwd, 0.0f, nullptr, light};
  }
  // A point on an emitting shape; `at` is where rays leave from (no_hit() for a luminaire sample, whose rays
  // arrive instead).
  static Vertex emitter(const Vec3& p, const Vec3& n, const SurfaceHit& at, const Color& beta, float pdf_fwd,
                        std::uint32_t light) {
    return {Kind::Light, false, p, n, Vec3::Zero(), at, beta, pdf_fwd, 0.0f, nullptr, light};
  }
  static Vertex surface(const SurfaceHit& hit, const Material& m, const Vec3& wo, const Color& beta, float pdf_fwd) {
    return {Kind::Surface, m.is_delta(), hit.p, hit.ng, wo, hit, beta, pdf_fwd, 0.0f, &m, 0};
  }
  // The hit record of a vertex on no surface (the pinhole, the background, a sampled light point).
  static SurfaceHit no_hit() { return SurfaceHit{Vec3::Zero(), Vec3::Zero(), 0.0f, 0, 0}; }
};

// The pixels that the outline of a directly seen emitter crosses: those whose four corners' rays from the
// pinhole do not all agree on whether they first hit the front of an emitter (the background aside), and
// where light tracing is expected to land more than 2 points per camera sample (bdpt.cpp: then it has the
// lower variance). A function of the scene, the film and light_paths only (no random numbers), so that a
// MIS weight depending on it is a fixed function of the path. For emitters smaller than a pixel, a pixel with
// no lit corner that an emitter's vertex projects into (a triangle's corners, a sphere's centre) is added. A sliver of
// emitter between two corners is missed; such a pixel keeps the camera ray's strategy, so a miss costs
// variance, not bias.
struct EdgePixels {
  PixelBounds bounds;
  std::vector<std::uint8_t> edge;  // row-major over bounds
  bool contains(const std::array<int, 2>& px) const {
    if (edge.empty() || px[0] < bounds.x0 || px[0] >= bounds.x1 || px[1] < bounds.y0 || px[1] >= bounds.y1)
      return false;
    return edge[static_cast<std::size_t>(px[1] - bounds.y0) * static_cast<std::size_t>(bounds.width()) +
                static_cast<std::size_t>(px[0] - bounds.x0)] != 0;
  }
};
// Traces the (width + 1) x (height + 1) corner rays of the rendered film, counted as camera rays; light_rate
// is light_paths, the light subpaths per camera sample.
EdgePixels find_edge_pixels(const Scene& scene, const CameraModel& cam, float light_rate, PathCounters& counters);

// Unit direction from vertex a toward vertex b (toward the sky for a background vertex).
inline Vec3 direction(const Vertex& a, const Vertex& b) {
  return b.kind == Vertex::Kind::Background ? Vec3(-b.n) : unit(b.p - a.p);
}

// A solid-angle density at `from` toward `to`, as a density at `to`: times |cos| / d^2 on a surface, 1 / d^2
// at the pinhole, unchanged for the background.
float to_area(float pdf_solid_angle, const Vertex& from, const Vertex& to);

// The density with which vertex `cur` (reached from `prev`, null at a subpath's first vertex) samples
// `next`, in next's measure: the camera's direction density, a light's emission, or the BRDF's.
float density(const Scene& scene, const CameraModel& cam, const Vertex* prev, const Vertex& cur, const Vertex& next);
// The light-side density of an emitter vertex as a subpath's origin (light choice x uniform position;
// the background: light choice x uniform direction), and of `next` sampled from it by its emission.
float light_origin_density(const Scene& scene, const Vertex& emitter);
float emission_density(const Scene& scene, const Vertex& emitter, const Vertex& next);

// The subpaths: the pinhole, the camera ray's hit (or the background it escapes to), then a random walk;
// a point and direction from the emitters, then a random walk. Each walk samples the BRDF, lets every
// vertex after the first pass the roulette (its throughput mode sees the throughput relative to the first
// vertex), and sets each new vertex's pdf_fwd and its predecessor's pdf_rev. They return the vertex count
// (arrays of kMaxVertices).
inline constexpr int kMaxDepth = 10000;             // as the ladder's default cap
inline constexpr int kMaxVertices = kMaxDepth + 3;  // the endpoint, max_depth + 1 surface hits, the background
int camera_subpath(PathContext& ctx, const Roulette& rr, const CameraModel& cam, const CameraSample& camera, Vertex* z);
// delta_edges_only: the walk ends before an edge with no delta end (bdpt_photons.h).
int light_subpath(PathContext& ctx, const Roulette& rr, Vertex* y, bool delta_edges_only = false);

// The MIS weight of strategy (s, t) for the path formed by light[0..s-1] and camera[0..t-1] (light[0]
// replaced by the sampled light point when s = 1), given that the strategy itself is valid. The
// endpoints' reverse densities are set for this strategy and restored before returning. light_rate, in
// (0, 1], is the expected number of light subpaths per camera sample: the sample count of the light-tracing
// strategies (t = 1); inner_rate <= light_rate that of the inner connections (s >= 2, t >= 2); those with
// s = 0 and s = 1 have one per camera sample.
// Paths of one edge (s + t = 2) get weight 1: the algorithm uses either (0, 2), the camera ray that hits
// the emitter, or (1, 1), light tracing of the emitter's point, never both for one path (light_edges).
float mis_weight(const Scene& scene, const CameraModel& cam, Vertex* light, int s, Vertex* camera, int t, Heuristic h,
                 float light_rate, float inner_rate);

}  // namespace pathlab::algorithms::bdpt
