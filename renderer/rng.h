// The random stream of one sample: a pcg32 generator whose state and stream are a pure function of
// (seed, pixel, sample index), so an image does not depend on the thread schedule or thread count.
#pragma once

#include <pcg_random.hpp>

#include <cstdint>

#include "math.h"

namespace pathlab {

// splitmix64 finaliser (Steele et al. 2014): a bijective 64-bit mixer used to decorrelate the key.
inline constexpr std::uint64_t mix64(std::uint64_t z) {
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

class Sampler {
 public:
  Sampler() = default;  // a placeholder, to be assigned a keyed stream
  Sampler(std::uint64_t seed, std::uint64_t pixel, std::uint64_t sample_index)
      : m_rng(mix64(mix64(seed) ^ (pixel * 0x9e3779b97f4a7c15ULL)) ^ sample_index,
              mix64(seed + 0x632be59bd9b4e019ULL) ^ pixel) {}

  // Uniform in [0, 1): the top 24 bits, so 1.0f is never returned.
  float next_1d() { return static_cast<float>(m_rng() >> 8) * 0x1p-24f; }
  Vec2 next_2d() {
    const float a = next_1d();
    return Vec2(a, next_1d());
  }
  std::uint32_t next_u32() { return m_rng(); }

 private:
  pcg32 m_rng;
};

}  // namespace pathlab
