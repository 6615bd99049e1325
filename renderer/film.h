// The film: per pixel, double-precision sums of the sample values and of their squares, and the count
// of valid samples, so the mean and the per-pixel variance of the mean are both available.
#pragma once

#include <filesystem>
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

// Writes linear float RGB (3 channels) as OpenEXR; raises std::runtime_error on failure.
void write_exr(const std::filesystem::path& file, const std::vector<float>& rgb, int width, int height);
// Writes an 8-bit sRGB preview (clamped, no tone mapping beyond exposure 1).
void write_png(const std::filesystem::path& file, const std::vector<float>& rgb, int width, int height);
// Reads an RGB(A) float image; returns the first three channels.
std::vector<float> read_image(const std::filesystem::path& file, int& width, int& height);
// Loads the image module (OpenImageIO and the libraries it links) now rather than at the first image
// read or write; raises std::runtime_error as they would. `pathlab bench` uses it to measure its cost.
void load_image_module();

}  // namespace pathlab
