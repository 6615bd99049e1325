// The independent sampler's class, visible to the samplers that draw their jitter from it.
#pragma once

#include "../rng.h"
#include "../sampler.h"

namespace pathlab {

// One pcg32 stream per (seed, pixel); sample i's dimension d is the stream's output i * 2^16 + d, as in
// pbrt-v4's IndependentSampler. The samples of a pixel are disjoint stretches of one stream (a path
// draws far fewer than 2^16 values: 10000 bounces at 6 values each), so they are as independent as
// pcg32's outputs; state and stream are hashed from (seed, pixel), so pixels and seeds are too.
class IndependentSampler final : public Sampler {
 public:
  struct Params {
    static Params read(JsonReader&) { return {}; }
  };
  IndependentSampler(Params, const SamplerSetup& s) : m_seed(s.seed) {}

  void start_pixel_sample(std::uint64_t pixel, std::uint32_t index) override {
    m_rng.seed(hash_key(m_seed, pixel), hash_key(m_seed, pixel, 0x632be59bd9b4e019ULL));
    m_rng.advance(static_cast<std::uint64_t>(index) << 16);
  }
  float next_1d() override { return to_unit_float(m_rng()); }
  Vec2 next_2d() override {
    const float a = next_1d();
    return Vec2(a, next_1d());
  }
  std::unique_ptr<Sampler> clone() const override { return std::make_unique<IndependentSampler>(*this); }

 private:
  std::uint64_t m_seed;
  pcg32 m_rng;
};

}  // namespace pathlab
