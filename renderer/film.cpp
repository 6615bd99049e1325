#include "film.h"

#include <OpenImageIO/imageio.h>

#include <stdexcept>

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

namespace {
void write_image(const std::filesystem::path& file, const void* data, OIIO::TypeDesc type, int width, int height,
                 const OIIO::ImageSpec& spec_in) {
  auto out = OIIO::ImageOutput::create(file.string());
  if (!out) throw std::runtime_error(file.string() + ": cannot create image writer: " + OIIO::geterror());
  OIIO::ImageSpec spec = spec_in;
  spec.width = width;
  spec.height = height;
  if (!out->open(file.string(), spec)) throw std::runtime_error(file.string() + ": " + out->geterror());
  if (!out->write_image(type, data)) throw std::runtime_error(file.string() + ": " + out->geterror());
  if (!out->close()) throw std::runtime_error(file.string() + ": " + out->geterror());
}
}  // namespace

void write_exr(const std::filesystem::path& file, const std::vector<float>& rgb, int width, int height) {
  OIIO::ImageSpec spec(width, height, 3, OIIO::TypeDesc::FLOAT);
  spec.attribute("compression", "zip");
  // OIIO stamps the write time unless told otherwise; the time lives in the JSON metadata instead, so
  // that equal renders are byte-identical files.
  spec.attribute("DateTime", "");
  write_image(file, rgb.data(), OIIO::TypeDesc::FLOAT, width, height, spec);
}

void write_png(const std::filesystem::path& file, const std::vector<float>& rgb, int width, int height) {
  std::vector<unsigned char> px(rgb.size());
  for (std::size_t i = 0; i < rgb.size(); ++i) {
    const float x = std::clamp(std::isfinite(rgb[i]) ? rgb[i] : 0.0f, 0.0f, 1.0f);
    const float s = x <= 0.0031308f ? 12.92f * x : 1.055f * std::pow(x, 1.0f / 2.4f) - 0.055f;  // sRGB OETF
    px[i] = static_cast<unsigned char>(std::lround(255.0f * s));
  }
  OIIO::ImageSpec spec(width, height, 3, OIIO::TypeDesc::UINT8);
  write_image(file, px.data(), OIIO::TypeDesc::UINT8, width, height, spec);
}

std::vector<float> read_image(const std::filesystem::path& file, int& width, int& height) {
  auto in = OIIO::ImageInput::open(file.string());
  if (!in) throw std::runtime_error(file.string() + ": cannot open image: " + OIIO::geterror());
  const OIIO::ImageSpec& spec = in->spec();
  width = spec.width;
  height = spec.height;
  const int nc = spec.nchannels;
  std::vector<float> all(static_cast<std::size_t>(width) * height * nc);
  if (!in->read_image(0, 0, 0, nc, OIIO::TypeDesc::FLOAT, all.data()))
    throw std::runtime_error(file.string() + ": " + in->geterror());
  std::vector<float> rgb(static_cast<std::size_t>(width) * height * 3, 0.0f);
  for (std::size_t p = 0; p < static_cast<std::size_t>(width) * height; ++p)
    for (int c = 0; c < std::min(nc, 3); ++c) rgb[3 * p + c] = all[p * nc + c];
  return rgb;
}

}  // namespace pathlab
