#include "sd_tree.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "quadtree.h"

namespace pathlab::guiding {

namespace {

// atan(x) for x in [0, 1] by Abramowitz and Stegun's 4.4.49 (Hastings): atan x = x (1 + a2 x^2 + ... + a16 x^16),
// |error| <= 2e-8, below float's resolution of the angle; a tenth of libm's atan2f's cost here.
float atan_unit(float x) {
  const float x2 = x * x;
  float p = 0.0028662257f;
  for (const float a : {-0.0161657367f, 0.0429096138f, -0.0752896400f, 0.1065626393f, -0.1420889944f, 0.1999355085f,
                        -0.3333314528f, 1.0f})
    p = p * x2 + a;
  return p * x;
}

// The azimuth of (x, y) in [0, 2 pi).
float azimuth(float x, float y) {
  const float ax = std::abs(x), ay = std::abs(y), hi = std::max(ax, ay);
  if (!(hi > 0.0f)) return 0.0f;
  float a = atan_unit(std::min(ax, ay) / hi);
  if (ay > ax) a = 0.5f * kPi - a;
  if (x < 0.0f) a = kPi - a;
  return y < 0.0f ? kTwoPi - a : a;
}

}  // namespace

Vec2 direction_to_square(const Vec3& d) {
  const float cos_theta = std::clamp(d.z(), -1.0f, 1.0f);
  const float v = azimuth(d.x(), d.y()) * (1.0f / kTwoPi);
  return {std::clamp(0.5f * (cos_theta + 1.0f), 0.0f, 1.0f), v < 1.0f ? v : 0.0f};
}

Vec3 square_to_direction(const Vec2& u) {
  const float cos_theta = 2.0f * u.x() - 1.0f;
  const float sin_theta = safe_sqrt(1.0f - cos_theta * cos_theta);
  const float phi = kTwoPi * u.y();
  return {sin_theta * std::cos(phi), sin_theta * std::sin(phi), cos_theta};
}

using quadtree::quadrant;

DTree::DTree() : m_nodes(1) {}

void DTree::record(Vec2 u, double value) {
  ++m_records;
  if (!(value > 0.0)) return;
  m_total += value;
  for (std::uint32_t n = 0;;) {
    const int q = quadrant(u);
    m_nodes[n].energy[q] += value;
    if (!m_nodes[n].child[q]) return;
    n = m_nodes[n].child[q];
  }
}

void DTree::record_box(Vec2 u, double value) {
  // The size of the leaf cell that holds u.
  float size = 1.0f;
  Vec2 v = u;
  for (std::uint32_t n = 0;;) {
    const int q = quadrant(v);
    size *= 0.5f;
    if (!m_nodes[n].child[q]) break;
    n = m_nodes[n].child[q];
  }
  const Vec2 lo = (u - Vec2::Constant(0.5f * size)).cwiseMax(0.0f);
  const Vec2 hi = (u + Vec2::Constant(0.5f * size)).cwiseMin(1.0f);
  const float area = (hi - lo).prod();
  if (!(value > 0.0) || !(area > 0.0f)) {
    record(u, value);
    return;
  }
  ++m_records;
  m_total += value;
  add_box(0, Vec2::Zero(), 1.0f, lo, hi, value / area);
}

void DTree::add_box(std::uint32_t node, Vec2 origin, float size, Vec2 lo, Vec2 hi, double density) {
  const float half = 0.5f * size;
  for (int q = 0; q < 4; ++q) {
    const Vec2 c = origin + half * Vec2(static_cast<float>(q & 1), static_cast<float>(q >> 1));
    const Vec2 overlap = (hi.cwiseMin(c + Vec2::Constant(half)) - lo.cwiseMax(c)).cwiseMax(0.0f);
    const double share = static_cast<double>(overlap.x()) * overlap.y();
    if (!(share > 0.0)) continue;
    m_nodes[node].energy[q] += density * share;
    if (m_nodes[node].child[q]) add_box(m_nodes[node].child[q], c, half, lo, hi, density);
  }
}

DTree DTree::refined(double rho, std::size_t max_nodes) const {
  if (!(m_total > 0.0)) {
    DTree same = *this;
    for (Node& n : same.m_nodes) n.energy = {};
    same.m_total = 0.0;
    same.m_records = 0;
    return same;
  }
  // Breadth first, so that a node budget cuts the finest levels.
  struct Item {
    std::array<double, 4> energy;  // of the new node's quadrants, from this tree
    std::uint32_t old;             // this tree's node for the same cell, or UINT32_MAX
    std::uint32_t node;
    int depth;
  };
  DTree out;
  std::vector<Item> queue{{m_nodes[0].energy, 0, 0, 1}};
  for (std::size_t i = 0; i < queue.size(); ++i) {
    const Item it = queue[i];
    for (int q = 0; q < 4; ++q) {
      if (!(it.energy[q] > rho * m_total) || it.depth >= kMaxDepth || out.m_nodes.size() >= max_nodes) continue;
      const auto c = static_cast<std::uint32_t>(out.m_nodes.size());
      out.m_nodes.emplace_back();
      out.m_nodes[it.node].child[q] = c;
      Item child{{}, UINT32_MAX, c, it.depth + 1};
      const std::uint32_t old_child = it.old == UINT32_MAX ? 0 : m_nodes[it.old].child[q];
      if (old_child) {
        child.energy = m_nodes[old_child].energy;
        child.old = old_child;
      } else {
        child.energy.fill(it.energy[q] / 4.0);
      }
      queue.push_back(child);
    }
  }
  return out;
}

int DTree::depth() const { return quadtree::depth(m_nodes); }

namespace {
constexpr float kMaxTheta = 4.59512f;  // log(99)
}

FractionOptimizer::FractionOptimizer(float fraction)
    : m_theta(std::clamp(std::log(fraction / (1.0f - fraction)), -kMaxTheta, kMaxTheta)), m_start(m_theta) {}

void FractionOptimizer::add(double gradient) {
  if (!std::isfinite(gradient)) return;
  m_sum += gradient;
  if (++m_count < kBatch) return;
  // One Adam step on the batch's mean gradient and the penalty's.
  constexpr float kRate = 0.01f, kBeta1 = 0.9f, kBeta2 = 0.999f, kEpsilon = 1e-8f, kPenalty = 0.01f;
  const float g = static_cast<float>(m_sum / m_count) + kPenalty * (m_theta - m_start);
  m_sum = 0.0;
  m_count = 0;
  if (!std::isfinite(g * g)) return;  // a batch whose square overflows is dropped
  ++m_steps;
  m_m = kBeta1 * m_m + (1.0f - kBeta1) * g;
  m_v = kBeta2 * m_v + (1.0f - kBeta2) * g * g;
  const float m_hat = m_m / (1.0f - std::pow(kBeta1, static_cast<float>(m_steps)));
  const float v_hat = m_v / (1.0f - std::pow(kBeta2, static_cast<float>(m_steps)));
  m_theta = std::clamp(m_theta - kRate * m_hat / (std::sqrt(v_hat) + kEpsilon), -kMaxTheta, kMaxTheta);
}

float FractionOptimizer::fraction() const { return 1.0f / (1.0f + std::exp(-m_theta)); }

SDTree::SDTree(const Vec3& center, float half_size, float brdf_fraction)
    : m_lo(center - Vec3::Constant(half_size)), m_size(2.0f * half_size), m_nodes(1), m_leaves(1) {
  m_leaves[0].brdf_fraction = brdf_fraction;
  m_leaves[0].optimizer = FractionOptimizer(brdf_fraction);
  m_bytes = bytes();
}

std::uint32_t SDTree::leaf_of(const Vec3& p, Vec3* extent) const {
  Vec3 x = ((p - m_lo) / m_size).cwiseMax(0.0f).cwiseMin(1.0f);  // in the unit cube
  if (!m_grid_levels) return descend(x, 0, 0, extent);
  const int side = 1 << m_grid_levels;
  const auto scale = static_cast<float>(side);
  std::array<int, 3> i{};
  for (int a = 0; a < 3; ++a) i[a] = std::min(static_cast<int>(x[a] * scale), side - 1);
  const GridEntry& e = m_grid[(static_cast<std::size_t>(i[2]) * side + i[1]) * side + i[0]];
  for (int a = 0; a < 3; ++a) x[a] = x[a] * scale - static_cast<float>(i[a]);
  return descend(x, e.node, static_cast<int>(e.depth), extent);
}

std::uint32_t SDTree::leaf_of_from_root(const Vec3& p, Vec3* extent) const {
  return descend(((p - m_lo) / m_size).cwiseMax(0.0f).cwiseMin(1.0f), 0, 0, extent);
}

std::uint32_t SDTree::walk(Vec3& x, std::uint32_t n, int& depth, int max_depth) const {
  for (; m_nodes[n].child && depth < max_depth; ++depth) {
    const int axis = depth % 3;
    const bool upper = x[axis] >= 0.5f;
    x[axis] = 2.0f * x[axis] - (upper ? 1.0f : 0.0f);
    n = m_nodes[n].child + (upper ? 1 : 0);
  }
  return n;
}

std::uint32_t SDTree::descend(Vec3 x, std::uint32_t n, int depth, Vec3* extent) const {
  n = walk(x, n, depth, std::numeric_limits<int>::max());
  if (extent)
    for (int a = 0; a < 3; ++a) (*extent)[a] = std::ldexp(m_size, -(depth / 3 + (a < depth % 3 ? 1 : 0)));
  return m_nodes[n].leaf;
}

void SDTree::build_grid(std::size_t max_bytes) {
  m_bytes -= m_grid.size() * sizeof(GridEntry);
  m_grid.clear();
  m_grid_levels = std::min(kMaxGridLevels, (depth() - 1) / 3);
  const auto grid_bytes = [](int g) { return (std::size_t{1} << (3 * g)) * sizeof(GridEntry); };
  while (m_grid_levels > 0 && m_bytes + grid_bytes(m_grid_levels) > max_bytes) --m_grid_levels;
  if (!m_grid_levels) return;
  // Each entry's node: the descent of its cell's centre, 3 g levels at most.
  const int side = 1 << m_grid_levels;
  m_grid.resize(grid_bytes(m_grid_levels) / sizeof(GridEntry));
  for (int z = 0; z < side; ++z)
    for (int y = 0; y < side; ++y)
      for (int x = 0; x < side; ++x) {
        Vec3 c = (Vec3(static_cast<float>(x), static_cast<float>(y), static_cast<float>(z)) + Vec3::Constant(0.5f)) /
                 static_cast<float>(side);
        int d = 0;
        const std::uint32_t n = walk(c, 0, d, 3 * m_grid_levels);
        m_grid[(static_cast<std::size_t>(z) * side + y) * side + x] = {n, static_cast<std::uint32_t>(d)};
      }
  m_bytes += m_grid.size() * sizeof(GridEntry);
}

std::size_t SDTree::bytes() const {
  std::size_t b = m_nodes.size() * kNodeBytes + m_grid.size() * sizeof(GridEntry);
  for (const GuideLeaf& l : m_leaves) b += l.sampling.bytes() + l.recording.bytes();
  return b;
}

int SDTree::depth() const {
  std::vector<int> d(m_nodes.size(), 1);
  int deepest = 1;
  for (std::size_t n = 0; n < m_nodes.size(); ++n)
    if (m_nodes[n].child) {
      d[m_nodes[n].child] = d[m_nodes[n].child + 1] = d[n] + 1;
      deepest = std::max(deepest, d[n] + 1);
    }
  return deepest;
}

void SDTree::split(std::uint32_t node, std::uint64_t samples, double threshold, std::size_t max_bytes, int depth) {
  if (!(static_cast<double>(samples) > threshold) || depth >= 60) return;
  const std::uint32_t leaf = m_nodes[node].leaf;
  // The recorded trees become the sampling ones and are refined into as much again (rebuild), so a copy
  // costs its density's size and its own in the end.
  const DTree& rec = m_leaves[leaf].recording;
  const std::size_t copy = DTreeDensity::bytes_for(rec.nodes()) + rec.bytes() + 2 * kNodeBytes;
  if (m_bytes + copy > max_bytes) return;
  m_bytes += copy;
  const auto c = static_cast<std::uint32_t>(m_nodes.size());
  m_nodes[node].child = c;
  m_nodes.push_back({0, leaf});
  m_nodes.push_back({0, static_cast<std::uint32_t>(m_leaves.size())});
  GuideLeaf twin = m_leaves[leaf];
  m_leaves.push_back(std::move(twin));
  split(c, samples / 2, threshold, max_bytes, depth + 1);
  split(c + 1, samples / 2, threshold, max_bytes, depth + 1);
}

void SDTree::rebuild(double rho, double threshold, std::size_t max_bytes, bool learn_fraction) {
  // Spatial splits first, by this iteration's record counts; m_bytes then counts what the nodes, the
  // recorded trees' densities and refinements as large as them will take.
  m_bytes = m_nodes.size() * kNodeBytes;
  for (const GuideLeaf& l : m_leaves) m_bytes += DTreeDensity::bytes_for(l.recording.nodes()) + l.recording.bytes();
  // A node's depth picks its split axis; children come after their parents.
  const std::size_t n_nodes = m_nodes.size();
  std::vector<int> depth(n_nodes, 0);
  for (std::uint32_t n = 0; n < n_nodes; ++n)
    if (m_nodes[n].child) depth[m_nodes[n].child] = depth[m_nodes[n].child + 1] = depth[n] + 1;
  for (std::uint32_t n = 0; n < n_nodes; ++n)
    if (!m_nodes[n].child) split(n, m_leaves[m_nodes[n].leaf].recording.records(), threshold, max_bytes, depth[n]);
  // Then each leaf samples from what it recorded and records into the refinement of it, within the rest
  // of the budget.
  std::size_t sampling = m_nodes.size() * kNodeBytes;
  for (const GuideLeaf& l : m_leaves) sampling += DTreeDensity::bytes_for(l.recording.nodes());
  const std::size_t rest = max_bytes > sampling ? max_bytes - sampling : 0;
  const std::size_t per_tree = std::max<std::size_t>(1, rest / m_leaves.size() / DTree::kNodeBytes);
  for (GuideLeaf& l : m_leaves) {
    l.sampling = DTreeDensity(l.recording);
    l.recording = l.recording.refined(rho, per_tree);
    if (learn_fraction) l.brdf_fraction = l.optimizer.fraction();
    if (l.outgoing_count) l.adjoint = static_cast<float>(l.outgoing_sum / static_cast<double>(l.outgoing_count));
    l.outgoing_sum = 0.0;
    l.outgoing_count = 0;
  }
  m_bytes = bytes();
  build_grid(max_bytes);
}

}  // namespace pathlab::guiding
