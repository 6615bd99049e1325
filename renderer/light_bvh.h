// Choosing a light by its importance from a reference point through a hierarchy over the lights (Conty
// Estevez and Kulla 2018, "Importance Sampling of Many Lights with Adaptive Tree Splitting"; the form of
// pbrt-v4's BVHLightSampler). Every node bounds its lights by a box around their emitting points, a cone
// around their emission normals and their total power; the importance of a node from a point p with
// receiving normal n is
//   I = Phi cos(theta') cos(theta_i') / max(d^2, r^2),
//   theta'   = max(0, theta_w - theta_o - theta_b),  theta_i' = max(0, theta_i - theta_b),
// d the distance from p to the box's centre, r the radius of the box's bounding sphere, theta_w the angle
// between the cone's axis and the direction from the centre to p, theta_o the cone's half-angle, theta_b
// the half-angle the bounding sphere subtends from p (pi from inside it), theta_i the angle between n and
// the direction to the centre. I = 0 when theta' >= theta_e (the emitters' spread about their normals,
// pi/2 for one-sided diffuse ones) or theta_i' >= pi/2: every angle is bounded from below over the node,
// so a node of importance 0 holds no light that reaches p's side of its surface, and choosing only among
// the others loses nothing. Two exact tests against the box come first: where every normal of the node is
// the same (theta_o = 0), I = 0 when p is behind every point of the box; and I = 0 when the whole box lies
// below p's horizon. A descent that meets a node whose children both have importance 0 (its own bounds
// admitted p, its children's do not) chooses no light, as in pbrt-v4.
//
// Sampling descends from the root choosing a child with probability I_child / (I_0 + I_1), so a light's
// probability is the product of the choices on its path: pmf() recomputes it exactly (the same
// arithmetic) from the path stored for each light, in O(depth). The choice reuses its sample: u is rescaled
// into each chosen child's interval. The tree is built top-down, each split minimising the surface area
// orientation heuristic Kr Phi M_Omega SA over 12 buckets per axis (Conty Estevez and Kulla 2018, eq. 1).
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

#include "math.h"

namespace pathlab {

// A set of emitters bounded in position, emission direction and power. A cone holds every emitter normal
// within theta_o of its axis w; each emitter emits within theta_e of its normal.
struct LightBounds {
  Vec3d lo = Vec3d::Constant(std::numeric_limits<double>::infinity());
  Vec3d hi = Vec3d::Constant(-std::numeric_limits<double>::infinity());
  double phi = 0.0;  // power
  Vec3d w = Vec3d::UnitZ();
  double theta_o = 0.0, theta_e = 0.5 * M_PI;

  // A one-sided planar emitter (normal n) over the box [lo, hi], and an emitter of every direction
  // (a sphere).
  static LightBounds planar(const Vec3d& lo, const Vec3d& hi, const Vec3d& n, double phi);
  static LightBounds omnidirectional(const Vec3d& lo, const Vec3d& hi, double phi);
  void set_cone(const Vec3d& axis, double half_angle, double spread);
  bool empty() const { return !(phi > 0.0); }
  Vec3d centre() const { return 0.5 * (lo + hi); }
};

// The smallest bounds holding both (the cones merged as in Conty Estevez and Kulla 2018, Algorithm 1).
LightBounds merge(const LightBounds& a, const LightBounds& b);

class LightBvh {
 public:
  LightBvh() = default;
  // The tree over `bounds` (each with power > 0), bounds[k] standing for light `ids[k]` of the caller's table.
  LightBvh(const std::vector<LightBounds>& bounds, const std::vector<std::uint32_t>& ids);

  bool empty() const { return m_nodes.empty(); }
  struct Choice {
    std::uint32_t light;
    double pmf;
  };
  // A light chosen by importance from p; u in [0, 1) is rescaled to a fresh uniform for reuse. nullopt when no
  // light reaches p (every importance 0).
  std::optional<Choice> sample(const Vec3& p, const Vec3& n, double& u) const;
  // The probability sample() chooses light `id` from p (0 for a light not in the tree).
  double pmf(const Vec3& p, const Vec3& n, std::uint32_t id) const;

  std::size_t node_count() const { return m_nodes.size(); }
  int depth() const { return m_depth; }

 private:
  // What the importance I of a node needs, in single precision like the points it is evaluated at: the box
  // (rounded outward), its centre and bounding radius, the cone's axis and the cosines and sines of its
  // angles, and the power relative to the root's (so that I stays within float's range).
  struct NodeBounds {
    Vec3 lo, hi, centre, w;
    float r2 = 0, r = 0, phi = 0, cos_o = 1, sin_o = 0, cos_e = 0;
    bool one_direction = false;  // theta_o = 0 and theta_e <= pi/2: the exact back-side test applies
    NodeBounds() = default;
    NodeBounds(const LightBounds& b, double root_phi);
    // I from p with receiving normal n (0: no light of the node reaches p; n = 0: no receiving surface).
    float importance(const Vec3& p, const Vec3& n) const;
  };
  // Depth-first: an interior node's first child follows it, its second is at `second`; a leaf holds `light`.
  struct Node {
    NodeBounds bounds;
    std::uint32_t second = 0, light = 0;
    bool leaf = false;
  };
  struct Item {
    LightBounds bounds;
    std::uint32_t id;
  };
  std::uint32_t build(std::vector<Item>& items, std::size_t begin, std::size_t end, int depth, std::uint64_t trail,
                      double root_phi);
  static std::size_t saoh_split(std::vector<Item>& items, std::size_t begin, std::size_t end, const LightBounds& all,
                                const Vec3d& cmin, const Vec3d& cmax);
  // The probability of an interior node's first child from p (nullopt when both children have importance 0).
  std::optional<double> first_child_probability(std::size_t node, const Vec3& p, const Vec3& n) const;

  static constexpr int kMaxDepth = 64;  // the paths are 64-bit
  static constexpr std::uint32_t kNotInTree = 0xffffffffu;
  std::vector<Node> m_nodes;
  std::vector<std::uint64_t> m_trail;  // per light id: bit k is the choice at depth k (1 = second child)
  std::vector<std::uint32_t> m_leaf;   // per light id: its leaf (kNotInTree)
  int m_depth = 0;
};

}  // namespace pathlab
