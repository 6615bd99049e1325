// # stratified: jittered stratification of every dimension, padded by random permutations
//
// A render call of N samples per pixel (sample indices [first, first + N)) splits each 1D value into N
// strata and each 2D pair into an nx x ny grid, nx ny = N: ny is the largest divisor of N not above
// sqrt(N) and nx = N / ny (16 -> 4 x 4, 32 -> 8 x 4, 12 -> 4 x 3, a prime N -> N x 1: still N strata).
// Sample k = index - first takes stratum pi_d(k) of dimension d, where pi_d is a random permutation of
// the N strata per (seed, pixel, d) (padding: the dimensions of one sample are independent), and a
// uniform position inside it (jitter = false: the stratum's centre, which is biased). Each sample is
// uniform in [0,1)^n, so estimates are unbiased; the samples of one pixel are not independent.
// Progressive renders (equal-time passes) stratify each pass on its own.
//
// | key    | type    | default | meaning                                         |
// |--------|---------|---------|-------------------------------------------------|
// | jitter | boolean | true    | uniform inside the stratum (false: its centre)  |
#include <cmath>

#include "independent.h"

namespace pathlab {

namespace {
// A pseudo-random permutation of [0, n), random access (Kensler 2013, "Correlated Multi-Jittered
// Sampling", Pixar Technical Memo 13-01, listing 3): a hash that is a bijection on the bits below the
// mask of n - 1, walked until it lands in [0, n), then rotated by the seed.
std::uint32_t permute(std::uint32_t i, std::uint32_t n, std::uint32_t p) {
  std::uint32_t w = n - 1;
  w |= w >> 1;
  w |= w >> 2;
  w |= w >> 4;
  w |= w >> 8;
  w |= w >> 16;
  do {
    i ^= p;
    i *= 0xe170893du;
    i ^= p >> 16;
    i ^= (i & w) >> 4;
    i ^= p >> 8;
    i *= 0x0929eb3fu;
    i ^= p >> 23;
    i ^= (i & w) >> 1;
    i *= 1u | p >> 27;
    i *= 0x6935fa69u;
    i ^= (i & w) >> 11;
    i *= 0x74dcb303u;
    i ^= (i & w) >> 2;
    i *= 0x9e501cc3u;
    i ^= (i & w) >> 2;
    i *= 0xc860a3dfu;
    i &= w;
    i ^= i >> 5;
  } while (i >= n);
  return (i + p) % n;
}

constexpr float kOneMinusEpsilon = 0x1.fffffep-1f;
}  // namespace

class StratifiedSampler final : public Sampler {
 public:
  struct Params {
    bool jitter = true;
    static Params read(JsonReader& r) { return {r.boolean("jitter", true)}; }
  };
  StratifiedSampler(Params p, const SamplerSetup& s)
      : m_p(p), m_pixel_hash(s.seed), m_first(s.first_sample), m_n(std::max<std::uint32_t>(1, s.spp)), m_jitter({}, s) {
    m_ny = static_cast<std::uint32_t>(std::sqrt(static_cast<double>(m_n)));
    while (m_n % m_ny != 0) --m_ny;
    m_nx = m_n / m_ny;
  }

  void start_pixel_sample(std::uint64_t pixel, std::uint32_t index) override {
    m_pixel_hash(pixel);
    m_k = (index - m_first) % m_n;
    m_dim = 0;
    m_jitter.start_pixel_sample(pixel, index);
  }
  float next_1d() override {
    const std::uint32_t s = permute(m_k, m_n, next_permutation_seed());
    return std::min((static_cast<float>(s) + offset()) / static_cast<float>(m_n), kOneMinusEpsilon);
  }
  Vec2 next_2d() override {
    const std::uint32_t s = permute(m_k, m_n, next_permutation_seed());
    const float ox = offset(), oy = offset();
    return Vec2(std::min((static_cast<float>(s % m_nx) + ox) / static_cast<float>(m_nx), kOneMinusEpsilon),
                std::min((static_cast<float>(s / m_nx) + oy) / static_cast<float>(m_ny), kOneMinusEpsilon));
  }
  std::unique_ptr<Sampler> clone() const override { return std::make_unique<StratifiedSampler>(*this); }

 private:
  // Per dimension: the pixel's hash (kept across its samples) mixed with the dimension.
  std::uint32_t next_permutation_seed() { return static_cast<std::uint32_t>(m_pixel_hash.dimension(++m_dim) >> 32); }
  float offset() { return m_p.jitter ? m_jitter.next_1d() : 0.5f; }

  Params m_p;
  PixelHash m_pixel_hash;
  std::uint32_t m_first, m_n, m_nx = 1, m_ny = 1;
  std::uint32_t m_k = 0, m_dim = 0;
  IndependentSampler m_jitter;
};

PATHLAB_REGISTER_SAMPLER(
    StratifiedSampler, "stratified", kIndependentPixels,
    "jittered strata per dimension (N strata in 1D, an nx x ny = N grid in 2D), randomly permuted per dimension");

}  // namespace pathlab
