// The independent sampler's class, visible to the samplers that draw their jitter from it.
#pragma once

#include "../rng.h"
#include "../sampler.h"

namespace pathlab {

// A counter-based hash of (seed, pixel, sample index, dimension): value d of sample i of a pixel is
//   mix64(s_i + (d + 1) gamma),  s_i = mix64(H(seed, pixel) + i gamma'),
// the splitmix64 generator (Steele, Lea and Flood 2014: a Weyl sequence of increment gamma through the
// bijective mixer mix64) started at a hashed point per sample. Each call takes one 64-bit output: both
// halves for a 2D value, the high half for a 1D value. The samples of a pixel start at unrelated points
// of the 2^64 Weyl sequence (two starts fall within 2^16 steps of each other with probability ~2^-47),
// so values are independent across samples, dimensions, pixels and seeds to the quality of splitmix64.
class IndependentSampler final : public Sampler {
 public:
  struct Params {
    static Params read(JsonReader&) { return {}; }
  };
  IndependentSampler(Params, const SamplerSetup& s) : m_pixel_hash(s.seed) {}

  void start_pixel_sample(std::uint64_t pixel, std::uint32_t index) override {
    m_state = mix64(m_pixel_hash(pixel) + kSampleGamma * (static_cast<std::uint64_t>(index) + 1));
  }
  float next_1d() override { return to_unit_float(static_cast<std::uint32_t>(next_u64() >> 32)); }
  Vec2 next_2d() override {
    const std::uint64_t v = next_u64();
    return Vec2(to_unit_float(static_cast<std::uint32_t>(v >> 32)), to_unit_float(static_cast<std::uint32_t>(v)));
  }
  std::unique_ptr<Sampler> clone() const override { return std::make_unique<IndependentSampler>(*this); }

 private:
  static constexpr std::uint64_t kGamma = 0x9e3779b97f4a7c15ULL;        // splitmix64's increment
  static constexpr std::uint64_t kSampleGamma = 0xd1b54a32d192ed03ULL;  // another odd constant, for sample starts
  std::uint64_t next_u64() { return mix64(m_state += kGamma); }

  PixelHash m_pixel_hash;
  std::uint64_t m_state = 0;
};

}  // namespace pathlab
