#include <algorithm>
#include <cmath>

#include "quadtree.h"
#include "sd_tree.h"

namespace pathlab::guiding {

using quadtree::below;
using quadtree::kBelowOne;
using quadtree::quadrant;

DTreeDensity::DTreeDensity(const DTree& recorded) {
  if (!(recorded.m_total > 0.0)) return;
  m_nodes.resize(recorded.m_nodes.size());
  for (std::size_t n = 0; n < m_nodes.size(); ++n) {
    const auto& e = recorded.m_nodes[n].energy;
    const double sum = e[0] + e[1] + e[2] + e[3];
    for (int q = 0; q < 4; ++q) {
      m_nodes[n].factor[q] = sum > 0.0 ? static_cast<float>(4.0 * e[q] / sum) : 0.0f;
      m_nodes[n].child[q] = recorded.m_nodes[n].child[q];
    }
  }
  m_grid.resize(std::size_t{1} << (2 * kGridLevels));
  flatten(0, Vec2::Zero(), 1.0f, 1.0f, 0);
  // Vose's alias table over the cells, by P_c (double, then stored as float thresholds).
  const std::size_t n = m_cells.size();
  std::vector<double> scaled(n);
  double total = 0.0;
  for (const Cell& c : m_cells) total += static_cast<double>(c.pdf) * c.size * c.size;
  if (!(total > 0.0)) {  // every product underflowed: uniform
    *this = DTreeDensity();
    return;
  }
  std::vector<std::uint32_t> small, large;
  for (std::size_t i = 0; i < n; ++i) {
    const Cell& c = m_cells[i];
    scaled[i] = static_cast<double>(c.pdf) * c.size * c.size * static_cast<double>(n) / total;
    (scaled[i] < 1.0 ? small : large).push_back(static_cast<std::uint32_t>(i));
  }
  while (!small.empty() && !large.empty()) {
    const std::uint32_t s = small.back(), l = large.back();
    small.pop_back();
    m_cells[s].threshold = static_cast<float>(scaled[s]);
    m_cells[s].alias = l;
    scaled[l] -= 1.0 - scaled[s];
    if (scaled[l] < 1.0) {
      large.pop_back();
      small.push_back(l);
    }
  }
  // What rounding leaves in either list keeps its own bucket whole.
  for (const std::uint32_t i : small) m_cells[i].threshold = 1.0f, m_cells[i].alias = i;
  for (const std::uint32_t i : large) m_cells[i].threshold = 1.0f, m_cells[i].alias = i;
}

// Lists the leaf cells under `node` (a cell of side `size` at `origin`, `p` the factors' product above it,
// `level` levels below the root) and fills the grid entries it covers while level < kGridLevels. The
// products are formed root first, as pdf()'s descent forms them.
void DTreeDensity::flatten(std::uint32_t node, Vec2 origin, float size, float p, int level) {
  const float half = 0.5f * size;
  constexpr int kSide = 1 << kGridLevels;
  for (int q = 0; q < 4; ++q) {
    const Vec2 o = origin + half * Vec2(static_cast<float>(q & 1), static_cast<float>(q >> 1));
    const float pq = p * m_nodes[node].factor[q];
    const std::uint32_t child = pq > 0.0f ? m_nodes[node].child[q] : 0;
    if (level + 1 <= kGridLevels && (!child || level + 1 == kGridLevels)) {
      // The grid entries within this quadrant: it ends here (a leaf, or no energy), or the grid does.
      const int first_x = static_cast<int>(o.x() * kSide), first_y = static_cast<int>(o.y() * kSide);
      const int span = std::max(1, static_cast<int>(half * kSide));
      for (int y = first_y; y < first_y + span; ++y)
        for (int x = first_x; x < first_x + span; ++x) m_grid[static_cast<std::size_t>(y) * kSide + x] = {pq, child};
    }
    if (child)
      flatten(child, o, half, pq, level + 1);
    else
      m_cells.push_back({o.x(), o.y(), half, pq, 1.0f, 0});
  }
}

float DTreeDensity::pdf(Vec2 u) const {
  if (m_nodes.empty()) return 1.0f;
  // The grid's cell of u, and u within it: 2^k u - i is exact, as k halvings by quadrant() are.
  constexpr int kSide = 1 << kGridLevels;
  constexpr float kScale = static_cast<float>(kSide);
  const std::size_t i = grid_index(u);
  const GridEntry& entry = m_grid[i];
  if (!entry.node) return entry.p;
  u = {std::min(u.x() * kScale - static_cast<float>(i % kSide), kBelowOne),
       std::min(u.y() * kScale - static_cast<float>(i / kSide), kBelowOne)};
  return descend(u, entry.node, entry.p);
}

float DTreeDensity::pdf_from_root(Vec2 u) const { return m_nodes.empty() ? 1.0f : descend(u, 0, 1.0f); }

float DTreeDensity::descend(Vec2 u, std::uint32_t n, float p) const {
  for (;;) {
    const Node& node = m_nodes[n];
    const int q = quadrant(u);
    p *= node.factor[q];
    if (!node.child[q] || !(p > 0.0f)) return p;
    n = node.child[q];
  }
}

Vec2 DTreeDensity::sample(Vec2 u, float* pdf) const {
  if (m_nodes.empty()) {
    if (pdf) *pdf = 1.0f;
    return u;
  }
  // The bucket of u.x, and its alias choice by u.x's place within the bucket, rescaled to [0, 1).
  const std::uint32_t b = bucket(u.x());
  const float f = u.x() * static_cast<float>(m_cells.size()) - static_cast<float>(b);
  const Cell& a = m_cells[b];
  const bool own = f < a.threshold;
  const Cell& c = own ? a : m_cells[a.alias];
  const float lo = own ? 0.0f : a.threshold, width = own ? a.threshold : 1.0f - a.threshold;
  const float fx = width > 0.0f ? (f - lo) / width : 0.5f;
  if (pdf) *pdf = c.pdf;
  // Within the cell [x, x + size) (dyadic, so its ends are exact floats and pdf() descends to the same
  // cell): rounding must not carry the point onto the next cell's edge.
  const auto inside = [&c](float o, float v) {
    return std::min(o + c.size * std::clamp(v, 0.0f, 1.0f), below(o + c.size));
  };
  return {inside(c.x, fx), inside(c.y, u.y())};
}

int DTreeDensity::depth() const { return quadtree::depth(m_nodes); }

}  // namespace pathlab::guiding
