// The SD-tree of practical path guiding (Müller, Gross and Novák 2017): a binary tree over space whose
// leaves each hold quadtrees over the sphere of directions, learnt from the incident radiance that earlier
// samples found.
//
// Directions map to the unit square by the cylindrical (equal-area) map
//   (u, v) = ((cos theta + 1) / 2, phi / (2 pi)),   d omega = 4 pi du dv,
// so a density p on the square is p / (4 pi) per unit solid angle.
#pragma once

#include <algorithm>
#include <array>
#include <cstdint>
#include <vector>

#include "../../algorithm.h"
#include "../../math.h"

namespace pathlab::guiding {

Vec2 direction_to_square(const Vec3& d);
Vec3 square_to_direction(const Vec2& u);
inline constexpr float kInvFourPi = 1.0f / (4.0f * kPi);

// A quadtree over the unit square (a D-tree) that records. Each node holds its four quadrants' energies and
// children (0: the quadrant is a leaf); quadrant q covers x in [qx/2, (qx+1)/2), y in [qy/2, (qy+1)/2) of its
// node, q = qx + 2 qy. Recording adds a value to every quadrant on a point's path, so a quadrant's energy is
// the sum of the values recorded inside it. What it recorded is sampled through a DTreeDensity.
class DTree {
 public:
  static constexpr int kMaxDepth = 20;

  DTree();  // the root alone: four leaf quadrants without energy

  void record(Vec2 u, double value);
  // The directional box filter (Müller 2019): the value spread over a square box as large as the leaf cell
  // that holds u, centred on u and clipped to the unit square, each cell receiving the share of the box it
  // overlaps; the value's total is kept.
  void record_box(Vec2 u, double value);
  double energy() const { return m_total; }
  std::uint64_t records() const { return m_records; }

  // The structure that records the next iteration, from this tree's energies (Müller et al., sec. 5.1): a
  // quadrant holding more than `rho` of the total energy is subdivided, a quadrant this tree refined is
  // assumed to hold its energy in its children's proportions and a leaf quadrant in four equal parts,
  // down to kMaxDepth and up to `max_nodes` nodes. Its energies are zero. A tree without energy keeps
  // its structure.
  DTree refined(double rho, std::size_t max_nodes) const;

  std::size_t nodes() const { return m_nodes.size(); }
  int depth() const;
  static constexpr std::size_t kNodeBytes = 4 * sizeof(double) + 4 * sizeof(std::uint32_t);
  std::size_t bytes() const { return m_nodes.size() * kNodeBytes; }

 private:
  friend class DTreeDensity;
  struct Node {
    std::array<double, 4> energy{};
    std::array<std::uint32_t, 4> child{};
  };
  void add_box(std::uint32_t node, Vec2 origin, float size, Vec2 lo, Vec2 hi, double density);
  std::vector<Node> m_nodes;
  double m_total = 0.0;
  std::uint64_t m_records = 0;
};

// The density a recorded D-tree defines, frozen for sampling. Per node, each quadrant's factor
// f_q = 4 e_q / (e_0 + e_1 + e_2 + e_3), so that
//   p(u) = prod over the levels of u's path of f_q,
// a quadrant without energy is never drawn (p = 0 there), and a tree with no energy is uniform (p = 1).
// pdf() descends from a grid over the first kGridLevels levels, each entry holding the product of the
// factors above it and the node to go on from (the same products, in the same order, as a descent from the
// root: the same float). The tree is piecewise constant over its leaf cells, so sample() draws a cell c
// with probability P_c = p_c |c| / sum (p |c|) from an alias table (Walker 1977; Vose 1991's construction),
// an O(1) choice that takes u.x, and places the point in the cell by the rest of u.x (rescaled within the
// alias bucket) and by u.y. It returns the cell's p_c, which pdf() gives anywhere in the cell. The alias
// choice does not keep a low-discrepancy sampler's stratification of u.x across cells; within a cell it
// does.
class DTreeDensity {
 public:
  static constexpr int kGridLevels = 3;

  DTreeDensity() = default;  // uniform
  explicit DTreeDensity(const DTree& recorded);

