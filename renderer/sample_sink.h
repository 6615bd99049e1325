// What one camera sample contributes besides the value radiance() returns for its own pixel: splats to the
// pixel a light-subpath vertex projects to (bdpt's light tracing, t = 1), and values of auxiliary layers
// (bdpt's per-strategy images). The algorithm appends entries; the render loop folds the sample's
// main-layer entries for its own pixel into its value and merges the rest into the film in a fixed order
// (render.cpp), so images stay bit-identical for any thread count.
//
// Normalisation (pbrt-v4's convention): a film pixel's value is the mean of its own samples plus the sum of
// the splats it received divided by the samples per pixel. With one light subpath per camera sample and the
// camera's importance spread over the whole rendered film, that is the light-tracing estimate of the pixel.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "math.h"

namespace pathlab {

class SampleSink {
 public:
  struct Entry {
    std::uint32_t layer;  // 0: the image; 1..: the algorithm's layers(), in order
    std::int32_t x, y;    // image pixel (full-image coordinates, before any crop)
    Color value;
  };
  // The render loop's capacity: more entries than this in one sample are dropped and counted (a guard;
  // bdpt's depth cap keeps its splats below it). A sink of capacity 0 drops everything.
  static constexpr std::size_t kCapacity = 4096;

  explicit SampleSink(std::size_t capacity = 0) : m_capacity(capacity) { m_entries.reserve(capacity); }
  void add(std::uint32_t layer, int x, int y, const Color& value) {
    if (m_entries.size() < m_capacity)
      m_entries.push_back({layer, x, y, value});
    else
      ++m_dropped;
  }
  void clear() { m_entries.clear(); }
  const std::vector<Entry>& entries() const { return m_entries; }
  std::vector<Entry>& entries() { return m_entries; }
  std::uint64_t dropped() const { return m_dropped; }

  // Memory an algorithm keeps across the samples of one worker (bdpt's subpath arrays), made on first use, so
  // the sample loop allocates nothing: n values of T, their contents left from the previous sample.
  template <typename T>
  T* workspace(std::size_t n) {
    auto* w = dynamic_cast<Typed<T>*>(m_workspace.get());
    if (!w || w->data.size() < n) {
      auto fresh = std::make_unique<Typed<T>>();
      fresh->data.resize(n);
      w = fresh.get();
      m_workspace = std::move(fresh);
    }
    return w->data.data();
  }

 private:
  struct Workspace {
    virtual ~Workspace() = default;
  };
  template <typename T>
  struct Typed final : Workspace {
    std::vector<T> data;
  };
  std::unique_ptr<Workspace> m_workspace;
  std::size_t m_capacity;
  std::vector<Entry> m_entries;
  std::uint64_t m_dropped = 0;
};

}  // namespace pathlab
