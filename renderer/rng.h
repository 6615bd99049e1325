// Hashing and a plain pseudo-random stream. Rng is one pcg32 stream keyed by a hash of up to three
// integers, for code that needs a stream of its own (tests, benchmarks, the samplers' jitter); the
// values an algorithm draws come from a Sampler (sampler.h).
#pragma once

#include <cstdint>
#include <pcg_random.hpp>

#include "math.h"

namespace pathlab {

// splitmix64 finaliser (Steele et al. 2014): a bijective 64-bit mixer.
inline constexpr std::uint64_t mix64(std::uint64_t z) {
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}
// A hash of a key of several integers: each one mixed in after the previous ones are mixed.
inline constexpr std::uint64_t hash_key(std::uint64_t a, std::uint64_t b, std::uint64_t c = 0, std::uint64_t d = 0) {
  return mix64(mix64(mix64(mix64(a) + b) + c) + d);
}

// The hash of (seed, pixel) that every sampler keys its values with, kept while consecutive samples stay
// in one pixel (the render loop starts all samples of a pixel in a row), and the per-dimension keys mixed
// from it.
class PixelHash {
 public:
  explicit PixelHash(std::uint64_t seed) : m_seed(seed) {}
  std::uint64_t operator()(std::uint64_t pixel) {
    if (pixel != m_pixel || !m_valid) m_hash = hash_key(m_seed, pixel);
    m_pixel = pixel;
    m_valid = true;
    return m_hash;
  }
  // The key of dimension d (counted from 1) of the pixel last hashed.
  std::uint64_t dimension(std::uint32_t d) const { return mix64(m_hash + 0x9e3779b97f4a7c15ULL * d); }

 private:
  std::uint64_t m_seed, m_pixel = 0, m_hash = 0;
  bool m_valid = false;
};

// A uniform float in [0, 1) from the top 24 bits of a 32-bit value, so 1.0f is never returned; a value
// whose top m bits are fixed maps into the same interval of width 2^-m (for m <= 24).
inline float to_unit_float(std::uint32_t v) { return static_cast<float>(v >> 8) * 0x1p-24f; }

class Rng {
 public:
  explicit Rng(std::uint64_t seed, std::uint64_t key1 = 0, std::uint64_t key2 = 0)
      : m_rng(hash_key(seed, key1, key2), hash_key(seed, key1, key2, 0x632be59bd9b4e019ULL)) {}

  float next_1d() { return to_unit_float(m_rng()); }
  Vec2 next_2d() {
    const float a = next_1d();
    return Vec2(a, next_1d());
  }
  std::uint32_t next_u32() { return m_rng(); }

 private:
  pcg32 m_rng;
};

}  // namespace pathlab
