// What guided's passes share (guided.cpp): the records a tile makes of its samples, and the pass of one
// iteration, its SD-tree sampled by the iteration's samples and, unless the iteration is the last, learning
// from their records.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include "../splitting.h"
#include "sd_tree.h"

namespace pathlab::algorithms::guided_detail {

using guiding::SDTree;

// One record of incident radiance: the spatial leaf, the direction on the unit square, the value, and the
// record's gradient of the KL divergence for the leaf's BRDF fraction (0 when it is not learnt).
struct GuideRecord {
  std::uint32_t leaf;
  Vec2 u;
  float value;
  float fraction_gradient;
  float outgoing;  // the luminance of the vertex's L_r estimate (the leaf's adjoint)
};
struct PixelRecord {
  std::uint32_t pixel;
  float value;  // the sample's luminance
};
struct GuideRecords final : TileRecord {
  std::vector<GuideRecord> entries;
  std::vector<PixelRecord> pixels;  // splitting = "adrrs" only
  SplittingRecords split;           // rr = "adrrs" or "ears" only
};

// What a pass records besides the tree.
struct PassOptions {
  bool learn_fraction = false, box_directions = false, pixel_estimates = false;
};

// The SD-tree of one iteration: sampled by its samples, recording them unless the iteration is the last.
class GuidedPass final : public guiding::GuidePass {
 public:
  // The pixel sums and counts carry over from the previous pass (none for the first).
  GuidedPass(SDTree tree, bool recording, PassOptions options, std::uint32_t spp, std::size_t peak_bytes,
             std::size_t pixels, const GuidedPass* previous, std::optional<SplittingState> split)
      : m_tree(std::move(tree)),
        m_split(std::move(split)),
        m_recording(recording),
        m_options(options),
        m_spp(spp),
        m_peak(std::max(peak_bytes, m_tree.bytes())) {
    if (!options.pixel_estimates) return;
    m_pixel_sum.assign(pixels, 0.0);
    m_pixel_count.assign(pixels, 0);
    m_pixel_estimate.assign(pixels, 0.0f);
    if (!previous || previous->m_pixel_sum.size() != pixels) return;
    m_pixel_sum = previous->m_pixel_sum;
    m_pixel_count = previous->m_pixel_count;
    for (std::size_t p = 0; p < pixels; ++p)
      if (m_pixel_count[p]) m_pixel_estimate[p] = static_cast<float>(m_pixel_sum[p] / m_pixel_count[p]);
  }
  // The mean luminance of the pixel's training samples so far (0: none).
  float pixel_estimate(std::size_t pixel) const {
    return pixel < m_pixel_estimate.size() ? m_pixel_estimate[pixel] : 0.0f;
  }
  const SDTree& tree() const override { return m_tree; }
  // The learnt roulette's state (rr adrrs or ears; null otherwise).
  const SplittingState* split() const { return m_split ? &*m_split : nullptr; }
  SplittingState* split() { return m_split ? &*m_split : nullptr; }
  SDTree take_tree() { return std::move(m_tree); }
  std::uint32_t spp() const { return m_spp; }
  std::size_t peak_bytes() const { return m_peak; }

  std::unique_ptr<TileRecord> make_tile_record() const override {
    if (!m_recording) return nullptr;
    return std::make_unique<GuideRecords>();
  }
  void merge(TileRecord& r) override {
    auto& records = static_cast<GuideRecords&>(r);
    for (const GuideRecord& e : records.entries) {
      guiding::GuideLeaf& leaf = m_tree.leaf(e.leaf);
      if (m_options.box_directions) {
        leaf.recording.record_box(e.u, e.value);
      } else {
        leaf.recording.record(e.u, e.value);
      }
      if (m_options.learn_fraction) leaf.optimizer.add(e.fraction_gradient);
      if (std::isfinite(e.outgoing)) {
        leaf.outgoing_sum += e.outgoing;
        ++leaf.outgoing_count;
      }
    }
    for (const PixelRecord& r : records.pixels)
      if (r.pixel < m_pixel_sum.size()) {
        m_pixel_sum[r.pixel] += r.value;
        ++m_pixel_count[r.pixel];
      }
    records.entries.clear();
    records.pixels.clear();
    if (m_split) m_split->merge(records.split);
  }
  json describe() const override {
    std::size_t nodes = 0;
    int depth = 0;
    double lo = 1.0, hi = 0.0, sum = 0.0;
    for (std::size_t i = 0; i < m_tree.leaves(); ++i) {
      const guiding::GuideLeaf& l = m_tree.leaf(static_cast<std::uint32_t>(i));
      nodes += l.sampling.nodes();
      depth = std::max(depth, l.sampling.depth());
      lo = std::min(lo, double(l.brdf_fraction));
      hi = std::max(hi, double(l.brdf_fraction));
      sum += l.brdf_fraction;
    }
    json tree = {{"spatial_leaves", m_tree.leaves()},
                 {"spatial_depth", m_tree.depth()},
                 {"dtree_nodes", nodes},
                 {"dtree_depth", depth},
                 {"bytes", m_tree.bytes()},
                 {"peak_bytes", m_peak}};
    if (m_options.learn_fraction)
      tree["brdf_fraction"] = {{"min", lo}, {"mean", sum / static_cast<double>(m_tree.leaves())}, {"max", hi}};
    json j = {{"sd_tree", tree}};
    if (m_split) j.update(m_split->describe());
    return j;
  }

 private:
  SDTree m_tree;
  std::optional<SplittingState> m_split;
  bool m_recording;
  PassOptions m_options;
  std::vector<double> m_pixel_sum;
  std::vector<std::uint32_t> m_pixel_count;
  std::vector<float> m_pixel_estimate;
  std::uint32_t m_spp;
  std::size_t m_peak;
};

}  // namespace pathlab::algorithms::guided_detail
