// The first two dimensions of the Sobol' sequence and hash-based Owen scrambling, for the sobol sampler
// and its tests.
#pragma once

#include <cstdint>
#include <type_traits>

namespace pathlab::sobol {

// Each function below is written once, in place on a 32-bit word or on a GCC vector of them (the sobol
// sampler's lanes; in place because a 32-byte vector passed by value has a different ABI with and without
// AVX), with a by-value form for a word.

// The bits of a 32-bit word reversed: the halves, the bytes, then the bits within each byte swapped (bswap
// for a word).
template <class U>
[[gnu::always_inline]] inline void reverse_bits_in_place(U& v) {
  if constexpr (std::is_same_v<U, std::uint32_t>) {
    v = __builtin_bswap32(v);
  } else {
    v = (v >> 16) | (v << 16);
    v = ((v >> 8) & 0x00ff00ffu) | ((v & 0x00ff00ffu) << 8);
  }
  v = ((v >> 4) & 0x0f0f0f0fu) | ((v & 0x0f0f0f0fu) << 4);
  v = ((v >> 2) & 0x33333333u) | ((v & 0x33333333u) << 2);
  v = ((v >> 1) & 0x55555555u) | ((v & 0x55555555u) << 1);
}
inline std::uint32_t reverse_bits(std::uint32_t v) {
  reverse_bits_in_place(v);
  return v;
}

// Dimension 0 is the van der Corput sequence (the identity generator matrix, bit-reversed).
inline std::uint32_t dimension0(std::uint32_t i) { return reverse_bits(i); }

// Dimension 1: the generator matrix of the primitive polynomial x + 1 (all m_k = 1), whose columns are
// the rows of Pascal's triangle mod 2: v_0 = 2^31, v_k = v_(k-1) xor (v_(k-1) >> 1) (Joe and Kuo 2008).
// Bit 31 - j of v_k is C(k, j) mod 2, which by Lucas' theorem is 1 exactly when the bits of j are a subset
// of those of k. So bit 31 - j of dimension1(i) is the xor of the bits k of i over the supersets k of j:
// the value reversed is the superset (zeta) transform of i over the 5-bit positions, one xor-shift per
// position bit.
template <class U>
[[gnu::always_inline]] inline void superset_transform_in_place(U& z) {
  z ^= (z >> 1) & 0x55555555u;
  z ^= (z >> 2) & 0x33333333u;
  z ^= (z >> 4) & 0x0f0f0f0fu;
  z ^= (z >> 8) & 0x00ff00ffu;
  z ^= z >> 16;
}
inline std::uint32_t superset_transform(std::uint32_t z) {
  superset_transform_in_place(z);
  return z;
}
inline std::uint32_t dimension1(std::uint32_t i) { return reverse_bits(superset_transform(i)); }

// The Laine-Karras-style hash of Owen scrambling, on bit-reversed values: every step lets a bit depend
// only on the bits below it. The steps and constants are Vegdahl's ("Building a Better LK Hash", 2021),
// as pbrt-v4 uses.
template <class U>
[[gnu::always_inline]] inline void laine_karras_in_place(U& v, const U& seed) {
  v ^= v * 0x3d20adeau;
  v += seed;
  v *= (seed >> 16) | 1u;
  v ^= v * 0x05526c56u;
  v ^= v * 0x53a22864u;
}
inline std::uint32_t laine_karras(std::uint32_t v, std::uint32_t seed) {
  laine_karras_in_place(v, seed);
  return v;
}

// Nested uniform (Owen) scrambling by a hash (Burley 2020, "Practical Hash-based Owen Scrambling", JCGT
// 9(4)): in the value's own order each bit is flipped as a function of the seed and the more significant
// bits only, which keeps every (0, m, 2)-net a net.
inline std::uint32_t owen_scramble(std::uint32_t v, std::uint32_t seed) {
  return reverse_bits(laine_karras(reverse_bits(v), seed));
}

}  // namespace pathlab::sobol
