#include "light_bvh.h"

#include <algorithm>
#include <array>
#include <cfloat>
#include <cmath>

namespace pathlab {

namespace {
// An angle in [0, pi] by its cosine and (non-negative) sine, so that sums and differences need no
// trigonometric call.
struct Angle {
  float c = 1.0f, s = 0.0f;
  static Angle of_cos(float c) {
    c = std::clamp(c, -1.0f, 1.0f);
    return {c, std::sqrt(std::max(0.0f, 1.0f - c * c))};
  }
};
// min(a + b, pi): a + b <= pi exactly when cos b >= cos(pi - a) = -cos a.
Angle sum_at_most_pi(Angle a, Angle b) {
  if (b.c < -a.c) return {-1.0f, 0.0f};
  return {a.c * b.c - a.s * b.s, a.s * b.c + a.c * b.s};
}
// max(a - b, 0): a <= b exactly when cos a >= cos b.
Angle difference_at_least_0(Angle a, Angle b) {
  if (a.c >= b.c) return {1.0f, 0.0f};
  return {a.c * b.c + a.s * b.s, a.s * b.c - a.c * b.s};
}

// The largest of v.(c - p) over the corners c of the box [lo, hi], in double (exact but for the last
// rounding, as the inputs are floats): at most 0 when the whole box lies on the far side of the plane through p
// normal to v.
double max_ahead(const Vec3& lo, const Vec3& hi, const Vec3& v, const Vec3& p) {
  double ahead = 0.0;
  for (int k = 0; k < 3; ++k)
    ahead +=
        static_cast<double>(v[k]) * (static_cast<double>(v[k] >= 0.0f ? hi[k] : lo[k]) - static_cast<double>(p[k]));
  return ahead;
}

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

// The orientation measure M_Omega of a cone of normals (half-angle theta_o) whose emitters spread theta_e
// about their normals: the cosine-weighted solid angle of the directions they emit into (Conty Estevez and
// Kulla 2018, eq. 1), theta_w = min(theta_o + theta_e, pi).
double orientation_measure(double theta_o, double theta_e) {
  const double theta_w = std::min(theta_o + theta_e, M_PI);
  return 2.0 * M_PI * (1.0 - std::cos(theta_o)) +
         0.5 * M_PI *
             (2.0 * theta_w * std::sin(theta_o) - std::cos(theta_o - 2.0 * theta_w) -
              2.0 * theta_o * std::sin(theta_o) + std::cos(theta_o));
}

double surface_area(const LightBounds& b) {
  const Vec3d d = (b.hi - b.lo).cwiseMax(0.0);
  return 2.0 * (d.x() * d.y() + d.y() * d.z() + d.z() * d.x());
}

// The cost of a node in the surface area orientation heuristic, Kr of the parent's box along the split axis.
double node_cost(const LightBounds& b, double kr) {
  return b.empty() ? 0.0 : kr * b.phi * orientation_measure(b.theta_o, b.theta_e) * surface_area(b);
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

LightBvh::NodeBounds::NodeBounds(const LightBounds& b, double root_phi) {
  for (int k = 0; k < 3; ++k) {
    lo[k] = round_down(b.lo[k]);
    hi[k] = round_up(b.hi[k]);
  }
  centre = 0.5f * (lo + hi);
  // The bounding sphere about the (rounded) centre holds the box: its farthest corner, with a margin for
  // float's rounding.
  r = (hi - centre).cwiseMax(centre - lo).norm() * (1.0f + 0x1p-20f);
  r2 = r * r;
  w = b.w.cast<float>().normalized();
  phi = static_cast<float>(b.phi / root_phi);
  cos_o = static_cast<float>(std::cos(b.theta_o));
  sin_o = static_cast<float>(std::sin(b.theta_o));
  cos_e = static_cast<float>(std::cos(b.theta_e));
  one_direction = b.theta_o == 0.0 && b.theta_e <= 0.5 * M_PI;
}

// The importance I of the file comment. Exact for the box where the cone is one direction (coplanar or
// parallel emitters, theta_o = 0): none emits toward p when p is behind every point of the box; and for any
// node, nothing of it is above p's horizon when the whole box is below it. The angle bounds after them use
// the box's bounding sphere and cannot see either. With relative powers (<= 1) and squared distances held at
// or above FLT_MIN, I stays finite.
float LightBvh::NodeBounds::importance(const Vec3& p, const Vec3& n) const {
  if (!(phi > 0.0f)) return 0.0f;
  const bool has_normal = n.squaredNorm() > 0.0f;
  if (one_direction && max_ahead(lo, hi, -w, p) <= 0.0) return 0.0f;
  if (has_normal && max_ahead(lo, hi, n, p) <= 0.0) return 0.0f;
  const Vec3 d = p - centre;
  const float d2 = std::max(d.squaredNorm(), FLT_MIN);
  // From inside the bounding sphere every angle's lower bound is 0.
  if (d2 <= r2) return phi / std::max(r2, FLT_MIN);
  const float inv_d = 1.0f / std::sqrt(d2);
  const float sin_b = std::min(1.0f, r * inv_d);
  const Angle b{std::sqrt(std::max(0.0f, 1.0f - sin_b * sin_b)), sin_b};  // theta_b
  const Angle emit =
      difference_at_least_0(Angle::of_cos(w.dot(d) * inv_d), sum_at_most_pi({cos_o, sin_o}, b));  // theta'
  if (emit.c <= cos_e) return 0.0f;
  float importance = phi * emit.c * (inv_d * inv_d);
  if (has_normal) {
    const Angle in = difference_at_least_0(Angle::of_cos(-n.dot(d) * inv_d), b);  // theta_i'
    if (!(in.c > 0.0f)) return 0.0f;
    importance *= in.c;
  }
  return importance;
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
  m_trail.assign(static_cast<std::size_t>(largest) + 1, 0);
  m_leaf.assign(static_cast<std::size_t>(largest) + 1, kNotInTree);
  m_nodes.reserve(2 * items.size() - 1);
  double root_phi = 0.0;
  for (const Item& it : items) root_phi += it.bounds.phi;
  build(items, 0, items.size(), 0, 0, root_phi);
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

// Splits by the surface area orientation heuristic (saoh_split), down to single lights; below depth 32, or
// where no bucket boundary separates the centroids, at the median of the widest centroid axis instead, so no
// path is deeper than 64.
std::uint32_t LightBvh::build(std::vector<Item>& items, std::size_t begin, std::size_t end, int depth,
                              std::uint64_t trail, double root_phi) {
  const auto index = static_cast<std::uint32_t>(m_nodes.size());
  m_nodes.emplace_back();
  m_depth = std::max(m_depth, depth);
  if (end - begin == 1) {
    const Item& it = items[begin];
    m_nodes[index] = {NodeBounds(it.bounds, root_phi), 0, it.id, true};
    m_trail[it.id] = trail;
    m_leaf[it.id] = index;
    return index;
  }
  LightBounds all;
  Vec3d cmin = Vec3d::Constant(std::numeric_limits<double>::infinity()), cmax = -cmin;
  for (std::size_t k = begin; k < end; ++k) {
    all = merge(all, items[k].bounds);
    cmin = cmin.cwiseMin(items[k].bounds.centre());
    cmax = cmax.cwiseMax(items[k].bounds.centre());
  }
  std::size_t mid = depth < 32 ? saoh_split(items, begin, end, all, cmin, cmax) : begin;
  if (mid == begin || mid == end) {
    int axis = 0;
    (cmax - cmin).maxCoeff(&axis);
    mid = begin + (end - begin) / 2;
    std::nth_element(
        items.begin() + static_cast<std::ptrdiff_t>(begin), items.begin() + static_cast<std::ptrdiff_t>(mid),
        items.begin() + static_cast<std::ptrdiff_t>(end),
        [axis](const Item& a, const Item& b) { return a.bounds.centre()[axis] < b.bounds.centre()[axis]; });
  }
  m_nodes[index].bounds = NodeBounds(all, root_phi);
  build(items, begin, mid, depth + 1, trail, root_phi);
  const std::uint32_t second = build(items, mid, end, depth + 1, trail | (std::uint64_t{1} << depth), root_phi);
  m_nodes[index].second = second;
  return index;
}

std::optional<double> LightBvh::first_child_probability(std::size_t node, const Vec3& p, const Vec3& n) const {
  const double i0 = m_nodes[node + 1].bounds.importance(p, n),
               i1 = m_nodes[m_nodes[node].second].bounds.importance(p, n);
  const double total = i0 + i1;
  if (!(total > 0.0) || !std::isfinite(total)) return std::nullopt;
  return i0 / total;
}

std::optional<LightBvh::Choice> LightBvh::sample(const Vec3& p, const Vec3& n, double& u) const {
  if (m_nodes.empty()) return std::nullopt;
  std::size_t at = 0;
  double pmf = 1.0;
  while (!m_nodes[at].leaf) {
    const auto p0 = first_child_probability(at, p, n);
    if (!p0) return std::nullopt;
    if (u < *p0) {
      u /= *p0;
      pmf *= *p0;
      at += 1;
    } else {
      u = (u - *p0) / (1.0 - *p0);
      pmf *= 1.0 - *p0;
      at = m_nodes[at].second;
    }
    u = std::min(u, 0x1.fffffffffffffp-1);
  }
  return Choice{m_nodes[at].light, pmf};
}

double LightBvh::pmf(const Vec3& p, const Vec3& n, std::uint32_t id) const {
  if (id >= m_leaf.size() || m_leaf[id] == kNotInTree) return 0.0;
  const std::uint64_t trail = m_trail[id];
  std::size_t at = 0;
  double pmf = 1.0;
  for (int depth = 0; !m_nodes[at].leaf; ++depth) {
    const auto p0 = first_child_probability(at, p, n);
    if (!p0) return 0.0;
    if ((trail >> depth) & 1u) {
      pmf *= 1.0 - *p0;
      at = m_nodes[at].second;
    } else {
      pmf *= *p0;
      at += 1;
    }
  }
  return pmf;
}

}  // namespace pathlab
