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
#include "../rng.h"
#include "../sampler.h"
#include "sobol.h"

namespace pathlab {

class SobolSampler final : public Sampler {
 public:
  struct Params {
    bool scramble = true;
    static Params read(JsonReader& r) { return {r.choice("scramble", "owen", {"owen", "none"}) == "owen"}; }
  };
  SobolSampler(Params p, const SamplerSetup& s) : m_p(p), m_seed(s.seed) {}

  void start_pixel_sample(std::uint64_t pixel, std::uint32_t index) override {
    m_pixel = pixel;
    m_index = index;
    m_dim = 0;
  }
  float next_1d() override {
    const std::uint64_t h = next_hash();
    return to_unit_float(scrambled(sobol::dimension0(shuffled(h)), h >> 32));
  }
  Vec2 next_2d() override {
    const std::uint64_t h = next_hash();
    const std::uint32_t i = shuffled(h);
    const std::uint64_t h2 = mix64(h);
    return Vec2(to_unit_float(scrambled(sobol::dimension0(i), h >> 32)),
                to_unit_float(scrambled(sobol::dimension1(i), h2 >> 32)));
  }
  std::unique_ptr<Sampler> clone() const override { return std::make_unique<SobolSampler>(*this); }

 private:
  std::uint64_t next_hash() { return hash_key(m_seed, m_pixel, m_dim++); }
  std::uint32_t shuffled(std::uint64_t h) const {
    return m_p.scramble ? sobol::owen_scramble(m_index, static_cast<std::uint32_t>(h)) : m_index;
  }
  std::uint32_t scrambled(std::uint32_t v, std::uint64_t seed) const {
    return m_p.scramble ? sobol::owen_scramble(v, static_cast<std::uint32_t>(seed)) : v;
  }

  Params m_p;
  std::uint64_t m_seed;
  std::uint64_t m_pixel = 0;
  std::uint32_t m_index = 0, m_dim = 0;
};

PATHLAB_REGISTER_SAMPLER(SobolSampler, "sobol", false,
                         "Owen-scrambled Sobol' (0,2)-sequence per dimension pair, index shuffled per pair (Burley 2020)");

}  // namespace pathlab
