#include "film.h"

namespace pathlab {

Film::Film(int width, int height)
    : m_width(width),
      m_height(height),
      m_sum(static_cast<std::size_t>(width) * height, Color3d::Zero()),
      m_sum_sq(m_sum.size(), Color3d::Zero()),
      m_count(m_sum.size(), 0) {}

void Film::merge(const Film& other) {
  for (std::size_t i = 0; i < m_count.size(); ++i) {
    m_sum[i] += other.m_sum[i];
    m_sum_sq[i] += other.m_sum_sq[i];
    m_count[i] += other.m_count[i];
  }
}

Color3d Film::mean(std::size_t pixel) const {
  return m_count[pixel] ? Color3d(m_sum[pixel] / static_cast<double>(m_count[pixel])) : Color3d::Zero();
}

Color3d Film::variance_of_mean(std::size_t pixel) const {
  const double n = static_cast<double>(m_count[pixel]);
  if (n < 2.0) return Color3d::Zero();
  const Color3d m = m_sum[pixel] / n;
  const Color3d s2 = ((m_sum_sq[pixel] - n * m * m) / (n - 1.0)).max(0.0);
  return s2 / n;
}

double Film::mean_luminance() const {
  double acc = 0.0;
  for (std::size_t i = 0; i < m_count.size(); ++i) acc += mean(i).mean();
  return acc / static_cast<double>(m_count.size());
}

std::vector<float> Film::mean_image() const {
  std::vector<float> out(3 * m_count.size());
  for (std::size_t i = 0; i < m_count.size(); ++i) {
    const Color3d m = mean(i);
    for (int c = 0; c < 3; ++c) out[3 * i + c] = static_cast<float>(m[c]);
  }
  return out;
}

std::vector<float> Film::variance_image() const {
  std::vector<float> out(3 * m_count.size());
  for (std::size_t i = 0; i < m_count.size(); ++i) {
    const Color3d v = variance_of_mean(i);
    for (int c = 0; c < 3; ++c) out[3 * i + c] = static_cast<float>(v[c]);
  }
  return out;
}

}  // namespace pathlab
