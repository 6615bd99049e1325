// The samplers' claims, each tested as a property of the samples of one pixel:
//   independent: the per-pixel mean of N samples has variance 1/(12 N) in every dimension (a chi-square
//     test over 4000 pixels), and values are uncorrelated between dimensions and between samples; the
//     construction this replaced (state H(seed, pixel) xor i) fails the same test;
//   stratified: every stratum of every dimension holds exactly one sample, for square and other N;
//   sobol: the first 2^m samples of every dimension pair put one point in each elementary interval of
//     area 2^-m, before scrambling and after it;
//   all: marginally uniform (chi-square), deterministic, and bad names or parameters rejected; those whose
//     registered independence says across_pixels have uncorrelated pixel means.
// alpha = 0.01 per test, Sidak-corrected over the comparisons inside each; fixed seeds.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <set>

#include "rng.h"
#include "samplers/sobol.h"
#include "test_util.h"

namespace pathlab {

namespace {
std::unique_ptr<Sampler> make(const std::string& name, std::uint32_t spp, std::uint64_t seed = 3,
                              const json& params = json::object()) {
  return create_sampler({name, params}, {seed, 0, spp});
}

// A construction the variance test must reject: one pcg32 stream per pixel whose state is keyed by
// H(seed, pixel) xor i, so the N samples of a pixel start at states that differ by small integers.
class AdjacentStateStreams final : public Sampler {
 public:
  explicit AdjacentStateStreams(std::uint64_t seed) : m_seed(seed) {}
  void start_pixel_sample(std::uint64_t pixel, std::uint32_t i) override {
    m_rng = pcg32(mix64(mix64(m_seed) ^ (pixel * 0x9e3779b97f4a7c15ULL)) ^ i,
                  mix64(m_seed + 0x632be59bd9b4e019ULL) ^ pixel);
  }
  float next_1d() override { return to_unit_float(m_rng()); }
  Vec2 next_2d() override {
    const float a = next_1d();
    return Vec2(a, next_1d());
  }
  std::unique_ptr<Sampler> clone() const override { return std::make_unique<AdjacentStateStreams>(*this); }

