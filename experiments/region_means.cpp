#include "region_means.h"

#include <cmath>
#include <map>

namespace pathlab::experiments {

namespace {

std::string region_name(const ShapeDesc& s, std::size_t index) {
  if (s.name.empty()) return "shape" + std::to_string(index);
  std::string out = s.name.substr(0, 64);
  for (char& c : out)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '-' || c == '_' || c == '+')) c = '-';
  return out;
}

}  // namespace

ShapeRegions shape_regions(const Scene& scene) {
  const SceneDesc& d = scene.desc();
  const PixelBounds b = scene.pixel_bounds();
  const Camera::Raster raster = scene.camera().raster(d.width, d.height);
  ShapeRegions out;
  out.width = b.width();
  out.height = b.height();
  std::map<std::string, std::uint32_t> index;
  auto region_of = [&](const std::string& name) {
    const auto [it, fresh] = index.emplace(name, static_cast<std::uint32_t>(out.names.size()));
    if (fresh) out.names.push_back(name);
    return it->second;
  };
  std::vector<std::uint32_t> of_shape;
  for (std::size_t i = 0; i < d.shapes.size(); ++i) of_shape.push_back(region_of(region_name(d.shapes[i], i)));
  out.of_pixel.reserve(static_cast<std::size_t>(out.width) * out.height);
  for (int y = b.y0; y < b.y1; ++y)
    for (int x = b.x0; x < b.x1; ++x) {
      const auto hit = scene.intersect(raster.ray(static_cast<float>(x) + 0.5f, static_cast<float>(y) + 0.5f), true);
      out.of_pixel.push_back(hit ? of_shape[hit->shape] : region_of("background"));
    }
  return out;
}

PixelBounds window_pixels(const std::array<float, 4>& window, int w, int h) {
  return {static_cast<int>(std::lround(window[0] * w)), static_cast<int>(std::lround(window[2] * h)),
          static_cast<int>(std::lround(window[1] * w)), static_cast<int>(std::lround(window[3] * h))};
}

std::vector<RegionMean> region_means(const std::vector<float>& image, const std::vector<float>& reference,
                                     const ShapeRegions& regions, const std::string& window_name,
                                     const std::optional<std::array<float, 4>>& window) {
  // The pixels of each region, in raster order: the whole film, each shape region, the window.
  std::vector<std::pair<std::string, std::vector<std::size_t>>> sets{{"image", {}}};
  std::vector<std::vector<std::size_t>> of_region(regions.names.size());
  for (std::size_t p = 0; p < regions.of_pixel.size(); ++p) {
    sets[0].second.push_back(p);
    of_region[regions.of_pixel[p]].push_back(p);
  }
  std::map<std::string, std::size_t> by_name;
  for (std::size_t i = 0; i < regions.names.size(); ++i) by_name[regions.names[i]] = i;
  for (const auto& [name, i] : by_name) sets.emplace_back(name, std::move(of_region[i]));
  if (window) {
    const PixelBounds wb = window_pixels(*window, regions.width, regions.height);
    std::vector<std::size_t> px;
    for (int y = std::max(wb.y0, 0); y < std::min(wb.y1, regions.height); ++y)
      for (int x = std::max(wb.x0, 0); x < std::min(wb.x1, regions.width); ++x)
        px.push_back(static_cast<std::size_t>(y) * regions.width + x);
    sets.emplace_back(window_name, std::move(px));
  }
  auto value = [](const std::vector<float>& img, std::size_t p) {
    return (static_cast<double>(img[3 * p]) + img[3 * p + 1] + img[3 * p + 2]) / 3.0;
  };
  std::vector<RegionMean> out;
  for (const auto& [name, px] : sets) {
    if (px.size() < kRegionGroups) continue;
    RegionMean r;
    r.region = name;
    r.pixels = px.size();
    std::array<std::size_t, kRegionGroups> count{};
    for (std::size_t k = 0; k < px.size(); ++k) {
      const double v = value(image, px[k]);
      r.mean += v;
      r.reference_mean += value(reference, px[k]);
      r.groups[k % kRegionGroups] += v;
      ++count[k % kRegionGroups];
    }
    r.mean /= static_cast<double>(px.size());
    r.reference_mean /= static_cast<double>(px.size());
    for (std::size_t g = 0; g < kRegionGroups; ++g) r.groups[g] /= static_cast<double>(count[g]);
    out.push_back(r);
  }
  return out;
}

}  // namespace pathlab::experiments