  float pdf(Vec2 u) const;
  float pdf_from_root(Vec2 u) const;  // the same by a descent from the root (what tests compare the grid's with)
  Vec2 sample(Vec2 u, float* pdf = nullptr) const;
  bool trained() const { return !m_nodes.empty(); }
  // Prefetch what sample() with this u.x, or pdf() at u, reads first.
  void prefetch_sample(float ux) const {
    if (!m_cells.empty()) __builtin_prefetch(&m_cells[bucket(ux)]);
  }
  void prefetch_pdf(Vec2 u) const {
    if (!m_grid.empty()) __builtin_prefetch(&m_grid[grid_index(u)]);
  }

  std::size_t nodes() const { return m_nodes.size(); }
  std::size_t cells() const { return m_cells.size(); }
  int depth() const;
  static constexpr std::size_t kNodeBytes = 4 * sizeof(float) + 4 * sizeof(std::uint32_t);
  static constexpr std::size_t kCellBytes = 6 * sizeof(float);  // a cell with its alias bucket
  static constexpr std::size_t kGridBytes = (std::size_t{1} << (2 * kGridLevels)) * 2 * sizeof(float);
  // What the density of a recorded tree of `nodes` nodes takes (its 3 nodes + 1 leaf cells and its grid).
  static std::size_t bytes_for(std::size_t nodes) {
    return nodes ? nodes * kNodeBytes + (3 * nodes + 1) * kCellBytes + kGridBytes : 0;
  }
  std::size_t bytes() const { return bytes_for(m_nodes.size()); }

 private:
  struct Node {
    std::array<float, 4> factor{};
    std::array<std::uint32_t, 4> child{};
  };
  // A leaf cell and its bucket of the alias table (bucket c's own cell is cell c): one entry, so that a
  // bucket that keeps its cell is one memory access.
  struct Cell {
    float x, y, size, pdf;  // its corner, side and density
    float threshold;        // the bucket keeps its own cell below it
    std::uint32_t alias;
  };
  struct GridEntry {
    float p;             // the factors' product above the entry's cell
    std::uint32_t node;  // the node covering it, or 0: a leaf (or a cell without energy) at or above it
  };
  std::uint32_t bucket(float ux) const {
    const auto n = static_cast<std::uint32_t>(m_cells.size());
    return std::min(static_cast<std::uint32_t>(ux * static_cast<float>(n)), n - 1);
  }
  static std::size_t grid_index(Vec2 u) {
    constexpr int kSide = 1 << kGridLevels;
    const int ix = std::min(static_cast<int>(u.x() * static_cast<float>(kSide)), kSide - 1);
    const int iy = std::min(static_cast<int>(u.y() * static_cast<float>(kSide)), kSide - 1);
    return static_cast<std::size_t>(iy) * kSide + ix;
  }
  void flatten(std::uint32_t node, Vec2 origin, float size, float p, int level);
  // From node n with the factors' product p above it, u within its cell.
  float descend(Vec2 u, std::uint32_t n, float p) const;
  std::vector<Node> m_nodes;  // empty: uniform
  std::vector<Cell> m_cells;
  std::vector<GridEntry> m_grid;  // (1 << kGridLevels)^2 entries, row by row in y
};

// A leaf's learnt BRDF-sampling fraction (Müller, "Practical Path Guiding in Production", chapter 10 of the
// SIGGRAPH 2019 course "Path Guiding in Production"): a = sigmoid(theta), theta fitted by Adam (Kingma and Ba
// 2015: learning rate 0.01, beta 0.9 and 0.999) to minimise the KL divergence from the integrand's normalised
// density q = F / int F to the mixture p = a p_f + (1 - a) p_g, plus an L2 penalty 0.005 (theta - theta_0)^2
// that keeps theta at its start (the brdf_probability given) without evidence; the authors' code pulls toward
// theta = 0 instead, which would move a given a = 0.2 to 0.5 where records carry no light. The gradient,
// estimated from a direction drawn from p, is
//   d KL / d theta = -int q (p_f - p_g) a (1 - a) / p  ~  -(F / p) (p_f - p_g) a (1 - a) / p
// (up to int F, a positive constant per leaf that Adam's normalisation removes), plus 0.01 (theta - theta_0). Gradients
// are averaged over batches of kBatch records, one Adam step each; theta stays within +-log(99) (a in
// [0.01, 0.99]), a numerical guard only.
class FractionOptimizer {
 public:
  static constexpr int kBatch = 16;
  explicit FractionOptimizer(float fraction = 0.5f);
  // Adds one record's KL gradient (without the penalty) at the current fraction.
  void add(double gradient);
  float fraction() const;  // sigmoid(theta)

