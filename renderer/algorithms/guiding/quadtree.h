// What the D-tree's recording (sd_tree.cpp) and its frozen density (dtree_density.cpp) share: a node's
// quadrant of a point and the point within it, and a quadtree's depth.
#pragma once

#include <algorithm>
#include <bit>
#include <cstdint>
#include <vector>

#include "../../math.h"

namespace pathlab::guiding::quadtree {

// The depth of a quadtree whose nodes list their four children (0: none) after their parents; 1 for the root
// alone or no nodes.
template <typename Node>
inline int depth(const std::vector<Node>& nodes) {
  std::vector<int> d(nodes.size(), 1);
  int deepest = 1;
  for (std::size_t n = 0; n < nodes.size(); ++n)
    for (std::uint32_t c : nodes[n].child)
      if (c) deepest = std::max(deepest, d[c] = d[n] + 1);
  return deepest;
}

inline constexpr float kBelowOne = 0x1.fffffep-1f;  // the float before 1

// The float before a positive finite x.
inline float below(float x) { return std::bit_cast<float>(std::bit_cast<std::uint32_t>(x) - 1u); }

// The quadrant of u in its node, and u rescaled into that quadrant.
inline int quadrant(Vec2& u) {
  const int qx = u.x() >= 0.5f, qy = u.y() >= 0.5f;
  u.x() = std::min(2.0f * u.x() - static_cast<float>(qx), kBelowOne);
  u.y() = std::min(2.0f * u.y() - static_cast<float>(qy), kBelowOne);
  return qx + 2 * qy;
}

}  // namespace pathlab::guiding::quadtree
