// How well a light selection chooses, measured apart from the rest of a render (`pathlab light-choice`).
//
// At the camera's first hits x (normal n faced toward the camera), each light l's unshadowed direct
// contribution
//   E_l = int_l Le_l max(0, n.w) max(0, -n_l.w) / d^2 dA      (w the unit direction from x to the light point)
// by a K x K midpoint rule over the light (a quad's parallelogram, a triangle's square mapped onto it), and for
// each selection p the relative second moment of the one-light estimator E_l / p_l,
//   R = (sum_l E_l^2 / p_l) / (sum_l E_l)^2,
// which is 1 for the ideal choice p_l = E_l / sum E and larger for any other: R - 1 is the estimator's variance
// relative to its squared mean. Occlusion is left out, as no selection sees it, and so is the sampling within
// the chosen light: this is the choice alone. The points are the camera's first hits through the centres of a
// grid of pixels; each point's figure is exact up to the rule's error, the same for every selection, so
// selections are compared point by point without sampling noise. A light with E_l > 0 and p_l = 0 is a miss:
// the selection would be biased there.
//
// The selections: uniform, power, bvh (renderer/light_bvh.h), and on pbrt-v4's binary tree over the same lights
// and bounds (ReferenceLightTree) its own rule, pathlab's importance and Cycles' two-bound rule: a difference
// between bvh and the second is the trees' (pbrt's binary tree against the width-4 collapse of pathlab's), one
// between the first two the importances'; the third is Cycles' rule.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "lights.h"
#include "math.h"
#include "scene.h"

namespace pathlab::experiments {

// pbrt-v4's light BVH (src/pbrt/lightsamplers.{h,cpp} of mmp/pbrt-v4, BVHLightSampler), rebuilt from its
// description to compare choices, in double precision and without its 16-bit quantisation of the bounds (which
// rounds them outward by at most 1/65535 of the lights' extent):
//   - a binary tree built top-down over the lights' bounds; each node split at one of the boundaries after
//     buckets 1 to 10 of 12 buckets of the centroids per axis (not after bucket 0), minimising the sum over the
//     two sides of Phi M_Omega Kr SA (Kr the node's largest extent over the axis'); where no split is found, or
//     the partition leaves a side empty, at the middle of the range in its current order;
//   - the importance of a node from x with normal n: d^2 = max(|x - c|^2, |diagonal| / 2) (c the box's centre;
//     a length compared with an area, so it depends on the scene's unit), theta' = theta_w - theta_o - theta_b
//     and theta_i' = theta_i - theta_b clamped at 0 through their cosines, theta_b from the box's bounding sphere
//     (every direction from inside it), I = 0 where cos theta' <= cos theta_e, and I = Phi cos theta'
//     |cos theta_i'| / d^2 with theta_i from |n.w| (both sides of the receiving surface);
//   - a light's probability the product, down its path, of I_child / (I_child + I_sibling); a one-light tree's
//     light 1 where its importance is positive.
// Two variants on the same tree separate the rules: `Rule::Pathlab`, the importance as renderer/light_bvh.h
// takes it (d^2 clamped at r^2 / 4 inside the bounding sphere, one-sided receiving, I = 0 for a box wholly below
// the horizon or behind emitters that all face one way), and `Rule::Cycles`, Cycles' choice
// (intern/cycles/kernel/light/tree.h, after Conty Estevez and Kulla): theta_u the largest angle from the
// direction to the box's centre to its corners (pi from inside the box), d clamped at half the bounding radius,
// besides the upper bound of a node's contribution a lower bound with every angle at its largest (theta_w +
// theta_o + theta_u for the emitter, theta_i + theta_u for the receiver; 0 past theta_e), and each child chosen
// with the mean of the two probabilities the bounds give (the upper bound's support where both lower bounds
// are 0). Cycles treats a single emitter with bounds of its own (the distances to its vertices); here a leaf
// takes the node formula over its light's box.
class ReferenceLightTree {
 public:
  enum class Rule { Pbrt, Pathlab, Cycles };
  explicit ReferenceLightTree(const LightSet& lights);
  // The probability of choosing light entry `light` from x with normal n (0 for a light not in the tree).
  double pmf(const Vec3d& x, const Vec3d& n, std::uint32_t light, Rule rule = Rule::Pbrt) const;
  // A node's importance by `rule`: the upper bound, and the lower bound (Cycles only; else 0).
  struct Importance {
    double upper = 0.0, lower = 0.0;
  };
  static Importance importance(const LightBounds& b, const Vec3d& x, const Vec3d& n, Rule rule = Rule::Pbrt);
  std::size_t nodes() const { return m_nodes.size(); }

 private:
  struct Node {
    LightBounds bounds;
    int first = -1, second = -1, parent = -1;
    std::uint32_t light = 0;
  };
  struct Item {
    LightBounds bounds;
    std::uint32_t id;
  };
  int build(std::vector<Item>& items, int begin, int end, int parent);
  std::vector<Node> m_nodes;
  std::vector<int> m_leaf;  // per light entry: its leaf node, or -1
};

struct ChoiceRow {
  std::string selection;
  double mean_relative_variance = 0.0;  // R - 1, mean over the points
  double weighted_variance = 0.0;       // sum over the points of (sum E)^2 (R - 1): the choice's total variance
  std::uint64_t misses = 0;             // (point, light) pairs with E_l > 0 and p_l = 0
};
struct ChoiceStudy {
  int points = 0;               // first hits with some direct light
  int points_without = 0;       // first hits lit by no light (E = 0 for all: left out)
  std::vector<ChoiceRow> rows;  // uniform, power, bvh, then pbrt-v4's tree by Rule::Pbrt, Pathlab, Cycles
};
// The study over the first hits of a width x height grid of pixel centres (the camera's aspect kept by the
// caller), with a k x k rule per light. Raises ConfigError for a scene whose lights are not all triangles and
// quads.
ChoiceStudy study_light_choice(const Scene& scene, int width, int height, int k);

}  // namespace pathlab::experiments
