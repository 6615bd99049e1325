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

#include "../rng.h"
#include "../sampler.h"

namespace pathlab {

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
  // With w = LK(reverse(i)) the shuffled index i' = Owen(i) = reverse(w) in bit-reversed form:
  //   x = Owen(dimension0(i')) = reverse(LK(reverse(dimension0(i')))) = reverse(LK(reverse(w)))
  //   y = Owen(dimension1(i')) = reverse(LK(reverse(dimension1(reverse(w))))) = reverse(LK(dimension1_reversed(w)))
  // reverse(i) is kept per sample. A 1D value is the x of its dimension's pair.
  float next_1d() override { return slot(++m_dim).x(); }
  Vec2 next_2d() override { return slot(++m_dim); }
  std::unique_ptr<Sampler> clone() const override { return std::make_unique<SobolSampler>(*this); }

 private:
  // The pairs are computed kBatch dimensions at a time: their hash chains are independent of each other,
  // so the processor overlaps them instead of waiting on one chain of multiplies per call. The values do
  // not depend on the batching.
  static constexpr std::uint32_t kBatch = 4;
  Vec2 slot(std::uint32_t d) {
    if (d - m_batch_first >= kBatch) fill(d);
    return m_batch[d - m_batch_first];
  }
  // Per dimension d: the pixel's hash (kept across its samples) mixed with d. The low half seeds the
  // index shuffle, the high half the first value's scramble, a multiple of it the second's.
  void fill(std::uint32_t first) {
    m_batch_first = first;
    if (!m_p.scramble) {
      const Vec2 raw(to_unit_float(sobol::dimension0(m_index)), to_unit_float(sobol::dimension1(m_index)));
      for (auto& v : m_batch) v = raw;
      return;
    }
    for (std::uint32_t k = 0; k < kBatch; ++k) {
      const std::uint64_t h = key(first + k);
      const std::uint32_t w = sobol::laine_karras(m_reversed_index, static_cast<std::uint32_t>(h));
      const std::uint32_t seed_y = static_cast<std::uint32_t>((h * 0xd1342543de82ef95ULL) >> 32);
      m_batch[k] = Vec2(to_unit_float(sobol::reverse_bits(
                            sobol::laine_karras(sobol::reverse_bits(w), static_cast<std::uint32_t>(h >> 32)))),
                        to_unit_float(sobol::reverse_bits(sobol::laine_karras(sobol::dimension1_reversed(w), seed_y))));
    }
  }

  // Dimension d's key depends on the pixel and d only, so the keys of a pixel's first kKeys dimensions
  // are kept across its samples (the render loop gives one sampler the samples of one pixel in turn);
  // dimensions are drawn in order, so the known ones are always 1 ... m_keys_known.
  static constexpr std::uint32_t kKeys = 64;
  std::uint64_t key(std::uint32_t d) {
    if (d <= m_keys_known) return m_keys[d - 1];
    const std::uint64_t h = m_pixel_hash.dimension(d);
    if (d == m_keys_known + 1 && d <= kKeys) {
      m_keys[d - 1] = h;
      m_keys_known = d;
    }
    return h;
  }

  Params m_p;
  PixelHash m_pixel_hash;
  std::uint64_t m_keys_pixel = ~0ull;
  std::uint32_t m_keys_known = 0;
  std::uint64_t m_keys[kKeys] = {};
  std::uint32_t m_index = 0, m_reversed_index = 0, m_dim = 0, m_batch_first = 0;
  Vec2 m_batch[kBatch];
};

PATHLAB_REGISTER_SAMPLER(
    SobolSampler, "sobol", false,
    "Owen-scrambled Sobol' (0,2)-sequence per dimension pair, index shuffled per pair (Burley 2020)");

}  // namespace pathlab
