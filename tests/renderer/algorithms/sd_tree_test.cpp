// The SD-tree of `guided` (algorithms/guiding/sd_tree.h): its quadtree samples its own density (chi-square
// on the square and on the sphere, Sidak over the file's 4 chi-square tests at alpha = 0.01), its grids give what
// descents from the roots give, the density
// integrates to 1, the spatial tree splits by record counts and stays within its memory bound.
#include "algorithms/guiding/sd_tree.h"

#include <gtest/gtest.h>

#include <pcg_random.hpp>
#include <random>

#include "test_util.h"

namespace pathlab::guiding {

namespace {

constexpr double kAlpha = 0.01;
const double kPerTest = test::sidak(kAlpha, 4.0);

Vec2 uniform2(pcg32& rng) {
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  const float x = u(rng);
  return {x, u(rng)};
}

// A D-tree learnt from a peaked function on the square (a bright spot and a dimmer band over a floor), in
// three rounds of recording and refinement, as guided's iterations do; its depth stays at most 10 so that
// a 1024 x 1024 midpoint grid integrates its piecewise-constant density exactly.
// With floor = 0 most of the square records nothing, and its quadrants hold no energy.
DTree learnt_tree(double floor = 0.02) {
  const auto f = [floor](const Vec2& u) {
    const double spot = std::exp(-((u - Vec2(0.7f, 0.3f)).squaredNorm()) / 0.002);
    const double band = std::abs(u.y() - 0.8f) < 0.05f ? 0.5 : 0.0;
    return floor + (spot > 1e-3 ? spot : 0.0) + band;
  };
  pcg32 rng(7);
  DTree tree;
  for (int round = 0; round < 3; ++round) {
    DTree next = tree.refined(0.01, 1 << 16);
    for (int i = 0; i < 20000; ++i) {
      const Vec2 u = uniform2(rng);
      next.record(u, f(u));
    }
    tree = std::move(next);
  }
  return tree;
}

// Expected fraction of samples in each cell of an n x n grid: the density's midpoint integral on a
// 1024 x 1024 grid (exact for trees of depth <= 10 in 4^10 leaves).
std::vector<double> cell_probabilities(const DTreeDensity& tree, int n) {
  constexpr int kFine = 1024;
  std::vector<double> p(static_cast<std::size_t>(n) * n, 0.0);
  for (int y = 0; y < kFine; ++y)
    for (int x = 0; x < kFine; ++x) {
      const Vec2 u((x + 0.5f) / kFine, (y + 0.5f) / kFine);
      p[static_cast<std::size_t>(y * n / kFine) * n + x * n / kFine] += tree.pdf(u) / (double(kFine) * kFine);
    }
  return p;
}

}  // namespace

TEST(SquareMap, RoundTripsAndIsEqualArea) {
  pcg32 rng(1);
  for (int i = 0; i < 1000; ++i) {
    const Vec2 u = uniform2(rng);
    const Vec3 d = square_to_direction(u);
    EXPECT_NEAR(d.norm(), 1.0f, 1e-5f);
    const Vec2 back = direction_to_square(d);
    EXPECT_NEAR(back.x(), u.x(), 1e-4f);
    EXPECT_NEAR(std::min(std::abs(back.y() - u.y()), 1.0f - std::abs(back.y() - u.y())), 0.0f, 1e-4f);
  }
  // The azimuth's polynomial arctangent is as exact as float: within 2e-7 of the double-precision atan2
  // (as a fraction of the turn) at a million random directions and on the axes and diagonals.
  double worst = 0.0;
  std::normal_distribution<double> gauss;
  std::vector<Vec3> dirs = {{1, 0, 0}, {0, 1, 0},  {-1, 0, 0},  {0, -1, 0},
                            {1, 1, 0}, {-1, 1, 0}, {-1, -1, 0}, {1, -1, 0}};
  for (int i = 0; i < 1000000; ++i)
    dirs.push_back(Vec3(float(gauss(rng)), float(gauss(rng)), float(gauss(rng))).normalized());
  for (const Vec3& d : dirs) {
    double exact = std::atan2(double(d.y()), double(d.x())) / (2.0 * M_PI);
    if (exact < 0.0) exact += 1.0;
    const double got = direction_to_square(d.normalized()).y();
    worst = std::max(worst, std::min(std::abs(got - exact), 1.0 - std::abs(got - exact)));
  }
  EXPECT_LT(worst, 2e-7);
  // Uniform on the square is uniform on the sphere: p = 1 / (4 pi).
  const auto r = test::chi_square_directions([&] { return std::optional<Vec3>(square_to_direction(uniform2(rng))); },
                                             [](const Vec3&) { return 1.0 / (4.0 * kPi); }, Vec3::UnitZ(), kPi, 100000);
  EXPECT_GT(r.p_value, kPerTest) << "chi2 " << r.chi2 << " dof " << r.dof;
}

TEST(DTree, AnEmptyTreeIsUniform) {
  const DTreeDensity t{DTree()};
  EXPECT_EQ(t.pdf(Vec2(0.2f, 0.9f)), 1.0f);
  EXPECT_EQ(t.sample(Vec2(0.25f, 0.75f)), Vec2(0.25f, 0.75f));
}

TEST(DTree, LearntDensityIntegratesToOneAndFollowsTheRecords) {
  const DTree recorded = learnt_tree();
  const DTreeDensity t(recorded);
  ASSERT_LE(t.depth(), 10);
  ASSERT_GT(t.depth(), 3);  // it did refine
  EXPECT_EQ(t.depth(), recorded.depth());
  double sum = 0.0;
  for (double p : cell_probabilities(t, 16)) sum += p;
  EXPECT_NEAR(sum, 1.0, 1e-6);  // the density is a float
  // The spot holds the most energy: its density far above the floor's.
  EXPECT_GT(t.pdf(Vec2(0.7f, 0.3f)), 20.0f * t.pdf(Vec2(0.1f, 0.1f)));
}

// pdf() starts from a grid over the first kGridLevels levels: it gives the density a descent from the root
// gives, bit for bit, at random points, on the grid's lines and at the square's far edges (u = 1, which
// direction_to_square gives for cos theta = 1).
TEST(DTree, TheGridGivesTheDensityTheRootGives) {
  const DTreeDensity t(learnt_tree());
  pcg32 rng(23);
  std::uniform_int_distribution<int> line(0, 1 << DTreeDensity::kGridLevels);
  for (int i = 0; i < 200000; ++i) {
    Vec2 u = uniform2(rng);
    if (i % 3 == 1) u[i % 2] = static_cast<float>(line(rng)) / static_cast<float>(1 << DTreeDensity::kGridLevels);
    ASSERT_EQ(t.pdf(u), t.pdf_from_root(u)) << u.transpose();
  }
  for (const Vec2& u : {Vec2(1.0f, 1.0f), Vec2(1.0f, 0.0f), Vec2(0.0f, 1.0f), Vec2(0.0f, 0.0f)})
    EXPECT_EQ(t.pdf(u), t.pdf_from_root(u)) << u.transpose();
}

TEST(DTree, SamplesFollowItsDensityOnTheSquare) {
  for (const double floor : {0.02, 0.0}) {
    const DTreeDensity t(learnt_tree(floor));
    constexpr int kGrid = 32, kSamples = 400000;
    const std::vector<double> p = cell_probabilities(t, kGrid);
    std::vector<double> observed(p.size(), 0.0), expected(p.size());
    pcg32 rng(11);
    for (int i = 0; i < kSamples; ++i) {
      float pdf = 0.0f;
      const Vec2 s = t.sample(uniform2(rng), &pdf);
      ASSERT_TRUE(s.x() >= 0.0f && s.x() < 1.0f && s.y() >= 0.0f && s.y() < 1.0f);
      ASSERT_GT(t.pdf(s), 0.0f);  // never a quadrant without energy
      ASSERT_EQ(pdf, t.pdf(s));   // the density sample() returns is the one pdf() gives
      observed[static_cast<std::size_t>(s.y() * kGrid) * kGrid + static_cast<std::size_t>(s.x() * kGrid)] += 1.0;
    }
    for (std::size_t i = 0; i < p.size(); ++i) expected[i] = p[i] * kSamples;
    const auto r = test::chi_square(observed, expected);
    EXPECT_GT(r.p_value, kPerTest) << "floor " << floor << ": chi2 " << r.chi2 << " dof " << r.dof;
  }
}

TEST(DTree, DirectionsFollowItsDensityOnTheSphere) {
  const DTreeDensity t(learnt_tree());
  pcg32 rng(13);
  const auto r = test::chi_square_directions(
      [&] { return std::optional<Vec3>(square_to_direction(t.sample(uniform2(rng)))); },
      [&](const Vec3& d) { return t.pdf(direction_to_square(d)) * kInvFourPi; }, Vec3::UnitZ(), kPi, 200000, 24, 32);
  EXPECT_GT(r.p_value, kPerTest) << "chi2 " << r.chi2 << " dof " << r.dof;
}

TEST(DTree, RefinementKeepsWithinItsNodeBudgetAndStartsEmpty) {
  const DTree t = learnt_tree();
  const DTree small = t.refined(0.001, 9);
  EXPECT_LE(small.nodes(), 9u);
  EXPECT_EQ(small.energy(), 0.0);
  EXPECT_EQ(small.records(), 0u);
  EXPECT_EQ(DTreeDensity(small).pdf(Vec2(0.7f, 0.3f)), 1.0f);  // no energy yet: uniform
}

TEST(SDTree, LeavesSplitByRecordCountsAndEveryCellHasItsLeaf) {
  SDTree tree(Vec3::Zero(), 1.0f);
  EXPECT_EQ(tree.leaves(), 1u);
  for (int i = 0; i < 1000; ++i) tree.leaf(0).recording.record(Vec2(0.5f, 0.5f), 1.0);
  // 1000 records against a threshold of 100: halving per level, 1000 -> 500 -> 250 -> 125 -> 62 stops
  // after four levels, 16 leaves.
  tree.rebuild(0.01, 100.0, 64u << 20);
  EXPECT_EQ(tree.leaves(), 16u);
  EXPECT_EQ(tree.depth(), 5);
  std::vector<int> seen(tree.leaves(), 0);
  pcg32 rng(3);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  for (int i = 0; i < 4000; ++i) {
    const float x = u(rng), y = u(rng), z = u(rng);
    ++seen.at(tree.leaf_of(Vec3(x, y, z)));
  }
  for (int s : seen) EXPECT_GT(s, 100);  // equal cells of an even split: 250 each on average
  // Each leaf samples what the one leaf recorded: all its energy at (0.5, 0.5).
  for (std::size_t i = 0; i < tree.leaves(); ++i) EXPECT_TRUE(tree.leaf(std::uint32_t(i)).sampling.trained());
  // Points outside the cube go to the nearest cell.
  EXPECT_EQ(tree.leaf_of(Vec3(-5.0f, -5.0f, -5.0f)), tree.leaf_of(Vec3(-0.99f, -0.99f, -0.99f)));
}

// leaf_of starts from a grid over the spatial tree's first levels: it finds the leaf, and the cell's extent,
// that a descent from the root finds, bit for bit, at random points, at points on the grid's planes and at
// the cube's faces and outside it, on a tree split deeper in one corner (15 levels: a grid of 4 levels).
TEST(SDTree, TheGridFindsTheLeafTheRootFinds) {
  SDTree tree(Vec3::Zero(), 1.0f);
  for (int i = 0; i < 1000; ++i) tree.leaf(0).recording.record(Vec2(0.5f, 0.5f), 1.0);
  tree.rebuild(0.01, 100.0, 64u << 20);
  const Vec3 corner(0.3f, -0.2f, 0.7f);
  for (int i = 0; i < 100000; ++i) tree.leaf(tree.leaf_of(corner)).recording.record(Vec2(0.5f, 0.5f), 1.0);
  tree.rebuild(0.01, 100.0, 64u << 20);
  ASSERT_GE(tree.depth(), 13);
  pcg32 rng(19);
  std::uniform_real_distribution<float> u(-1.2f, 1.2f);
  std::uniform_int_distribution<int> plane(-16, 16);
  for (int i = 0; i < 200000; ++i) {
    Vec3 p(u(rng), u(rng), u(rng));
    if (i % 4 == 1) p[i % 3] = static_cast<float>(plane(rng)) / 16.0f;  // on a grid plane (or a face)
    if (i % 4 == 2) p = corner + 0.01f * p;                             // where the tree is deep
    Vec3 e1, e2;
    ASSERT_EQ(tree.leaf_of(p, &e1), tree.leaf_of_from_root(p, &e2)) << p.transpose();
    ASSERT_EQ(e1, e2) << p.transpose();
  }
}

TEST(SDTree, StaysWithinItsMemoryBound) {
  SDTree tree(Vec3::Zero(), 1.0f);
  const DTree t = learnt_tree();
  tree.leaf(0).recording = t.refined(0.01, 1 << 16);
  pcg32 rng(5);
  for (int i = 0; i < 100000; ++i) tree.leaf(0).recording.record(uniform2(rng), 1.0);
  // Room for the recorded tree, a few copies and their refinements: the splits stop short of it.
  const std::size_t bound = 10 * DTree::kNodeBytes * tree.leaf(0).recording.nodes();
  tree.rebuild(0.001, 10.0, bound);
  EXPECT_LE(tree.bytes(), bound);
  EXPECT_GT(tree.leaves(), 1u);
}

}  // namespace pathlab::guiding

