// The light-choice study and pbrt-v4's light tree (light_choice.h).
#include "light_choice.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "config.h"
#include "sampling.h"

namespace pathlab::experiments {

namespace {
double safe_root(double x) { return std::sqrt(std::max(0.0, x)); }
// cos and sin of a - b, clamped at a - b = 0 (a <= b exactly when cos a >= cos b).
double cos_minus(double sin_a, double cos_a, double sin_b, double cos_b) {
  return cos_a > cos_b ? 1.0 : cos_a * cos_b + sin_a * sin_b;
}
double sin_minus(double sin_a, double cos_a, double sin_b, double cos_b) {
  return cos_a > cos_b ? 0.0 : sin_a * cos_b - cos_a * sin_b;
}
// The split cost of pbrt-v4's builder: Phi M_Omega Kr SA.
double split_cost(const LightBounds& b, double kr) {
  return b.phi * orientation_measure(b.theta_o, b.theta_e) * kr * b.surface_area();
}
}  // namespace

ReferenceLightTree::ReferenceLightTree(const LightSet& lights) : m_leaf(lights.lights().size(), -1) {
  std::vector<Item> items;
  for (std::size_t k = 0; k < lights.bvh_bounds().size(); ++k)
    items.push_back({lights.bvh_bounds()[k], lights.bvh_ids()[k]});
  if (!items.empty()) build(items, 0, static_cast<int>(items.size()), -1);
}

int ReferenceLightTree::build(std::vector<Item>& items, int begin, int end, int parent) {
  const auto index = static_cast<int>(m_nodes.size());
  m_nodes.push_back({});
  m_nodes[index].parent = parent;
  if (end - begin == 1) {
    m_nodes[index].bounds = items[begin].bounds;
    m_nodes[index].light = items[begin].id;
    m_leaf[items[begin].id] = index;
    return index;
  }
  LightBounds all;
  Vec3d cmin = Vec3d::Constant(std::numeric_limits<double>::infinity()), cmax = -cmin;
  for (int k = begin; k < end; ++k) {
    all = merge(all, items[k].bounds);
    cmin = cmin.cwiseMin(items[k].bounds.centre());
    cmax = cmax.cwiseMax(items[k].bounds.centre());
  }
  constexpr int kBuckets = 12;
  auto bucket_of = [&](const Item& it, int axis) {
    const auto b = static_cast<int>(kBuckets * ((it.bounds.centre()[axis] - cmin[axis]) / (cmax[axis] - cmin[axis])));
    return std::min(b, kBuckets - 1);
  };
  const Vec3d extent = all.hi - all.lo;
  double best = std::numeric_limits<double>::infinity();
  int best_axis = -1, best_bucket = -1;
  for (int axis = 0; axis < 3; ++axis) {
    if (!(cmax[axis] > cmin[axis])) continue;
    std::array<LightBounds, kBuckets> bucket;
    for (int k = begin; k < end; ++k) {
      const int b = bucket_of(items[k], axis);
      bucket[b] = merge(bucket[b], items[k].bounds);
    }
    const double kr = extent.maxCoeff() / extent[axis];
    for (int i = 1; i < kBuckets - 1; ++i) {  // pbrt-v4 starts at 1: the first bucket is never split off alone
      LightBounds below, above;
      for (int j = 0; j <= i; ++j) below = merge(below, bucket[j]);
      for (int j = i + 1; j < kBuckets; ++j) above = merge(above, bucket[j]);
      if (below.empty() || above.empty()) continue;  // pbrt's cost is NaN there (an empty cone): never chosen
      const double cost = split_cost(below, kr) + split_cost(above, kr);
      if (cost > 0.0 && cost < best) {
        best = cost;
        best_axis = axis;
        best_bucket = i;
      }
    }
  }
  int mid = (begin + end) / 2;
  if (best_axis >= 0) {
    const auto at = std::partition(items.begin() + begin, items.begin() + end,
                                   [&](const Item& it) { return bucket_of(it, best_axis) <= best_bucket; });
    const auto split = static_cast<int>(at - items.begin());
    if (split != begin && split != end) mid = split;
  }
  const int first = build(items, begin, mid, index);
  const int second = build(items, mid, end, index);
  m_nodes[index].bounds = all;
  m_nodes[index].first = first;
  m_nodes[index].second = second;
  return index;
}

namespace {
// pbrt-v4's importance (the class comment).
double pbrt_importance(const LightBounds& b, const Vec3d& x, const Vec3d& n) {
  const Vec3d c = b.centre(), v = x - c;
  const double dist2 = v.squaredNorm();
  const double d2 = std::max(dist2, (b.hi - b.lo).norm() / 2.0);
  const Vec3d wi = dist2 > 0.0 ? Vec3d(v / std::sqrt(dist2)) : b.w;  // pbrt normalises x - c (undefined at c)
  const double cos_w = b.w.dot(wi), sin_w = safe_root(1.0 - cos_w * cos_w);
  const double r2 = (b.hi - c).squaredNorm();
  const double cos_b = dist2 < r2 ? -1.0 : safe_root(1.0 - r2 / dist2), sin_b = safe_root(1.0 - cos_b * cos_b);
  const double cos_o = std::cos(b.theta_o), sin_o = safe_root(1.0 - cos_o * cos_o);
  const double cos_x = cos_minus(sin_w, cos_w, sin_o, cos_o), sin_x = sin_minus(sin_w, cos_w, sin_o, cos_o);
  const double cos_p = cos_minus(sin_x, cos_x, sin_b, cos_b);
  if (cos_p <= std::cos(b.theta_e)) return 0.0;
  double importance = b.phi * cos_p / d2;
  if (n.squaredNorm() > 0.0) {
    const double cos_i = std::abs(wi.dot(n)), sin_i = safe_root(1.0 - cos_i * cos_i);
    importance *= cos_minus(sin_i, cos_i, sin_b, cos_b);
  }
  return std::max(importance, 0.0);
}

// max over the box's corners k of v.(k - x).
double farthest_along(const LightBounds& b, const Vec3d& v, const Vec3d& x) {
  double dot = 0.0;
  for (int a = 0; a < 3; ++a) dot += std::max(v[a] * (b.hi[a] - x[a]), v[a] * (b.lo[a] - x[a]));
  return dot;
}

// renderer/light_bvh.h's importance in double, by angles.
double pathlab_importance(const LightBounds& b, const Vec3d& x, const Vec3d& n) {
  const bool has_n = n.squaredNorm() > 0.0;
  // The exact culls: a box wholly behind emitters that all face w, or wholly below the horizon.
  if (b.theta_o == 0.0 && b.theta_e <= 0.5 * M_PI && farthest_along(b, -b.w, x) <= 0.0) return 0.0;
  if (has_n && farthest_along(b, n, x) <= 0.0) return 0.0;
  const Vec3d c = b.centre(), v = x - c;
  const double dd = v.squaredNorm(), r2 = (b.hi - c).squaredNorm();
  if (dd <= r2) return b.phi / std::max(dd, r2 / 4.0);  // every angle's bound is 0 inside
  const Vec3d wi = v / std::sqrt(dd);                   // from the centre to x
  const double theta_b = std::asin(std::min(1.0, std::sqrt(r2 / dd)));
  const double theta_w = std::acos(std::clamp(b.w.dot(wi), -1.0, 1.0));
  const double theta_i = has_n ? std::acos(std::clamp(-n.dot(wi), -1.0, 1.0)) : 0.0;
  const double emit = std::max(0.0, theta_w - std::min(b.theta_o + theta_b, M_PI));  // theta'
  const double in = std::max(0.0, theta_i - theta_b);                                // theta_i'
  if (!(emit < b.theta_e) || !(in < 0.5 * M_PI)) return 0.0;
  return b.phi * std::cos(emit) * std::cos(in) / dd;
}

// Cycles' two bounds (the class comment), by angles: theta_u the largest angle between the direction to the
// box's centre and to its corners (pi from inside the box), d clamped at half the box's bounding radius, the
// receiving surface one-sided.
ReferenceLightTree::Importance cycles_importance(const LightBounds& b, const Vec3d& x, const Vec3d& n) {
  const bool has_n = n.squaredNorm() > 0.0;
  const Vec3d c = b.centre(), to_c = c - x;
  if (has_n && !(n.dot(to_c) + n.cwiseAbs().dot((b.hi - c).cwiseAbs()) > 0.0)) return {};  // wholly below
  const double dist = to_c.norm();
  const Vec3d u = dist > 0.0 ? Vec3d(to_c / dist) : -b.w;  // from x toward the centre
  double theta_u = 0.0;
  if ((x.array() > b.lo.array()).all() && (x.array() < b.hi.array()).all()) {
    theta_u = M_PI;
  } else {
    for (int k = 0; k < 8; ++k) {
      const Vec3d corner((k & 1) ? b.hi.x() : b.lo.x(), (k & 2) ? b.hi.y() : b.lo.y(), (k & 4) ? b.hi.z() : b.lo.z());
      const Vec3d to_corner = corner - x;
      const double len = to_corner.norm();
      if (len > 0.0) theta_u = std::max(theta_u, std::acos(std::clamp(u.dot(to_corner / len), -1.0, 1.0)));
    }
  }
  const double d = std::max(dist, 0.5 * (c - b.hi).norm());
  const double theta_i = has_n ? std::acos(std::clamp(u.dot(n), -1.0, 1.0)) : 0.0;
  const double theta = std::acos(std::clamp(b.w.dot(-u), -1.0, 1.0));  // the cone's axis against x - c
  const double in_max = has_n ? std::cos(std::max(0.0, theta_i - theta_u)) : 1.0;
  if (in_max < 0.0) return {};
  const double out = std::max(0.0, theta - theta_u - b.theta_o);
  if (!(out < b.theta_e) && !(b.theta_o + b.theta_e > M_PI)) return {};  // invisible
  ReferenceLightTree::Importance I{b.phi * in_max * std::cos(out) / (d * d), 0.0};
  const double in_min = has_n ? std::max(0.0, std::cos(std::min(M_PI, theta_i + theta_u))) : 1.0;
  if (b.theta_e - b.theta_o >= 0.0 && theta <= 0.5 * M_PI && theta_u <= 0.5 * M_PI &&
      theta + theta_u <= b.theta_e - b.theta_o)
    I.lower = b.phi * in_min * std::cos(theta + theta_u + b.theta_o) / (d * d);
  return I;
}
}  // namespace

ReferenceLightTree::Importance ReferenceLightTree::importance(const LightBounds& b, const Vec3d& x, const Vec3d& n,
                                                              Rule rule) {
  if (rule == Rule::Pbrt) return {pbrt_importance(b, x, n), 0.0};
  if (rule == Rule::Pathlab) return {pathlab_importance(b, x, n), 0.0};
  return cycles_importance(b, x, n);
}

double ReferenceLightTree::pmf(const Vec3d& x, const Vec3d& n, std::uint32_t light, Rule rule) const {
  if (light >= m_leaf.size() || m_leaf[light] < 0) return 0.0;
  int node = m_leaf[light];
  if (m_nodes[node].parent < 0) return importance(m_nodes[node].bounds, x, n, rule).upper > 0.0 ? 1.0 : 0.0;
  double p = 1.0;
  for (; m_nodes[node].parent >= 0; node = m_nodes[node].parent) {
    const Node& up = m_nodes[m_nodes[node].parent];
    const Importance a = importance(m_nodes[up.first].bounds, x, n, rule);
    const Importance b = importance(m_nodes[up.second].bounds, x, n, rule);
    const bool first = node == up.first;
    const Importance& mine = first ? a : b;
    const Importance& other = first ? b : a;
    const double upper = a.upper + b.upper;
    if (!(mine.upper > 0.0) || !(upper > 0.0)) return 0.0;
    if (rule != Rule::Cycles) {
      p *= mine.upper / upper;
      continue;
    }
    // The mean of the two bounds' choices; where both lower bounds are 0, the lower one's choice is the
    // upper bound's support (Cycles': 1/2 each where both are positive).
    const double lower = a.lower + b.lower;
    const double by_lower =
        lower > 0.0 ? mine.lower / lower : 0.5 * ((mine.upper > 0.0 ? 1.0 : 0.0) + (other.upper > 0.0 ? 0.0 : 1.0));
    p *= 0.5 * (mine.upper / upper + by_lower);
  }
  return p;
}

namespace {
constexpr int kSelections = 6;
// One first hit's figures: sum_l E_l, and per selection sum_l E_l^2 / p_l (over p_l > 0) and the misses.
struct PointResult {
  bool hit = false;
  double mean = 0.0;
  std::array<double, kSelections> second{};
  std::array<std::uint64_t, kSelections> misses{};
};

// E_l of light `light` at x (normal n) by the midpoint rule `rule` (offsets in its edge parameters).
double contribution(const Light& light, const std::vector<Vec2>& rule, const Vec3d& x, const Vec3d& n) {
  const Vec3d nl = light.n.cast<double>();
  double sum = 0.0;
  for (const Vec2& u : rule) {
    const Vec2 b = light.kind == Light::Kind::Triangle ? sample_uniform_triangle(u) : u;
    const Vec3d d = (light.a + b.x() * light.e1 + b.y() * light.e2).cast<double>() - x;
    const double dist2 = d.squaredNorm();
    if (!(dist2 > 0.0)) continue;
    const Vec3d w = d / std::sqrt(dist2);
    sum += std::max(0.0, n.dot(w)) * std::max(0.0, -nl.dot(w)) / dist2;
  }
  return static_cast<double>(light.Le.mean()) * sum * light.area / static_cast<double>(rule.size());
}

PointResult study_point(const Scene& scene, const ReferenceLightTree& reference, const std::vector<Vec2>& rule,
                        const Ray& ray) {
  PointResult r;
  const auto h = scene.intersect(ray);
  if (!h) return r;
  r.hit = true;
  const LightSet& set = scene.light_set();
  const Vec3 n = face_toward(h->ng, -ray.d);
  const Vec3d x = h->p.cast<double>(), nd = n.cast<double>();
  std::vector<double> E(set.lights().size(), 0.0);
  for (std::size_t l = 0; l < E.size(); ++l) r.mean += E[l] = contribution(set.lights()[l], rule, x, nd);
  if (!(r.mean > 0.0)) return r;
  using Rule = ReferenceLightTree::Rule;
  for (std::size_t l = 0; l < E.size(); ++l) {
    if (!(E[l] > 0.0)) continue;
    const auto id = static_cast<std::uint32_t>(l);
    const std::array<double, kSelections> p = {set.selection_pmf(id, LightSelection::Uniform, h->p, n),
                                               set.selection_pmf(id, LightSelection::Power, h->p, n),
                                               set.selection_pmf(id, LightSelection::Bvh, h->p, n),
                                               reference.pmf(x, nd, id, Rule::Pbrt),
                                               reference.pmf(x, nd, id, Rule::Pathlab),
                                               reference.pmf(x, nd, id, Rule::Cycles)};
    for (int s = 0; s < kSelections; ++s) {
      if (p[s] > 0.0)
        r.second[s] += E[l] * E[l] / p[s];
      else
        ++r.misses[s];
    }
  }
  return r;
}
}  // namespace

ChoiceStudy study_light_choice(const Scene& scene, int width, int height, int k) {
  const LightSet& set = scene.light_set();
  for (const Light& l : set.lights())
    if (l.kind != Light::Kind::Triangle && l.kind != Light::Kind::Quad)
      throw ConfigError(
          "light-choice: expected a scene whose lights are all triangles and quads (a sphere or the "
          "background emits here)");
  if (set.empty()) throw ConfigError("light-choice: expected a scene with lights");
  const ReferenceLightTree reference(set);
  // The rule's points on each light, as offsets in its (e1, e2) parameters, each standing for area / k^2.
  std::vector<Vec2> rule;
  for (int j = 0; j < k; ++j)
    for (int i = 0; i < k; ++i)
      rule.emplace_back((static_cast<float>(i) + 0.5f) / k, (static_cast<float>(j) + 0.5f) / k);
  std::vector<PointResult> result(static_cast<std::size_t>(width) * height);
  tbb::parallel_for(std::size_t{0}, result.size(), [&](std::size_t at) {
    const auto px = static_cast<int>(at % width), py = static_cast<int>(at / width);
    result[at] = study_point(scene, reference, rule, scene.camera().generate_ray(px + 0.5f, py + 0.5f, width, height));
  });
  ChoiceStudy study;
  study.rows = {{"uniform"},
                {"power"},
                {"bvh"},
                {"pbrt-v4's tree and importance"},
                {"pbrt-v4's tree, pathlab's importance"},
                {"pbrt-v4's tree, Cycles' two bounds"}};
  for (const PointResult& r : result) {  // in pixel order: the sums do not depend on the threads
    if (!r.hit) continue;
    if (!(r.mean > 0.0)) {
      ++study.points_without;
      continue;
    }
    ++study.points;
    for (int s = 0; s < kSelections; ++s) {
      const double excess = r.second[s] / (r.mean * r.mean) - 1.0;
      study.rows[s].mean_relative_variance += excess;
      study.rows[s].weighted_variance += r.mean * r.mean * excess;
      study.rows[s].misses += r.misses[s];
    }
  }
  for (ChoiceRow& row : study.rows)
    if (study.points > 0) row.mean_relative_variance /= study.points;
  return study;
}

}  // namespace pathlab::experiments
