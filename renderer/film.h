// The film: per pixel, double-precision sums of the sample values and of their squares, and the count
// of valid samples, so the mean and the per-pixel variance of the mean are both available. Splats (light
// tracing, sample_sink.h) have their own sums, made on first use, divided by the samples per pixel
// rendered into the film (splat_spp) rather than by the pixel's own count.
//
// Variance with splats: a pixel's estimate is (1/N) [sum over its own samples of their values (own-pixel
// splats folded in) + sum over the other pixels' samples j of their splats S_j]. With independent samples
// the terms are independent, so Var = s^2/N + (1/N^2) sum_j Var(S_j). The film estimates sum_j Var(S_j) by
// sum_j S_j^2, which overstates it by sum_j (E S_j)^2: conservative, and small, since a sample of another
// pixel splats into this one rarely (E S_j is the pixel's light-tracing value spread over many samples).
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
  // Splats into `pixel`: the sum of the samples' splats and the sum of their squares (each sample's
  // splats into the pixel summed before squaring).
  void add_splats(std::size_t pixel, const Color3d& sum, const Color3d& sum_sq) {
    if (m_splat_sum.empty()) allocate_splats();
    m_splat_sum[pixel] += sum;
    m_splat_sum_sq[pixel] += sum_sq;
  }
  // Counts `spp` more samples per pixel into the splats' normalisation (render() calls it once per render).
  void add_splat_spp(std::uint64_t spp) { m_splat_spp += spp; }
  bool has_splats() const { return !m_splat_sum.empty(); }

  // Adaptive sampling's half buffer (adaptive.h): per pixel, the sum of its class-A samples, kept once
  // track_class_a() has made it (the render loop adds each class-A sample to it as well as to the sums).
  void track_class_a() { m_sum_a.assign(m_count.size(), Color3d::Zero()); }
  bool tracks_class_a() const { return !m_sum_a.empty(); }
  void add_class_a(std::size_t pixel, const Color& value) { m_sum_a[pixel] += value.cast<double>(); }
  const Color3d& sum(std::size_t pixel) const { return m_sum[pixel]; }
  const Color3d& sum_class_a(std::size_t pixel) const { return m_sum_a[pixel]; }

  // Makes the pixel hold an estimate combined elsewhere (a learning algorithm's iterations, render.cpp):
  // the sums of `count` samples whose mean and variance of the mean are the given ones. Only for a film
  // without splats, and before nothing else is added to the pixel.
  void set_estimate(std::size_t pixel, const Color3d& mean, const Color3d& variance_of_mean, std::uint64_t count);

  std::uint64_t count(std::size_t pixel) const { return m_count[pixel]; }
  Color3d mean(std::size_t pixel) const;
  // Unbiased estimate of the variance of the pixel mean: s^2 / n.
  Color3d variance_of_mean(std::size_t pixel) const;
  double mean_luminance() const;  // average over pixels and channels of the mean (for tests)

  // Linear float RGB images, row-major from the top-left.
  std::vector<float> mean_image() const;
  std::vector<float> variance_image() const;
  std::vector<float> count_image() const;  // each pixel's valid samples, the same in the three channels

 private:
  void allocate_splats();
  int m_width, m_height;
  std::vector<Color3d> m_sum, m_sum_sq;
  std::vector<std::uint64_t> m_count;
  std::vector<Color3d> m_splat_sum, m_splat_sum_sq;  // empty until the first splat
  std::vector<Color3d> m_sum_a;                      // empty unless track_class_a()
  std::uint64_t m_splat_spp = 0;
};

}  // namespace pathlab
