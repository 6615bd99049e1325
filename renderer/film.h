// The film: per pixel, double-precision sums of the sample values and of their squares, and the count
// of valid samples, so the mean and the per-pixel variance of the mean are both available.
#pragma once

#include <vector>

#include "math.h"

namespace pathlab {

class Film {
 public:
  Film(int width, int height);

  int width() const { return m_width; }
  int height() const { return m_height; }
  std::size_t pixel_count() const { return m_count.size(); }

  void add(std::size_t pixel, const Color& value) {
    const Color3d v = value.cast<double>();
    m_sum[pixel] += v;
    m_sum_sq[pixel] += v * v;
    ++m_count[pixel];
  }
  void merge(const Film& other);

  std::uint64_t count(std::size_t pixel) const { return m_count[pixel]; }
  Color3d mean(std::size_t pixel) const;
  // Unbiased estimate of the variance of the pixel mean: s^2 / n.
  Color3d variance_of_mean(std::size_t pixel) const;
  double mean_luminance() const;  // average over pixels and channels of the mean (for tests)

  // Linear float RGB images, row-major from the top-left.
  std::vector<float> mean_image() const;
  std::vector<float> variance_image() const;

 private:
  int m_width, m_height;
  std::vector<Color3d> m_sum, m_sum_sq;
  std::vector<std::uint64_t> m_count;
};

}  // namespace pathlab
