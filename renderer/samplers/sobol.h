// The first two dimensions of the Sobol' sequence and hash-based Owen scrambling, for the sobol sampler
// and its tests.
#pragma once

#include <cstdint>

namespace pathlab::sobol {

inline std::uint32_t reverse_bits(std::uint32_t v) {
  v = ((v >> 1) & 0x55555555u) | ((v & 0x55555555u) << 1);
  v = ((v >> 2) & 0x33333333u) | ((v & 0x33333333u) << 2);
  v = ((v >> 4) & 0x0f0f0f0fu) | ((v & 0x0f0f0f0fu) << 4);
  v = ((v >> 8) & 0x00ff00ffu) | ((v & 0x00ff00ffu) << 8);
  return (v >> 16) | (v << 16);
}

// Dimension 0 is the van der Corput sequence (the identity generator matrix, bit-reversed).
inline std::uint32_t dimension0(std::uint32_t i) { return reverse_bits(i); }

// Dimension 1: the generator matrix of the primitive polynomial x + 1 (all m_k = 1), whose columns are
// the rows of Pascal's triangle mod 2: v_1 = 2^31, v_k = v_(k-1) xor (v_(k-1) >> 1) (Joe and Kuo 2008).
inline std::uint32_t dimension1(std::uint32_t i) {
  std::uint32_t x = 0;
  for (std::uint32_t v = 1u << 31; i != 0; i >>= 1, v ^= v >> 1)
    if (i & 1u) x ^= v;
  return x;
}

// Nested uniform (Owen) scrambling by a hash (Burley 2020, "Practical Hash-based Owen Scrambling", JCGT
// 9(4)): in bit-reversed order, a Laine-Karras-style hash whose every step lets a bit depend only on the
// bits below it, so in the value's own order each bit is flipped as a function of the seed and the more
// significant bits only; that keeps every (0, m, 2)-net a net. The steps and constants are Vegdahl's
// improved hash ("Building a Better LK Hash", 2021), as pbrt-v4 uses.
inline std::uint32_t owen_scramble(std::uint32_t v, std::uint32_t seed) {
  v = reverse_bits(v);
  v ^= v * 0x3d20adeau;
  v += seed;
  v *= (seed >> 16) | 1u;
  v ^= v * 0x05526c56u;
  v ^= v * 0x53a22864u;
  return reverse_bits(v);
}

}  // namespace pathlab::sobol
