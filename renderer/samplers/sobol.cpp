// # sobol: Owen-scrambled Sobol' points, padded per dimension (Burley 2020)
//
// Each 2D pair d of a pixel's samples is the first two Sobol' dimensions, each nested-uniform scrambled
// with its own hash of (seed, pixel, d); each 1D value is the scrambled first dimension. The sample
// index is shuffled per dimension by an Owen scramble of its bits, which permutes every aligned block of
// 2^m indices within itself, so the first 2^m samples of every pair are a (0, m, 2)-net: one point in
// each elementary interval of area 2^-m. Different dimensions use independent scrambles and shuffles
// (padding), so each sample is uniform in [0,1)^n and estimates are unbiased; the samples of one pixel
// are not independent. Best at power-of-two sample counts; sample indices are global, so progressive
// renders continue the sequence.
//
// | key      | type             | default | meaning                                                     |
// |----------|------------------|---------|-------------------------------------------------------------|
// | scramble | "owen" or "none" | owen    | none: the raw points, the same in every pixel (biased; tests) |
#include "sobol.h"

#include <algorithm>
#include <cstring>

#include "../rng.h"
#include "../sampler.h"

namespace pathlab {

namespace {

// Four 32-bit lanes (GCC's vector extensions), two groups of them per fill of kBatch = 8 dimensions, through
// sobol.h's functions (the bit reversal by byte shuffles, below), so every lane's value equals theirs.
// Measured with `pathlab bench` (v1.1, 2 threads, samples/s over independent's, 9 repetitions): 0.90-0.92
// thus; with shift-and-mask reversals 0.885 thus, 0.843 with one group of four per fill, 0.837 with four
// groups, 0.85-0.87 with one group of eight 256-bit lanes (whose integer multiply moves many Xeons to a lower
// clock for the whole core).
using U32x4 = std::uint32_t __attribute__((vector_size(16)));
using I32x4 = std::int32_t __attribute__((vector_size(16)));
using F32x4 = float __attribute__((vector_size(16)));
using U8x16 = std::uint8_t __attribute__((vector_size(16)));

// The bits of each lane reversed, as sobol::reverse_bits: the bytes of each lane reversed by one byte
// shuffle, then each byte's two nibbles reversed through 16-entry tables and swapped. In the SSE4.2 clone
// each table lookup is one pshufb, about half the instructions of the five shift-and-mask steps; the
// baseline clone (SSE2 has no byte shuffle by a variable) does the lookups one byte at a time. Clang
// (the fuzz build) has no variable __builtin_shuffle and takes sobol.h's steps.
[[gnu::always_inline]] inline void reverse_lanes_in_place(U32x4& v) {
#if defined(__clang__)
  sobol::reverse_bits_in_place(v);
#else
  constexpr U8x16 kBytesReversed = {3, 2, 1, 0, 7, 6, 5, 4, 11, 10, 9, 8, 15, 14, 13, 12};
  constexpr U8x16 kNibbleReversed = {0x0, 0x8, 0x4, 0xc, 0x2, 0xa, 0x6, 0xe, 0x1, 0x9, 0x5, 0xd, 0x3, 0xb, 0x7, 0xf};
  constexpr U8x16 kNibbleReversedHigh = kNibbleReversed << 4;
  const U8x16 b = __builtin_shuffle(reinterpret_cast<const U8x16&>(v), kBytesReversed);
  const U8x16 r = __builtin_shuffle(kNibbleReversedHigh, b & 0x0f) | __builtin_shuffle(kNibbleReversed, b >> 4);
  v = reinterpret_cast<const U32x4&>(r);
#endif
}

// The x and y of eight dimensions (their seeds in three rows `row` apart) at the sample whose bit-reversed
// index is `reversed_index`, as in next_2d's comment. Compiled twice, for the x86-64 baseline and for
// SSE4.2 (whose four-lane 32-bit multiply pmulld the baseline lacks: it takes two 64-bit multiplies and
// shuffles per four lanes), and chosen once at load time; both give the same values
// (Samplers.SobolEqualsItsScalarDefinition).
[[gnu::target_clones("sse4.2", "default")]] void owen_pairs(std::uint32_t reversed_index, const std::uint32_t* seeds,
                                                            std::size_t row, float* x, float* y) {
  for (std::size_t half = 0; half < 8; half += 4) {
    U32x4 shuffle, seed_x, seed_y;
    std::memcpy(&shuffle, seeds + half, sizeof shuffle);
    std::memcpy(&seed_x, seeds + row + half, sizeof seed_x);
    std::memcpy(&seed_y, seeds + 2 * row + half, sizeof seed_y);
    U32x4 rw = U32x4{} + reversed_index;  // then reverse(w), w = LK(reverse(i))
    sobol::laine_karras_in_place(rw, shuffle);
    reverse_lanes_in_place(rw);
    U32x4 vx = rw, vy = rw;
    sobol::laine_karras_in_place(vx, seed_x);
    reverse_lanes_in_place(vx);
    sobol::superset_transform_in_place(vy);
    sobol::laine_karras_in_place(vy, seed_y);
    reverse_lanes_in_place(vy);
    // to_unit_float per lane: the top 24 bits, exactly representable, times 2^-24.
    const F32x4 fx = __builtin_convertvector((I32x4)(vx >> 8), F32x4) * 0x1p-24f;
    const F32x4 fy = __builtin_convertvector((I32x4)(vy >> 8), F32x4) * 0x1p-24f;
    std::memcpy(x + half, &fx, sizeof fx);
    std::memcpy(y + half, &fy, sizeof fy);
  }
}

}  // namespace

class SobolSampler final : public Sampler {
 public:
  struct Params {
    bool scramble = true;
    static Params read(JsonReader& r) { return {r.choice("scramble", "owen", {"owen", "none"}) == "owen"}; }
  };
  SobolSampler(Params p, const SamplerSetup& s) : m_p(p), m_pixel_hash(s.seed) {}

