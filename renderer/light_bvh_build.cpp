// The light BVH's construction (light_bvh.h): the lights' bounds, the binary tree split by the surface area
// orientation heuristic, and its collapse into the tree of width 4 that light_bvh.cpp descends.
#include <algorithm>
#include <array>
#include <cfloat>
#include <cmath>

#include "light_bvh.h"

namespace pathlab {

double orientation_measure(double theta_o, double theta_e) {
  const double theta_w = std::min(theta_o + theta_e, M_PI);
  return 2.0 * M_PI * (1.0 - std::cos(theta_o)) +
         0.5 * M_PI *
             (2.0 * theta_w * std::sin(theta_o) - std::cos(theta_o - 2.0 * theta_w) -
              2.0 * theta_o * std::sin(theta_o) + std::cos(theta_o));
}

double LightBounds::surface_area() const {
  const Vec3d d = (hi - lo).cwiseMax(0.0);
  return 2.0 * (d.x() * d.y() + d.y() * d.z() + d.z() * d.x());
}

namespace {
// The float nearest x on the side away from the box: below it for a lower corner, above for an upper one
// (clamped to float's range first: the conversion of a larger double is undefined).
float round_down(double x) {
  const auto f = static_cast<float>(std::clamp(x, -static_cast<double>(FLT_MAX), static_cast<double>(FLT_MAX)));
  return static_cast<double>(f) > x ? std::nextafter(f, -FLT_MAX) : f;
}
float round_up(double x) {
  const auto f = static_cast<float>(std::clamp(x, -static_cast<double>(FLT_MAX), static_cast<double>(FLT_MAX)));
  return static_cast<double>(f) < x ? std::nextafter(f, FLT_MAX) : f;
}

// The cost of a node in the surface area orientation heuristic, Kr of the parent's box along the split axis.
double node_cost(const LightBounds& b, double kr) {
  return b.empty() ? 0.0 : kr * b.phi * orientation_measure(b.theta_o, b.theta_e) * b.surface_area();
}
}  // namespace

LightBounds LightBounds::planar(const Vec3d& lo, const Vec3d& hi, const Vec3d& n, double phi) {
  LightBounds b;
  b.lo = lo;
  b.hi = hi;
  b.phi = phi;
  b.set_cone(n.normalized(), 0.0, 0.5 * M_PI);
  return b;
}

LightBounds LightBounds::omnidirectional(const Vec3d& lo, const Vec3d& hi, double phi) {
  LightBounds b = planar(lo, hi, Vec3d::UnitZ(), phi);
  b.set_cone(Vec3d::UnitZ(), M_PI, 0.5 * M_PI);
  return b;
}

void LightBounds::set_cone(const Vec3d& axis, double half_angle, double spread) {
  w = axis;
  theta_o = half_angle;
  theta_e = spread;
}

LightBounds merge(const LightBounds& a, const LightBounds& b) {
  if (a.empty()) return b;
  if (b.empty()) return a;
  LightBounds m;
  m.lo = a.lo.cwiseMin(b.lo);
  m.hi = a.hi.cwiseMax(b.hi);
  m.phi = a.phi + b.phi;
  const double theta_e = std::max(a.theta_e, b.theta_e);
  const double theta_d = std::acos(std::clamp(a.w.dot(b.w), -1.0, 1.0));
  if (std::min(theta_d + b.theta_o, M_PI) <= a.theta_o) {
    m.set_cone(a.w, a.theta_o, theta_e);
  } else if (std::min(theta_d + a.theta_o, M_PI) <= b.theta_o) {
    m.set_cone(b.w, b.theta_o, theta_e);
  } else {
    // The cone spanning both: half-angle (theta_a + theta_d + theta_b) / 2, its axis a's turned toward b's by
    // theta_o - theta_a; a little wider than that against rounding, and every direction when the axes oppose.
    const double theta_o = 0.5 * (a.theta_o + theta_d + b.theta_o);
    const Vec3d axis = a.w.cross(b.w);
    m.set_cone(a.w, M_PI, theta_e);
    if (theta_o < M_PI && axis.norm() > 1e-12) {
      const Vec3d k = axis.normalized();
      const double r = theta_o - a.theta_o;
      m.set_cone((a.w * std::cos(r) + k.cross(a.w) * std::sin(r)).normalized(), std::min(theta_o + 1e-9, M_PI),
                 theta_e);
    }
  }
  return m;
}

LightBvh::LightBvh(const std::vector<LightBounds>& bounds, const std::vector<std::uint32_t>& ids) {
  std::vector<Item> items;
  std::uint32_t largest = 0;
  for (std::size_t k = 0; k < bounds.size(); ++k) {
    items.push_back({bounds[k], ids[k]});
    largest = std::max(largest, ids[k]);
  }
  if (items.empty()) return;
  m_place.assign(static_cast<std::size_t>(largest) + 1, Place{});
  m_in_tree.assign(static_cast<std::size_t>(largest) + 1, 0);
  std::vector<BinaryNode> tree;
  tree.reserve(2 * items.size() - 1);
  const std::uint32_t root = build(tree, items, 0, items.size(), 0);
  if (tree[root].leaf) {
    m_single = tree[root].light;
    m_in_tree[tree[root].light] = 1;
    return;
  }
  m_nodes.reserve(items.size());
  collapse(tree, root, 0, 0, 0, tree[root].bounds.phi);
}

// The SAOH split of items [begin, end) over 12 buckets of the centroids per axis (within [cmin, cmax]), the
// cost of each side Kr Phi M_Omega SA, Kr the box's largest extent over the axis' extent: the index of the
// first item of the second child after partitioning, or begin where no bucket boundary separates the items.
std::size_t LightBvh::saoh_split(std::vector<Item>& items, std::size_t begin, std::size_t end, const LightBounds& all,
                                 const Vec3d& cmin, const Vec3d& cmax) {
  constexpr int kBuckets = 12;
  auto bucket_of = [&](const Item& it, int axis) {
    const double t = (it.bounds.centre()[axis] - cmin[axis]) / (cmax[axis] - cmin[axis]);
    return std::clamp(static_cast<int>(kBuckets * t), 0, kBuckets - 1);
  };
  double best_cost = std::numeric_limits<double>::infinity();
  int best_axis = -1, best_split = 0;
  const Vec3d extent = all.hi - all.lo;
  for (int axis = 0; axis < 3; ++axis) {
    if (!(cmax[axis] > cmin[axis])) continue;
    std::array<LightBounds, kBuckets> bucket;
    for (std::size_t k = begin; k < end; ++k) {
      const int b = bucket_of(items[k], axis);
      bucket[b] = merge(bucket[b], items[k].bounds);
    }
    const double kr = extent.maxCoeff() / extent[axis];
    for (int split = 1; split < kBuckets; ++split) {
      LightBounds left, right;
      for (int b = 0; b < split; ++b) left = merge(left, bucket[b]);
      for (int b = split; b < kBuckets; ++b) right = merge(right, bucket[b]);
      if (left.empty() || right.empty()) continue;
      const double cost = node_cost(left, kr) + node_cost(right, kr);
      if (cost < best_cost) {
        best_cost = cost;
        best_axis = axis;
        best_split = split;
      }
    }
  }
  if (best_axis < 0) return begin;
  return static_cast<std::size_t>(
      std::partition(items.begin() + static_cast<std::ptrdiff_t>(begin),
                     items.begin() + static_cast<std::ptrdiff_t>(end),
                     [&](const Item& it) { return bucket_of(it, best_axis) < best_split; }) -
      items.begin());
}

// Splits by the surface area orientation heuristic (saoh_split), down to single lights; from depth kSaohDepth
// (30), or where no bucket boundary separates the centroids, at the median of the widest centroid axis
// instead, so no path is deeper than 62 for under 2^32 lights (nor, then, in the wide tree: kMaxLevels).
std::uint32_t LightBvh::build(std::vector<BinaryNode>& tree, std::vector<Item>& items, std::size_t begin,
                              std::size_t end, int depth) {
  const auto index = static_cast<std::uint32_t>(tree.size());
  tree.emplace_back();
  if (end - begin == 1) {
    tree[index].bounds = items[begin].bounds;
    tree[index].light = items[begin].id;
    tree[index].leaf = true;
    tree[index].lights = 1;
    return index;
  }
  LightBounds all;
  Vec3d cmin = Vec3d::Constant(std::numeric_limits<double>::infinity()), cmax = -cmin;
  for (std::size_t k = begin; k < end; ++k) {
    all = merge(all, items[k].bounds);
    cmin = cmin.cwiseMin(items[k].bounds.centre());
    cmax = cmax.cwiseMax(items[k].bounds.centre());
  }
  std::size_t mid = depth < kSaohDepth ? saoh_split(items, begin, end, all, cmin, cmax) : begin;
  if (mid == begin || mid == end) {
    int axis = 0;
    (cmax - cmin).maxCoeff(&axis);
    mid = begin + (end - begin) / 2;
    std::nth_element(
        items.begin() + static_cast<std::ptrdiff_t>(begin), items.begin() + static_cast<std::ptrdiff_t>(mid),
        items.begin() + static_cast<std::ptrdiff_t>(end),
        [axis](const Item& a, const Item& b) { return a.bounds.centre()[axis] < b.bounds.centre()[axis]; });
  }
  tree[index].bounds = all;
  tree[index].lights = static_cast<std::uint32_t>(end - begin);
  const std::uint32_t first = build(tree, items, begin, mid, depth + 1);
  const std::uint32_t second = build(tree, items, mid, end, depth + 1);
  tree[index].first = first;
  tree[index].second = second;
  return index;
}

namespace {
// A child's bounds in single precision, for its lane of a wide node: the box rounded outward, its centre, the
// radius of a sphere about that centre holding the box (with a margin for float's rounding), the cone's axis,
// cosines and sines, and the power relative to the root's.
struct LaneBounds {
  Vec3 lo, hi, centre, w;
  float r = 0, r2 = 0, phi = 0, cos_o = 1, sin_o = 0, cos_e = 0;
  bool one_direction = false;
  LaneBounds(const LightBounds& b, double root_phi) {
    for (int k = 0; k < 3; ++k) {
      lo[k] = round_down(b.lo[k]);
      hi[k] = round_up(b.hi[k]);
    }
    centre = 0.5f * (lo + hi);
    r = (hi - centre).cwiseMax(centre - lo).norm() * (1.0f + 0x1p-20f);
    r2 = r * r;
    w = b.w.cast<float>().normalized();
    phi = static_cast<float>(b.phi / root_phi);
    cos_o = static_cast<float>(std::cos(b.theta_o));
    sin_o = static_cast<float>(std::sin(b.theta_o));
    cos_e = static_cast<float>(std::cos(b.theta_e));
    one_direction = b.theta_o == 0.0 && b.theta_e <= 0.5 * M_PI;
  }
};
}  // namespace

std::uint32_t LightBvh::collapse(const std::vector<BinaryNode>& tree, std::uint32_t b, int depth, std::uint32_t parent,
                                 int parent_lane, double root_phi) {
  const auto index = static_cast<std::uint32_t>(m_nodes.size());
  m_nodes.emplace_back();
  m_depth = std::max(m_depth, depth + 1);
  // The node's children: starting from b's two, the interior child holding the most lights replaced by its
  // two children, in place (so the order stays spatial), until there are kWidth or only lights.
  std::uint32_t kids[kWidth] = {tree[b].first, tree[b].second};
  int count = 2;
  while (count < kWidth) {
    int open = -1;
    for (int k = 0; k < count; ++k)
      if (!tree[kids[k]].leaf && (open < 0 || tree[kids[k]].lights > tree[kids[open]].lights)) open = k;
    if (open < 0) break;
    const std::uint32_t c = kids[open];
    std::copy_backward(kids + open + 1, kids + count, kids + count + 1);
    kids[open] = tree[c].first;
    kids[open + 1] = tree[c].second;
    ++count;
  }
  Node node;
  node.count = count;
  node.parent = parent;
  node.parent_lane = parent_lane;
  for (int k = 0; k < count; ++k) {
    const LaneBounds l(tree[kids[k]].bounds, root_phi);
    for (int a = 0; a < 3; ++a) {
      node.lo[a][k] = l.lo[a];
      node.hi[a][k] = l.hi[a];
      node.centre[a][k] = l.centre[a];
      node.w[a][k] = l.w[a];
    }
    node.r[k] = l.r;
    node.r2[k] = l.r2;
    node.inv_near[k] = 1.0f / std::max(0.25f * l.r2, FLT_MIN);
    node.phi[k] = l.phi;
    node.cos_o[k] = l.cos_o;
    node.sin_o[k] = l.sin_o;
    node.cos_e[k] = l.cos_e;
    node.one_direction[k] = l.one_direction ? 1.0f : 0.0f;
  }
  for (int k = 0; k < count; ++k) {
    const BinaryNode& c = tree[kids[k]];
    if (c.leaf) {
      node.leaf[k] = true;
      node.child[k] = c.light;
      m_place[c.light] = Place{index, static_cast<std::uint8_t>(k)};
      m_in_tree[c.light] = 1;
    } else {
      node.child[k] = collapse(tree, kids[k], depth + 1, index, k, root_phi);  // m_nodes may grow: `node` is a copy
    }
  }
  m_nodes[index] = node;
  return index;
}

}  // namespace pathlab
