#include "bdpt_photons.h"

#include <oneapi/tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

#include "../../rng.h"
#include "../../samplers/independent.h"

namespace pathlab::algorithms::bdpt {

PhotonMap::PhotonMap(std::vector<Photon> photons, double paths, float radius)
    : m_paths(std::max(paths, 1.0)), m_radius(radius), m_inv_cell(0.5f / radius), m_origin(Vec3::Zero()) {
  if (photons.empty()) return;
  for (const Photon& p : photons) m_origin = m_origin.cwiseMin(p.p);
  std::uint32_t table = 1;
  while (table < photons.size()) table <<= 1;
  m_at.assign(static_cast<std::size_t>(table) + 1, 0);
  m_photons.resize(photons.size());
  std::vector<std::uint32_t> cell(photons.size());
  for (std::size_t i = 0; i < photons.size(); ++i) ++m_at[(cell[i] = cell_of(photons[i].p)) + 1];
  for (std::uint32_t c = 0; c < table; ++c) m_at[c + 1] += m_at[c];
  std::vector<std::uint32_t> next(m_at.begin(), m_at.end() - 1);
  for (std::size_t i = 0; i < photons.size(); ++i) m_photons[next[cell[i]]++] = photons[i];
}

std::uint32_t PhotonMap::cell_of(const Vec3& p) const {
  const Vec3 g = (p - m_origin) * m_inv_cell;
  return cell_of(grid_index(g.x()), grid_index(g.y()), grid_index(g.z()));
}

std::uint32_t PhotonMap::cell_of(int ix, int iy, int iz) const {
  const std::uint64_t h =
      hash_key(static_cast<std::uint32_t>(ix), static_cast<std::uint32_t>(iy), static_cast<std::uint32_t>(iz));
  return static_cast<std::uint32_t>(h & (m_at.size() - 2));  // the table size is a power of two
}

std::unique_ptr<PhotonMap> trace_photons(const Scene& scene, const Roulette& rr, const PassSetup& setup,
                                         float photons_per_sample, float radius_fraction, PathCounters& counters) {
  const double n_paths =
      std::max(1.0, std::round(static_cast<double>(photons_per_sample) * static_cast<double>(setup.film_pixels) *
                               static_cast<double>(setup.spp)));
  const float radius = radius_fraction * scene.radius() *
                       static_cast<float>(std::pow(static_cast<double>(setup.first_sample) + setup.spp, -1.0 / 6.0));
  // Blocks of paths, each with its own photons and counters, joined in block order.
  constexpr std::uint64_t kBlock = 4096;
  const std::uint64_t n = static_cast<std::uint64_t>(n_paths), blocks = (n + kBlock - 1) / kBlock;
  std::vector<std::vector<Photon>> found(blocks);
  std::vector<PathCounters> block_counters(blocks);
  const std::uint64_t stream = hash_key(setup.seed, 0x70686f746f6e73ULL);  // "photons": apart from the pixels'
  tbb::parallel_for(std::uint64_t{0}, blocks, [&](std::uint64_t b) {
    IndependentSampler sampler({}, SamplerSetup{stream, setup.first_sample, setup.spp});
    PathContext ctx{scene, sampler, block_counters[b]};
    const std::unique_ptr<Vertex[]> y(new Vertex[kMaxVertices]);
    for (std::uint64_t i = b * kBlock; i < std::min(n, (b + 1) * kBlock); ++i) {
      sampler.start_pixel_sample(i, setup.first_sample);
      const int ny = light_subpath(ctx, rr, y.get(), /*delta_edges_only=*/true);
      for (int k = 2; k < ny; ++k)
        if (y[k].kind == Vertex::Kind::Surface && !y[k].delta && y[k - 1].delta)
          found[b].push_back(Photon{y[k].p, y[k].n, y[k].wo, y[k].beta});
    }
  });
  std::vector<Photon> photons;
  for (std::uint64_t b = 0; b < blocks; ++b) {
    photons.insert(photons.end(), found[b].begin(), found[b].end());
    counters.add(block_counters[b]);
  }
  return std::make_unique<PhotonMap>(std::move(photons), n_paths, radius);
}

}  // namespace pathlab::algorithms::bdpt