 private:
  double m_sum = 0.0;
  int m_count = 0;
  float m_theta, m_start, m_m = 0.0f, m_v = 0.0f;
  int m_steps = 0;
};

// One spatial leaf: the density its samples are drawn from (from the previous iteration's records), its BRDF
// fraction (fixed for an iteration: the optimizer's at its end, or the parameter when not learnt), the
// D-tree that records this iteration's directions and the optimizer that learns from them.
struct GuideLeaf {
  DTreeDensity sampling;
  float brdf_fraction = 0.5f;
  float adjoint = 0.0f;  // the mean luminance of L_r estimated at its vertices so far (0: none yet)
  DTree recording;
  FractionOptimizer optimizer;
  double outgoing_sum = 0.0;  // this iteration's L_r estimates, for the adjoint
  std::uint64_t outgoing_count = 0;
};

// The binary tree over space (an S-tree) over a cube: each node splits its cell at the midpoint of one
// axis, x, y and z in turn by depth; each leaf owns a GuideLeaf. Starts as one leaf.
class SDTree {
 public:
  // One leaf over the cube, with BRDF fraction `brdf_fraction`.
  SDTree(const Vec3& center, float half_size, float brdf_fraction = 0.5f);

  // The leaf whose cell holds p (points outside the cube go to the nearest cell), and the cell's extent
  // along each axis when `extent` is given. The descent starts from a grid over the first 3 g levels (2^g
  // cells per axis, g <= kMaxGridLevels, as the memory bound leaves room for), each entry the node there and
  // its depth: the same leaf as from the root, since 2^g x - i is exact as g halvings are.
  std::uint32_t leaf_of(const Vec3& p, Vec3* extent = nullptr) const;
  // The same by a descent from the root (what tests compare the grid's with).
  std::uint32_t leaf_of_from_root(const Vec3& p, Vec3* extent = nullptr) const;
  static constexpr int kMaxGridLevels = 4;
  const GuideLeaf& leaf(std::uint32_t i) const { return m_leaves[i]; }
  GuideLeaf& leaf(std::uint32_t i) { return m_leaves[i]; }
  std::size_t leaves() const { return m_leaves.size(); }

  // The end of an iteration: every leaf samples from the density its recorded D-tree defines, and records
  // into that tree's refinement (DTree::refined with rho and a node budget that keeps the total within
  // max_bytes). Then each leaf that recorded more than `threshold` samples splits in two, its children
  // copying its D-trees and each assumed to hold half its samples, again while they do, as long as the
  // copies fit in max_bytes (sec. 5.1: the threshold is c sqrt(2^k) at iteration k).
  // With learn_fraction, each leaf's BRDF fraction becomes its optimizer's; else it stays.
  void rebuild(double rho, double threshold, std::size_t max_bytes, bool learn_fraction = false);

  std::size_t bytes() const;
  int depth() const;

 private:
  struct Node {
    std::uint32_t child = 0;  // the first of two children, or 0 for a leaf
    std::uint32_t leaf = 0;   // the leaf's index into m_leaves
  };
  struct GridEntry {
    std::uint32_t node, depth;
  };
  void split(std::uint32_t node, std::uint64_t samples, double threshold, std::size_t max_bytes, int depth);
  void build_grid(std::size_t max_bytes);
  // From node n at `depth` levels (x within its cell in [0, 1]^3) down to a leaf or to max_depth levels: the
  // node reached, x within its cell and depth its level.
  std::uint32_t walk(Vec3& x, std::uint32_t n, int& depth, int max_depth) const;
  // The leaf below node n at `depth` levels, x within its cell, and the leaf cell's extent.
  std::uint32_t descend(Vec3 x, std::uint32_t n, int depth, Vec3* extent) const;
  static constexpr std::size_t kNodeBytes = sizeof(Node);

  Vec3 m_lo;
  float m_size;
  std::vector<Node> m_nodes;
  std::vector<GuideLeaf> m_leaves;
  int m_grid_levels = 0;          // g
  std::vector<GridEntry> m_grid;  // (2^g)^3 entries, x fastest
  std::size_t m_bytes = 0;        // of all D-trees and nodes, kept by rebuild
};

// The pass of a guided render iteration: the SD-tree its samples are drawn from (RenderSettings::last_pass
// hands the last one to tests).
class GuidePass : public RenderPass {
 public:
  virtual const SDTree& tree() const = 0;
};

}  // namespace pathlab::guiding
