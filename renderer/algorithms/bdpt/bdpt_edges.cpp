// The edge pixels of bdpt's light_edges (bdpt.h, EdgePixels): the film's corner rays, which pixels an emitter's
// outline crosses, and where light tracing is expected to land enough points to have the lower variance.
#include "bdpt.h"

namespace pathlab::algorithms {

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

}  // namespace bdpt

}  // namespace pathlab::algorithms