namespace pathlab::guiding {

// The learnt BRDF fraction moves toward the strategy that matches the integrand: two directions, the BRDF
// putting 0.9 of its density on the first and the guide 0.9 on the second; with all of the integrand on the
// first the KL optimum is a = 1, with all on the second a = 0. Directions are drawn from the mixture at the
// current fraction and each record's gradient is -(F / p) (p_f - p_g) a (1 - a) / p, as guided.cpp forms it;
// after 20000 records the fraction is within 0.1 of the optimum's bound (the clamp at 0.01 and 0.99, less the
// L2 penalty's pull toward the start, 0.5). Without evidence (an integrand of 0) a start of 0.2 stays 0.2.
TEST(FractionOptimizer, LearnsWhichStrategyMatchesTheIntegrand) {
  for (const int lit : {0, 1}) {
    FractionOptimizer opt(0.5f);
    pcg32 rng(17);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    const float p_f[2] = {0.9f, 0.1f}, p_g[2] = {0.1f, 0.9f};
    for (int i = 0; i < 20000; ++i) {
      const float a = opt.fraction();
      const float first = a * p_f[0] + (1.0f - a) * p_g[0];
      const int k = u(rng) < first ? 0 : 1;
      const float p = a * p_f[k] + (1.0f - a) * p_g[k];
      const float F = k == lit ? 1.0f : 0.0f;
      opt.add(-(F / p) * (p_f[k] - p_g[k]) * a * (1.0f - a) / p);
    }
    if (lit == 0) {
      EXPECT_GT(opt.fraction(), 0.9f);
    } else {
      EXPECT_LT(opt.fraction(), 0.1f);
    }
  }
  FractionOptimizer dark(0.2f);
  for (int i = 0; i < 20000; ++i) dark.add(0.0);
  EXPECT_NEAR(dark.fraction(), 0.2f, 1e-5f);
}

}  // namespace pathlab::guiding
