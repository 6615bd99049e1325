#include "film.h"

namespace pathlab {

Film::Film(int width, int height)
    : m_width(width),
      m_height(height),
      m_sum(static_cast<std::size_t>(width) * height, Color3d::Zero()),
      m_sum_sq(m_sum.size(), Color3d::Zero()),
      m_count(m_sum.size(), 0) {}

void Film::allocate_splats() {
  m_splat_sum.assign(m_count.size(), Color3d::Zero());
  m_splat_sum_sq.assign(m_count.size(), Color3d::Zero());
}

void Film::merge(const Film& other) {
  for (std::size_t i = 0; i < m_count.size(); ++i) {
    m_sum[i] += other.m_sum[i];
    m_sum_sq[i] += other.m_sum_sq[i];
    m_count[i] += other.m_count[i];
  }
  if (other.has_splats()) {
    if (!has_splats()) allocate_splats();
    for (std::size_t i = 0; i < m_count.size(); ++i) {
      m_splat_sum[i] += other.m_splat_sum[i];
      m_splat_sum_sq[i] += other.m_splat_sum_sq[i];
    }
  }
  m_splat_spp += other.m_splat_spp;
  if (other.tracks_class_a()) {
    if (!tracks_class_a()) track_class_a();
    for (std::size_t i = 0; i < m_count.size(); ++i) m_sum_a[i] += other.m_sum_a[i];
  }
}

void Film::set_estimate(std::size_t pixel, const Color3d& mean, const Color3d& variance_of_mean, std::uint64_t count) {
  const double n = static_cast<double>(count);
  m_count[pixel] = count;
  m_sum[pixel] = mean * n;
  // variance_of_mean() = (sum_sq - n m^2) / ((n - 1) n)
  m_sum_sq[pixel] =
      count < 2 ? Color3d(mean * mean * n) : Color3d(variance_of_mean * (n * (n - 1.0)) + n * mean * mean);
}

Color3d Film::mean(std::size_t pixel) const {
  Color3d m = m_count[pixel] ? Color3d(m_sum[pixel] / static_cast<double>(m_count[pixel])) : Color3d::Zero();
  if (has_splats() && m_splat_spp > 0) m += m_splat_sum[pixel] / static_cast<double>(m_splat_spp);
  return m;
}

Color3d Film::variance_of_mean(std::size_t pixel) const {
  const double n = static_cast<double>(m_count[pixel]);
  if (n < 2.0) return Color3d::Zero();
  const Color3d m = m_sum[pixel] / n;
  const Color3d s2 = ((m_sum_sq[pixel] - n * m * m) / (n - 1.0)).max(0.0);
  Color3d v = s2 / n;
  if (has_splats() && m_splat_spp > 0) {
    const double ns = static_cast<double>(m_splat_spp);
    v += m_splat_sum_sq[pixel] / (ns * ns);  // conservative: see film.h
  }
  return v;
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

std::vector<float> Film::count_image() const {
  std::vector<float> out(3 * m_count.size());
  for (std::size_t i = 0; i < m_count.size(); ++i)
    out[3 * i] = out[3 * i + 1] = out[3 * i + 2] = static_cast<float>(m_count[i]);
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