  void start_pixel_sample(std::uint64_t pixel, std::uint32_t index) override {
    m_pixel_hash(pixel);
    if (pixel != m_keys_pixel) {
      m_keys_pixel = pixel;
      m_keys_known = 0;
    }
    m_index = index;
    m_reversed_index = sobol::reverse_bits(index);
    m_dim = 0;
    m_batch_first = ~0u - kBatch;  // no dimension is in the batch
  }
  // Dimension d's key h (the pixel's hash mixed with d) gives three seeds: its low half the index
  // shuffle's, its high half the first value's, the high half of a multiple the second's. With
  // w = LK(reverse(i), shuffle seed) the shuffled index is i' = Owen(i) = reverse(w), and
  //   x = Owen(dimension0(i')) = reverse(LK(reverse(dimension0(i')))) = reverse(LK(reverse(w)))
  //   y = Owen(dimension1(i')) = reverse(LK(reverse(dimension1(reverse(w))))) = reverse(LK(zeta(reverse(w))))
  // (reverse(dimension1(v)) = zeta(v), the superset transform of sobol.h). reverse(i) is kept per sample.
  // A 1D value is the x of its dimension's pair.
  float next_1d() override { return slot(++m_dim).x(); }
  Vec2 next_2d() override { return slot(++m_dim); }
  std::unique_ptr<Sampler> clone() const override { return std::make_unique<SobolSampler>(*this); }

 private:
  // The pairs are computed kBatch dimensions at a time, one per lane: the values do not depend on the
  // batching.
  static constexpr std::uint32_t kBatch = 8;
  Vec2 slot(std::uint32_t d) {
    if (d - m_batch_first >= kBatch) fill(d);
    return m_batch[d - m_batch_first];
  }
  void fill(std::uint32_t first) {
    m_batch_first = first;
    if (!m_p.scramble) {
      const Vec2 raw(to_unit_float(sobol::dimension0(m_index)), to_unit_float(sobol::dimension1(m_index)));
      for (auto& v : m_batch) v = raw;
      return;
    }
    float x[kBatch], y[kBatch];
    owen_pairs(m_reversed_index, seeds(first), kSeedRow, x, y);
    for (std::uint32_t k = 0; k < kBatch; ++k) m_batch[k] = Vec2(x[k], y[k]);
  }

  // The seeds of dimension d depend on the pixel and d only, so those of a pixel's first kKeys dimensions
  // are kept across its samples (the render loop gives one sampler the samples of one pixel in turn);
  // dimensions are drawn in order, so the known ones are always 1 ... m_keys_known. They are stored as
  // three rows (shuffle, x, y seeds) of consecutive dimensions, so a batch loads each row's lanes at once.
  static constexpr std::uint32_t kKeys = 64, kSeedRow = kKeys + kBatch;
  // The seeds of dimensions first ... first + kBatch - 1: rows of kSeedRow apart.
  const std::uint32_t* seeds(std::uint32_t first) {
    std::uint32_t* out = first + kBatch - 1 <= kKeys ? m_seeds + (first - 1) : m_spill;
    const std::uint32_t known = out == m_spill ? 0 : m_keys_known;
    for (std::uint32_t k = 0; k < kBatch; ++k) {
      const std::uint32_t d = first + k;
      if (d <= known) continue;
      const std::uint64_t h = m_pixel_hash.dimension(d);
      out[k] = static_cast<std::uint32_t>(h);
      out[k + kSeedRow] = static_cast<std::uint32_t>(h >> 32);
      out[k + 2 * kSeedRow] = static_cast<std::uint32_t>((h * 0xd1342543de82ef95ULL) >> 32);
    }
    if (out != m_spill) m_keys_known = std::max(m_keys_known, first + kBatch - 1);
    return out;
  }

  Params m_p;
  PixelHash m_pixel_hash;
  std::uint32_t m_index = 0, m_reversed_index = 0, m_dim = 0, m_batch_first = 0;
  Vec2 m_batch[kBatch];
  std::uint64_t m_keys_pixel = ~0ull;
  std::uint32_t m_keys_known = 0;
  std::uint32_t m_seeds[3 * kSeedRow] = {};
  std::uint32_t m_spill[3 * kSeedRow] = {};  // a batch beyond the kept dimensions
};

PATHLAB_REGISTER_SAMPLER(
    SobolSampler, "sobol", kIndependentPixels,
    "Owen-scrambled Sobol' (0,2)-sequence per dimension pair, index shuffled per pair (Burley 2020)");

}  // namespace pathlab
