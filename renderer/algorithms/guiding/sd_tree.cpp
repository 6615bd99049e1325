#include "sd_tree.h"

#include <algorithm>
#include <cmath>

namespace pathlab::guiding {

Vec2 direction_to_square(const Vec3& d) {
  const float cos_theta = std::clamp(d.z(), -1.0f, 1.0f);
  float phi = std::atan2(d.y(), d.x());
  if (phi < 0.0f) phi += kTwoPi;
  const float v = phi * (1.0f / kTwoPi);
  return {std::clamp(0.5f * (cos_theta + 1.0f), 0.0f, 1.0f), v < 1.0f ? v : 0.0f};
}

Vec3 square_to_direction(const Vec2& u) {
  const float cos_theta = 2.0f * u.x() - 1.0f;
  const float sin_theta = safe_sqrt(1.0f - cos_theta * cos_theta);
  const float phi = kTwoPi * u.y();
  return {sin_theta * std::cos(phi), sin_theta * std::sin(phi), cos_theta};
}

namespace {

// The quadrant of u in its node, and u rescaled into that quadrant.
int quadrant(Vec2& u) {
  const int qx = u.x() >= 0.5f, qy = u.y() >= 0.5f;
  u.x() = std::min(2.0f * u.x() - static_cast<float>(qx), std::nextafter(1.0f, 0.0f));
  u.y() = std::min(2.0f * u.y() - static_cast<float>(qy), std::nextafter(1.0f, 0.0f));
  return qx + 2 * qy;
}

// Picks between two choices of energy a and b with u (a + b > 0) and rescales u into the pick.
int pick(double a, double b, float& u) {
  const double p = a / (a + b);
  if (static_cast<double>(u) < p) {
    u = static_cast<float>(static_cast<double>(u) / p);
    u = std::min(u, std::nextafter(1.0f, 0.0f));
    return 0;
  }
  u = static_cast<float>((static_cast<double>(u) - p) / (1.0 - p));
  u = std::clamp(u, 0.0f, std::nextafter(1.0f, 0.0f));
  return 1;
}

}  // namespace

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

float DTree::pdf(Vec2 u) const {
  if (!(m_total > 0.0)) return 1.0f;
  double p = 1.0;
  for (std::uint32_t n = 0;;) {
    const Node& node = m_nodes[n];
    const int q = quadrant(u);
    const double sum = node.energy[0] + node.energy[1] + node.energy[2] + node.energy[3];
    if (!(node.energy[q] > 0.0)) return 0.0f;
    p *= 4.0 * node.energy[q] / sum;
    if (!node.child[q]) return static_cast<float>(p);
    n = node.child[q];
  }
}

Vec2 DTree::sample(Vec2 u) const {
  if (!(m_total > 0.0)) return u;
  Vec2 origin(0.0f, 0.0f);
  float size = 1.0f;
  for (std::uint32_t n = 0;;) {
    const auto& e = m_nodes[n].energy;
    const int qx = pick(e[0] + e[2], e[1] + e[3], u.x());
    const int qy = pick(e[qx], e[qx + 2], u.y());
    const int q = qx + 2 * qy;
    size *= 0.5f;
    origin += size * Vec2(static_cast<float>(qx), static_cast<float>(qy));
    if (!m_nodes[n].child[q]) break;
    n = m_nodes[n].child[q];
  }
  const Vec2 x = origin + size * u;
  return {std::min(x.x(), std::nextafter(1.0f, 0.0f)), std::min(x.y(), std::nextafter(1.0f, 0.0f))};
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

int DTree::depth() const {
  std::vector<int> d(m_nodes.size(), 1);
  int deepest = 1;
  for (std::size_t n = 0; n < m_nodes.size(); ++n)
    for (std::uint32_t c : m_nodes[n].child)
      if (c) deepest = std::max(deepest, d[c] = d[n] + 1);
  return deepest;
}

SDTree::SDTree(const Vec3& center, float half_size)
    : m_lo(center - Vec3::Constant(half_size)), m_size(2.0f * half_size), m_nodes(1), m_leaves(1) {
  m_bytes = bytes();
}

std::uint32_t SDTree::leaf_of(const Vec3& p) const {
  Vec3 x = ((p - m_lo) / m_size).cwiseMax(0.0f).cwiseMin(1.0f);  // in the unit cube
  std::uint32_t n = 0;
  for (int depth = 0; m_nodes[n].child; ++depth) {
    const int axis = depth % 3;
    const bool upper = x[axis] >= 0.5f;
    x[axis] = 2.0f * x[axis] - (upper ? 1.0f : 0.0f);
    n = m_nodes[n].child + (upper ? 1 : 0);
  }
  return m_nodes[n].leaf;
}

std::size_t SDTree::bytes() const {
  std::size_t b = m_nodes.size() * kNodeBytes;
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
  const std::size_t copy = m_leaves[leaf].recording.bytes() + 2 * kNodeBytes;
  // The recorded trees become the sampling ones and are refined into as much again (rebuild), so a copy
  // costs twice its size in the end.
  if (2 * (m_bytes + copy) > max_bytes) return;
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

void SDTree::rebuild(double rho, double threshold, std::size_t max_bytes) {
  // Spatial splits first, by this iteration's record counts; m_bytes then counts what the recorded trees
  // and the nodes take.
  m_bytes = m_nodes.size() * kNodeBytes;
  for (const GuideLeaf& l : m_leaves) m_bytes += l.recording.bytes();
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
  for (const GuideLeaf& l : m_leaves) sampling += l.recording.bytes();
  const std::size_t rest = max_bytes > sampling ? max_bytes - sampling : 0;
  const std::size_t per_tree = std::max<std::size_t>(1, rest / m_leaves.size() / DTree::kNodeBytes);
  for (GuideLeaf& l : m_leaves) {
    l.sampling = std::move(l.recording);
    l.recording = l.sampling.refined(rho, per_tree);
  }
  m_bytes = bytes();
}

}  // namespace pathlab::guiding
