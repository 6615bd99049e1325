// bdpt's photon map for the paths that no connection strategy samples (bdpt.cpp, key sds_photons).
//
// A path x_0 (light) .. x_k (camera) is sampled by strategy (s, t), s >= 1, only if x_{s-1} and x_s are
// both not delta (a connection's endpoints, or the light vertex and the pinhole for t = 1; the camera
// counts as delta under the point filter). So the paths in which every edge has a delta end, such as
// light -> mirror -> diffuse -> mirror -> camera (a caustic seen in a mirror), have s = 0 as their only
// strategy: a BRDF-sampled camera subpath that must hit a small light through a mirror. When such a path
// has a non-delta vertex, bdpt estimates it by density estimation at the one nearest the camera instead
// (the path space is split, not weighted: Jensen 1996's caustic map for exactly these paths):
//   L_m(z) = beta_z f(z, wo, wi_p) sum_p beta_p / (N pi r^2),  over photons p within r of z,
// z the first non-delta camera vertex after at least one mirror, photons the vertices y_i of N light
// subpaths whose edges all have a delta end up to y_i, with y_{i-1} a mirror, beta_p their throughput.
// Its expectation is the disk average of the path contribution around z, so the estimate is biased by
// O(r^2) where that contribution is smooth, and consistent: the radius shrinks with the render call's
// last sample index n as r = r_0 n^(-1/6) (progressive photon mapping's asymptotic rate for alpha = 2/3,
// Knaus and Zwicker 2011) while N grows as n, so bias and variance both vanish.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "../../algorithm.h"
#include "bdpt.h"

namespace pathlab::algorithms::bdpt {

struct Photon {
  Vec3 p;      // on a non-delta surface
  Vec3 n;      // its geometric normal
  Vec3 wi;     // unit, toward the previous vertex (the mirror it came from)
  Color beta;  // the light subpath's throughput up to it (as Vertex::beta)
};

// The photons of one render call, in a hash grid of cell size 2r (a query reads at most 8 cells).
class PhotonMap final : public RenderPass {
 public:
  // paths: the number of light subpaths traced (N), whether or not they left a photon.
  PhotonMap(std::vector<Photon> photons, double paths, float radius);
  float radius() const { return m_radius; }
  std::size_t size() const { return m_photons.size(); }
  double paths() const { return m_paths; }
  // sum over photons within r of x, whose normal is within 60 degrees of the line of n (not around a
  // corner; the side is f's: zero for wi behind the receiver), of f(wi_p) beta_p, divided by N pi r^2; f(wi) is the receiver's BRDF.
  template <typename F>
  Color estimate(const Vec3& x, const Vec3& n, F&& f) const;

 private:
  // floor(g) as an int, clamped so that the conversion is defined for any query point.
  static int grid_index(float g) { return static_cast<int>(std::clamp(std::floor(g), -1e9f, 1e9f)); }
  std::uint32_t cell_of(const Vec3& p) const;
  std::uint32_t cell_of(int ix, int iy, int iz) const;
  std::vector<Photon> m_photons;    // sorted by cell
  std::vector<std::uint32_t> m_at;  // photons of cell c: [m_at[c], m_at[c + 1])
  double m_paths;
  float m_radius, m_inv_cell;
  Vec3 m_origin;
};

// Traces N = round(photons_per_sample x film pixels x spp) light subpaths for the render call `setup`,
// each from its own random stream (keyed by the seed, the call's first sample and the path's index, so
// the map is the same for any thread count), ended where an edge with no delta end would follow, and
// keeps their photons. radius_fraction is r_0 as a fraction of the scene's bounding radius.
std::unique_ptr<PhotonMap> trace_photons(const Scene& scene, const Roulette& rr, const PassSetup& setup,
                                         float photons_per_sample, float radius_fraction, PathCounters& counters);

template <typename F>
Color PhotonMap::estimate(const Vec3& x, const Vec3& n, F&& f) const {
  Color sum = Color::Zero();
  if (m_photons.empty()) return sum;
  const float r2 = m_radius * m_radius;
  const Vec3 lo = (x - m_origin) * m_inv_cell - Vec3::Constant(0.5f);
  const int x0 = grid_index(lo.x()), y0 = grid_index(lo.y()), z0 = grid_index(lo.z());
  std::uint32_t seen[8];
  int n_seen = 0;
  for (int dz = 0; dz < 2; ++dz)
    for (int dy = 0; dy < 2; ++dy)
      for (int dx = 0; dx < 2; ++dx) {
        const std::uint32_t c = cell_of(x0 + dx, y0 + dy, z0 + dz);
        bool dup = false;  // two grid cells may hash to one table entry
        for (int i = 0; i < n_seen; ++i) dup = dup || seen[i] == c;
        if (dup) continue;
        seen[n_seen++] = c;
        for (std::uint32_t i = m_at[c]; i < m_at[c + 1]; ++i) {
          const Photon& ph = m_photons[i];
          if ((ph.p - x).squaredNorm() > r2 || std::abs(ph.n.dot(n)) < 0.5f) continue;
          sum += f(ph.wi) * ph.beta;
        }
      }
  return sum * static_cast<float>(1.0 / (m_paths * kPi * static_cast<double>(r2)));
}

}  // namespace pathlab::algorithms::bdpt
