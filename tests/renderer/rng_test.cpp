#include "rng.h"

#include <gtest/gtest.h>

#include <set>

#include "test_util.h"

namespace pathlab {

TEST(Rng, SameKeyGivesSameStream) {
  Rng a(42, 1234, 7), b(42, 1234, 7);
  for (int i = 0; i < 1000; ++i) ASSERT_EQ(a.next_u32(), b.next_u32());
}

TEST(Rng, StreamsAreDistinctPerSeedPixelAndSample) {
  // The first 64 bits of 3 x 4096 neighbouring keys are all different.
  std::set<std::uint64_t> firsts;
  int keys = 0;
  for (std::uint64_t seed : {0ull, 1ull, 2ull})
    for (std::uint64_t pixel = 0; pixel < 64; ++pixel)
      for (std::uint64_t s = 0; s < 64; ++s, ++keys) {
        Rng r(seed, pixel, s);
        firsts.insert((static_cast<std::uint64_t>(r.next_u32()) << 32) | r.next_u32());
      }
  EXPECT_EQ(firsts.size(), static_cast<std::size_t>(keys));
}

TEST(Rng, NeighbouringStreamsAreUncorrelated) {
  // Pearson correlation of the i-th values of adjacent pixels' streams over 20000 pairs: |r| < 4/sqrt(n).
  const int n = 20000;
  double sx = 0, sy = 0, sxx = 0, syy = 0, sxy = 0;
  for (int p = 0; p < n; ++p) {
    Rng a(5, p, 3), b(5, p + 1, 3);
    a.next_1d();
    b.next_1d();
    const double x = a.next_1d(), y = b.next_1d();
    sx += x, sy += y, sxx += x * x, syy += y * y, sxy += x * y;
  }
  const double r = (n * sxy - sx * sy) / std::sqrt((n * sxx - sx * sx) * (n * syy - sy * sy));
  EXPECT_LT(std::abs(r), 4.0 / std::sqrt(static_cast<double>(n)));
}

TEST(Rng, UniformInUnitInterval) {
  // Chi-square over 100 bins, 1e6 draws, alpha = 0.01.
  std::vector<double> bins(100, 0.0);
  Rng r(9, 0, 0);
  const int n = 1000000;
  for (int i = 0; i < n; ++i) {
    const float u = r.next_1d();
    ASSERT_GE(u, 0.0f);
    ASSERT_LT(u, 1.0f);
    bins[static_cast<int>(u * 100)] += 1;
  }
  double chi2 = 0;
  for (double b : bins) chi2 += (b - n / 100.0) * (b - n / 100.0) / (n / 100.0);
  EXPECT_GT(test::chi2_sf(chi2, 99), 0.01) << "chi2 = " << chi2;
}

}  // namespace pathlab
