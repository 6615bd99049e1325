// Choosing a light by its importance from a reference point through a hierarchy over the lights (Conty
// Estevez and Kulla 2018, "Importance Sampling of Many Lights with Adaptive Tree Splitting"; the form of
// pbrt-v4's BVHLightSampler). Every node bounds its lights by a box around their emitting points, a cone
// around their emission normals and their total power; the importance of a node from a point p with
// receiving normal n is
//   I = Phi cos(theta') cos(theta_i') / d^2,  theta' = max(0, theta_w - theta_o - theta_b),
//   theta_i' = max(0, theta_i - theta_b), outside the box's bounding sphere (radius r), and
//   I = Phi / max(d^2, r^2 / 4) inside it (every angle's bound is 0 there; closer centres still preferred, as
//   pbrt-v4's clamp of d^2 at half the box's diagonal does, but scale-free),
// d the distance from p to the box's centre, r the radius of the box's bounding sphere, theta_w the angle
// between the cone's axis and the direction from the centre to p, theta_o the cone's half-angle, theta_b
// the half-angle the bounding sphere subtends from p (pi from inside it), theta_i the angle between n and
// the direction to the centre. I = 0 when theta' >= theta_e (the emitters' spread about their normals,
// pi/2 for one-sided diffuse ones) or theta_i' >= pi/2: every angle is bounded from below over the node,
// so a node of importance 0 holds no light that reaches p's side of its surface, and choosing only among
// the others loses nothing. Two tests against the box come first: where every normal of the node is the
// same (theta_o = 0), I = 0 when p is behind every point of the box; and I = 0 when the whole box lies below
// p's horizon (each in single precision, a box declared behind only when it is by more than the rounding of
// the test could hide). A descent that meets a node whose children all have importance 0 (its own bounds
// admitted p, its children's do not) chooses no light, as in pbrt-v4.
//
// The tree is built top-down as a binary tree, each split minimising the surface area orientation heuristic
// Kr Phi M_Omega SA over 12 buckets per axis (Conty Estevez and Kulla 2018, eq. 1; pbrt-v4's split), and then
// collapsed into a tree of width 4: starting from a binary node's two children, the child holding the most
// lights is replaced by its two until there are four (or only lights), so a descent takes about half of
// the binary tree's steps and chooses among up to four bounds at each, their importances computed as one
// vector of four lanes. Sampling descends from the root choosing a child with probability I_child / sum of
// its siblings' I, so a light's probability is the product of the choices on its path: pmf() recomputes it
// exactly (the same arithmetic) along the path from the light's node up to the root, in one descent.
// The choice reuses its sample: u is rescaled into the chosen child's interval.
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
  double surface_area() const;  // of the box (0 for an empty one)
};

// The smallest bounds holding both (the cones merged as in Conty Estevez and Kulla 2018, Algorithm 1).
LightBounds merge(const LightBounds& a, const LightBounds& b);

// The orientation measure M_Omega of a cone of normals (half-angle theta_o) whose emitters spread theta_e
// about their normals: the cosine-weighted solid angle of the directions they emit into (Conty Estevez and
// Kulla 2018, eq. 1), theta_w = min(theta_o + theta_e, pi). The split heuristic weighs a node's power by it.
double orientation_measure(double theta_o, double theta_e);

class LightBvh {
 public:
  LightBvh() = default;
  // The tree over `bounds` (each with power > 0), bounds[k] standing for light `ids[k]` of the caller's table.
  LightBvh(const std::vector<LightBounds>& bounds, const std::vector<std::uint32_t>& ids);

  bool empty() const { return m_nodes.empty() && !m_single; }
  struct Choice {
    std::uint32_t light;
    double pmf;
  };
  // A light chosen by importance from p; u in [0, 1) is rescaled to a fresh uniform for reuse. nullopt when no
  // light reaches p (every importance 0).
  std::optional<Choice> sample(const Vec3& p, const Vec3& n, double& u) const;
  // The probability sample() chooses light `id` from p (0 for a light not in the tree).
  double pmf(const Vec3& p, const Vec3& n, std::uint32_t id) const;

  std::size_t node_count() const { return m_nodes.size(); }  // nodes of the wide tree
  int depth() const { return m_depth; }                      // its levels of nodes

 private:
  static constexpr int kWidth = 4;       // children per node
  static constexpr int kSaohDepth = 30;  // binary levels split by the heuristic
  static constexpr int kMaxLevels = 64;  // of either tree (build())
  // A node of the wide tree: its children's bounds lane by lane (structure of arrays), in single precision like
  // the points they are evaluated at: each child's box (rounded outward), its centre and bounding radius, its
  // cone's axis and the cosines and sines of its angles, and its power relative to the root's (so that I stays
  // within float's range). A lane without a child has phi = 0, so importance 0.
  struct Node {
    float lo[3][kWidth]{}, hi[3][kWidth]{}, centre[3][kWidth]{}, w[3][kWidth]{};
    float r[kWidth]{}, r2[kWidth]{}, phi[kWidth]{}, cos_o[kWidth]{}, sin_o[kWidth]{}, cos_e[kWidth]{};
    float inv_near[kWidth]{};  // 1 / max(r^2 / 4, FLT_MIN): the clamp of 1 / d^2 inside the bounding sphere
    // 1 where theta_o = 0 and theta_e <= pi/2: the back-side test against the box applies
    float one_direction[kWidth]{};
    std::uint32_t child[kWidth]{};  // a node's index, or a light's id where `leaf`
    bool leaf[kWidth]{};
    int count = 0;             // children, 2 to kWidth, in lanes [0, count)
    std::uint32_t parent = 0;  // the node holding this one (the root: 0), in its lane parent_lane
    int parent_lane = 0;
  };
  // The binary tree of the build, in double precision.
  struct BinaryNode {
    LightBounds bounds;
    std::uint32_t first = 0, second = 0, light = 0;
    std::uint32_t lights = 0;  // under it
    bool leaf = false;
  };
  struct Item {
    LightBounds bounds;
    std::uint32_t id;
  };
  static std::uint32_t build(std::vector<BinaryNode>& tree, std::vector<Item>& items, std::size_t begin,
                             std::size_t end, int depth);
  static std::size_t saoh_split(std::vector<Item>& items, std::size_t begin, std::size_t end, const LightBounds& all,
                                const Vec3d& cmin, const Vec3d& cmax);
  // The wide node of binary node b (an interior one) at `depth`, held by node `parent` in its lane parent_lane.
  std::uint32_t collapse(const std::vector<BinaryNode>& tree, std::uint32_t b, int depth, std::uint32_t parent,
                         int parent_lane, double root_phi);
  // I of each of the node's children from p with receiving normal n (has_normal: n is not 0), 0 in unused lanes.
  static void importances(const Node& node, const Vec3& p, const Vec3& n, bool has_normal, float out[kWidth]);
  static void importances4(const Node& node, int h, const Vec3& p, const Vec3& n, bool has_normal, float out[4]);

  std::vector<Node> m_nodes;
  struct Place {
    std::uint32_t node = 0;
    std::uint8_t lane = 0;
  };
  std::vector<Place> m_place;             // per light id: the node holding it and its lane there
  std::vector<std::uint8_t> m_in_tree;    // per light id: 1 when the tree holds it
  std::optional<std::uint32_t> m_single;  // the light of a one-light tree (no node: chosen with probability 1)
  int m_depth = 0;
};

}  // namespace pathlab
