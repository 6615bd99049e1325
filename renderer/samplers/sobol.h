// The first two dimensions of the Sobol' sequence and hash-based Owen scrambling, for the sobol sampler
// and its tests.
#pragma once

#include <cstdint>

namespace pathlab::sobol {

// The byte order reversed by bswap, then the bits within each byte.
inline std::uint32_t reverse_bits(std::uint32_t v) {
  v = __builtin_bswap32(v);
  v = ((v >> 4) & 0x0f0f0f0fu) | ((v & 0x0f0f0f0fu) << 4);
  v = ((v >> 2) & 0x33333333u) | ((v & 0x33333333u) << 2);
  return ((v >> 1) & 0x55555555u) | ((v & 0x55555555u) << 1);
}

// Dimension 0 is the van der Corput sequence (the identity generator matrix, bit-reversed).
inline std::uint32_t dimension0(std::uint32_t i) { return reverse_bits(i); }

// Dimension 1: the generator matrix of the primitive polynomial x + 1 (all m_k = 1), whose columns are
// the rows of Pascal's triangle mod 2: v_1 = 2^31, v_k = v_(k-1) xor (v_(k-1) >> 1) (Joe and Kuo 2008).
// The product with the index's bits is taken a byte at a time from tables; since it is linear over the
// bits, the same tables with the columns permuted give it in bit-reversed form as well:
//   dimension1(i)                       = xor of v_k over the set bits k of i;
//   reverse(dimension1(reverse(w)))     = xor of reverse(v_(31-j)) over the set bits j of w.
struct Dimension1Tables {
  std::uint32_t forward[4][256], reversed[4][256];
  static constexpr std::uint32_t reverse(std::uint32_t v) {
    std::uint32_t r = 0;
    for (int k = 0; k < 32; ++k) r |= ((v >> k) & 1u) << (31 - k);
    return r;
  }
  constexpr Dimension1Tables() : forward{}, reversed{} {
    std::uint32_t v[32] = {};
    v[0] = 1u << 31;
    for (int k = 1; k < 32; ++k) v[k] = v[k - 1] ^ (v[k - 1] >> 1);
    for (int b = 0; b < 4; ++b)
      for (int byte = 0; byte < 256; ++byte)
        for (int j = 0; j < 8; ++j)
          if (byte & (1 << j)) {
            forward[b][byte] ^= v[8 * b + j];
            reversed[b][byte] ^= reverse(v[31 - (8 * b + j)]);
          }
  }
  static std::uint32_t apply(const std::uint32_t (&t)[4][256], std::uint32_t i) {
    return t[0][i & 0xffu] ^ t[1][(i >> 8) & 0xffu] ^ t[2][(i >> 16) & 0xffu] ^ t[3][i >> 24];
  }
};
inline constexpr Dimension1Tables kDimension1;
inline std::uint32_t dimension1(std::uint32_t i) { return Dimension1Tables::apply(kDimension1.forward, i); }
// reverse(dimension1(reverse(w))), without either reversal.
inline std::uint32_t dimension1_reversed(std::uint32_t w) { return Dimension1Tables::apply(kDimension1.reversed, w); }

// The Laine-Karras-style hash of Owen scrambling, on bit-reversed values: every step lets a bit depend
// only on the bits below it. The steps and constants are Vegdahl's ("Building a Better LK Hash", 2021),
// as pbrt-v4 uses.
inline std::uint32_t laine_karras(std::uint32_t v, std::uint32_t seed) {
  v ^= v * 0x3d20adeau;
  v += seed;
  v *= (seed >> 16) | 1u;
  v ^= v * 0x05526c56u;
  v ^= v * 0x53a22864u;
  return v;
}

// Nested uniform (Owen) scrambling by a hash (Burley 2020, "Practical Hash-based Owen Scrambling", JCGT
// 9(4)): in the value's own order each bit is flipped as a function of the seed and the more significant
// bits only, which keeps every (0, m, 2)-net a net.
inline std::uint32_t owen_scramble(std::uint32_t v, std::uint32_t seed) {
  return reverse_bits(laine_karras(reverse_bits(v), seed));
}

}  // namespace pathlab::sobol