 private:
  std::uint64_t m_seed;
  pcg32 m_rng;
};

// For each dimension d < dims: T_d = sum over pixels of 12 N (mean_d - 1/2)^2, which is chi-square with
// `pixels` degrees of freedom when the N values of each pixel are independent uniforms (the mean is normal
// to within the CLT at N >= 16). Returns the smallest two-sided p-value over the dimensions.
double worst_variance_p(Sampler& s, int n, int pixels, int dims, double* worst_ratio) {
  std::vector<double> t(dims, 0.0), sum(dims);
  for (int p = 0; p < pixels; ++p) {
    std::fill(sum.begin(), sum.end(), 0.0);
    for (int i = 0; i < n; ++i) {
      s.start_pixel_sample(static_cast<std::uint64_t>(p), static_cast<std::uint32_t>(i));
      for (int d = 0; d < dims; ++d) sum[d] += s.next_1d();
    }
    for (int d = 0; d < dims; ++d) t[d] += 12.0 * n * std::pow(sum[d] / n - 0.5, 2);
  }
  double worst = 1.0;
  *worst_ratio = 1.0;
  for (int d = 0; d < dims; ++d) {
    const double upper = test::chi2_sf(t[d], pixels);
    const double pv = 2.0 * std::min(upper, 1.0 - upper);
    if (pv < worst) {
      worst = pv;
      *worst_ratio = t[d] / pixels;
    }
  }
  return worst;
}
}  // namespace

TEST(IndependentSampler, PerPixelMeansHaveTheVarianceOfIndependentSamples) {
  // 4 sample counts x 32 dimensions, Sidak-corrected.
  const double alpha = test::sidak(0.01, 4 * 32);
  for (int n : {16, 256, 1024, 4096}) {
    auto s = make("independent", static_cast<std::uint32_t>(n), 11);
    double ratio = 0.0;
    const double p = worst_variance_p(*s, n, 4000, 32, &ratio);
    EXPECT_GT(p, alpha) << "N = " << n << ": 12 N Var(mean) = " << ratio;
    std::cout << "independent, N = " << n << ": worst 12 N Var(mean) over 32 dimensions " << ratio << " (p = " << p
              << ")\n";
  }
}

TEST(IndependentSampler, TheVarianceTestRejectsStreamsStartedAtAdjacentStates) {
  // The test has the power to see the defect: at N = 256, 1024 and 4096 such streams' 12 N Var(mean) lies
  // far from 1 in some of the first 8 dimensions.
  AdjacentStateStreams adjacent(11);
  for (int n : {256, 1024, 4096}) {
    double ratio = 0.0;
    const double p = worst_variance_p(adjacent, n, 4000, 8, &ratio);
    EXPECT_LT(p, 1e-6) << "N = " << n << ": 12 N Var(mean) = " << ratio;
    std::cout << "streams at adjacent states, N = " << n << ": worst 12 N Var(mean) over 8 dimensions " << ratio
              << " (p = " << p << ")\n";
  }
}

TEST(IndependentSampler, NoCorrelationBetweenDimensionsOrSamples) {
  // Pearson r of (dimension d, d + 1) within a sample and of (sample i, i + 1) within a pixel, for d < 16,
  // over 2000 pixels x 64 samples: |r| within the normal bound, Sidak-corrected over the 2 x 16 tests.
  const int pixels = 2000, n = 64, dims = 17;
  auto s = make("independent", n, 12);
  std::vector<double> v(static_cast<std::size_t>(n) * dims);
  std::vector<double> sd(2 * 16, 0.0);
  double count_dim = 0, count_smp = 0;
  for (int p = 0; p < pixels; ++p) {
    for (int i = 0; i < n; ++i) {
      s->start_pixel_sample(static_cast<std::uint64_t>(p), static_cast<std::uint32_t>(i));
      for (int d = 0; d < dims; ++d) v[i * dims + d] = s->next_1d() - 0.5;
    }
    for (int d = 0; d < 16; ++d) {
      for (int i = 0; i < n; ++i) sd[d] += 12.0 * v[i * dims + d] * v[i * dims + d + 1];
      for (int i = 0; i + 1 < n; ++i) sd[16 + d] += 12.0 * v[i * dims + d] * v[(i + 1) * dims + d];
    }
    count_dim += n;
    count_smp += n - 1;
  }
  const double alpha = test::sidak(0.01, 32);
  for (int k = 0; k < 32; ++k) {
    const double cnt = k < 16 ? count_dim : count_smp;
    const double r = sd[k] / cnt;  // 12 E[(u - 1/2)(v - 1/2)]: the correlation of two uniforms
    EXPECT_GT(test::normal_two_sided(r * std::sqrt(cnt)), alpha)
        << (k < 16 ? "dimensions " : "samples, dimension ") << k % 16 << ": r = " << r;
  }
}

TEST(StratifiedSampler, EveryStratumOfEveryDimensionHoldsOneSample) {
  for (std::uint32_t n : {1u, 7u, 12u, 16u, 32u, 100u}) {
    std::uint32_t ny = static_cast<std::uint32_t>(std::sqrt(static_cast<double>(n)));
    while (n % ny) --ny;
    const std::uint32_t nx = n / ny;
    auto s = make("stratified", n, 5);
    for (std::uint64_t pixel : {0ull, 77ull}) {
      std::vector<std::set<std::uint32_t>> seen(8);
      for (std::uint32_t i = 0; i < n; ++i) {
        s->start_pixel_sample(pixel, i);
        for (int d = 0; d < 8; d += 2) {
          const float u = s->next_1d();
          const Vec2 w = s->next_2d();
          ASSERT_TRUE(u >= 0.0f && u < 1.0f && w.x() >= 0.0f && w.x() < 1.0f && w.y() >= 0.0f && w.y() < 1.0f);
          seen[d].insert(static_cast<std::uint32_t>(u * n));
          seen[d + 1].insert(static_cast<std::uint32_t>(w.y() * ny) * nx + static_cast<std::uint32_t>(w.x() * nx));
        }
      }
      for (int d = 0; d < 8; ++d)
        EXPECT_EQ(seen[d].size(), n) << "N = " << n << " (" << nx << " x " << ny << "), dimension " << d;
    }
  }
}

// The number of points of `pts` in each elementary interval [a 2^-k, (a+1) 2^-k) x [b 2^-(m-k), ...) for
// every k in 0..m: true when every one holds exactly one (a (0, m, 2)-net).
bool is_net(const std::vector<Vec2>& pts, int m) {
  for (int k = 0; k <= m; ++k) {
    std::vector<int> count(std::size_t{1} << m, 0);
    for (const Vec2& p : pts) {
      const auto a = static_cast<std::uint32_t>(p.x() * static_cast<float>(1u << k));
      const auto b = static_cast<std::uint32_t>(p.y() * static_cast<float>(1u << (m - k)));
      ++count[(a << (m - k)) | b];
    }
    for (int c : count)
      if (c != 1) return false;
  }
  return true;
}

TEST(SobolSampler, EveryPairIsANetBeforeAndAfterScrambling) {
  for (const char* scramble : {"none", "owen"}) {
    for (int m = 0; m <= 10; ++m) {
      const std::uint32_t n = 1u << m;
      json params = json::object();
      params["scramble"] = scramble;
      auto s = make("sobol", n, 9, params);
      for (std::uint64_t pixel : {0ull, 12345ull}) {
        std::vector<std::vector<Vec2>> pairs(6);
        std::vector<std::set<std::uint32_t>> singles(6);
        for (std::uint32_t i = 0; i < n; ++i) {
          s->start_pixel_sample(pixel, i);
          for (int d = 0; d < 6; ++d) {
            pairs[d].push_back(s->next_2d());
            singles[d].insert(static_cast<std::uint32_t>(s->next_1d() * static_cast<float>(n)));
          }
        }
        for (int d = 0; d < 6; ++d) {
          EXPECT_TRUE(is_net(pairs[d], m)) << scramble << ", 2^" << m << " samples, pair " << d;
          EXPECT_EQ(singles[d].size(), n) << scramble << ", 2^" << m << " samples, 1D dimension " << d;
        }
      }
    }
  }
  // The raw first two dimensions themselves, at 2^16 points.
  std::vector<Vec2> raw;
  for (std::uint32_t i = 0; i < (1u << 16); ++i)
    raw.push_back(Vec2(to_unit_float(sobol::dimension0(i)), to_unit_float(sobol::dimension1(i))));
  EXPECT_TRUE(is_net(raw, 16));
}

// The sobol sampler computes its values eight dimensions at a time in vector lanes, with its seeds kept
// per pixel; each value must equal Burley's definition in sobol.h's scalar functions: for dimension d with
// key h, the shuffled index i' = Owen(i, low half of h), x = Owen(dimension0(i'), high half of h),
// y = Owen(dimension1(i'), high half of h x 0xd1342543de82ef95). Pixels change between samples and
// come back (the kept seeds), samples run past the kept 64 dimensions, 1D and 2D draws interleave.
TEST(Samplers, SobolEqualsItsScalarDefinition) {
  auto s = make("sobol", 64, 17);
  PixelHash keys(17);
  int checked = 0;
  for (std::uint32_t i : {0u, 1u, 2u, 7u, 64u, 65u, 1000u, 123456u})
    for (std::uint64_t pixel : {5ull, 99ull, 5ull}) {
      s->start_pixel_sample(pixel, i);
      keys(pixel);
      for (std::uint32_t d = 1; d <= 100; ++d) {
        const std::uint64_t h = keys.dimension(d);
        const std::uint32_t shuffled = sobol::owen_scramble(i, static_cast<std::uint32_t>(h));
        const float x =
            to_unit_float(sobol::owen_scramble(sobol::dimension0(shuffled), static_cast<std::uint32_t>(h >> 32)));
        const float y = to_unit_float(sobol::owen_scramble(
            sobol::dimension1(shuffled), static_cast<std::uint32_t>((h * 0xd1342543de82ef95ULL) >> 32)));
        if ((d + i) % 3 == 0) {
          ASSERT_EQ(s->next_1d(), x) << "pixel " << pixel << ", sample " << i << ", dimension " << d;
        } else {
          const Vec2 v = s->next_2d();
          ASSERT_EQ(v.x(), x) << "pixel " << pixel << ", sample " << i << ", dimension " << d;
          ASSERT_EQ(v.y(), y) << "pixel " << pixel << ", sample " << i << ", dimension " << d;
        }
        ++checked;
      }
    }
  EXPECT_EQ(checked, 2400);
}

TEST(Samplers, EveryValueIsUniformAcrossPixelsAndSamples) {
  // 64 bins per dimension over 4000 pixels x 16 samples for dimensions 0..5 of each sampler; Sidak over
  // samplers x dimensions.
  const auto names = Samplers::names();
  const double alpha = test::sidak(0.01, 6.0 * static_cast<double>(names.size()));
  for (const auto& name : names) {
    auto s = make(name, 16, 21);
    std::vector<std::vector<double>> bins(6, std::vector<double>(64, 0.0));
    for (int p = 0; p < 4000; ++p)
      for (std::uint32_t i = 0; i < 16; ++i) {
        s->start_pixel_sample(static_cast<std::uint64_t>(p), i);
        for (int d = 0; d < 6; ++d) bins[d][static_cast<int>(s->next_1d() * 64.0f)] += 1;
      }
    for (int d = 0; d < 6; ++d) {
      const auto r = test::chi_square(bins[d], std::vector<double>(64, 4000.0 * 16 / 64));
      EXPECT_GT(r.p_value, alpha) << name << " dimension " << d << ": chi2 " << r.chi2;
    }
  }
}

TEST(Samplers, PixelsSaidIndependentHaveUncorrelatedMeans) {
  // What the agreement test assumes of a sampler whose independence says across_pixels: pixel means are
  // independent of each other. For 20000 pixel pairs (p, p + lag), the correlation r of the two pixels'
  // 16-sample means of one dimension has sqrt(n) r ~ N(0, 1) under independence (a shared sequence gives
  // r = 1). Dimensions 0..5, lags 1 and 97; Sidak over samplers x dimensions x lags.
  const auto names = Samplers::names();
  const double alpha = test::sidak(0.01, 12.0 * static_cast<double>(names.size()));
  constexpr int kPairs = 20000;
  for (const auto& [name, info] : Samplers::entries()) {
    if (!info.independence.across_pixels) continue;
    auto s = make(name, 16, 29);
    auto means = [&](std::uint64_t pixel) {
      std::array<double, 6> m{};
      for (std::uint32_t i = 0; i < 16; ++i) {
        s->start_pixel_sample(pixel, i);
        for (int d = 0; d < 6; ++d) m[d] += s->next_1d() / 16.0;
      }
      return m;
    };
    for (const std::uint64_t lag : {1u, 97u}) {
      std::array<double, 6> sa{}, sb{}, saa{}, sbb{}, sab{};
      for (int k = 0; k < kPairs; ++k) {
        const std::uint64_t p = 2 * 97 * static_cast<std::uint64_t>(k);
        const auto a = means(p), b = means(p + lag);
        for (int d = 0; d < 6; ++d) {
          sa[d] += a[d], sb[d] += b[d], saa[d] += a[d] * a[d], sbb[d] += b[d] * b[d], sab[d] += a[d] * b[d];
        }
      }
      for (int d = 0; d < 6; ++d) {
        const double n = kPairs, cov = sab[d] / n - sa[d] / n * sb[d] / n;
        const double r =
            cov / std::sqrt((saa[d] / n - sa[d] * sa[d] / (n * n)) * (sbb[d] / n - sb[d] * sb[d] / (n * n)));
        EXPECT_GT(test::normal_two_sided(r * std::sqrt(n)), alpha)
            << name << " dimension " << d << ", lag " << lag << ": r = " << r;
      }
    }
  }
}

TEST(Samplers, SameKeySameValues) {
  for (const auto& name : Samplers::names()) {
    auto a = make(name, 8, 4), b = make(name, 8, 4);
    auto c = a->clone();
    for (std::uint32_t i = 0; i < 8; ++i) {
      a->start_pixel_sample(42, i);
      b->start_pixel_sample(42, i);
      c->start_pixel_sample(42, i);
      for (int d = 0; d < 40; ++d) {
        const float x = a->next_1d();
        ASSERT_EQ(x, b->next_1d()) << name;
        ASSERT_EQ(x, c->next_1d()) << name;
      }
    }
  }
}

TEST(Samplers, RegistryListsEverySamplerAndRejectsBadInput) {
  EXPECT_EQ(Samplers::names(), (std::vector<std::string>{"independent", "sobol", "stratified"}));
  EXPECT_TRUE(Samplers::info("independent").independence.within_pixel);
  EXPECT_FALSE(Samplers::info("sobol").independence.within_pixel);
  EXPECT_FALSE(Samplers::info("stratified").independence.within_pixel);
  for (const auto& [name, info] : Samplers::entries()) EXPECT_TRUE(info.independence.across_pixels) << name;
  try {
    validate_sampler({"halton", json::object()}, "exp.json", "/samplers/1");
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_STREQ(
        e.what(),
        "exp.json: /samplers/1/sampler: unknown sampler \"halton\" (registered: independent, sobol, stratified)");
  }
  EXPECT_THROW(validate_sampler({"sobol", json{{"scramble", "xor"}}}, "x"), ConfigError);
  EXPECT_THROW(validate_sampler({"stratified", json{{"jitter", 2}}}, "x"), ConfigError);
  EXPECT_THROW(validate_sampler({"independent", json{{"seed", 2}}}, "x"), ConfigError);
}

}  // namespace pathlab
