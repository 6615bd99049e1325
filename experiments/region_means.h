// Region means of an image, for the agreement experiment (`pathlab agreement`): the mean over pixels and
// channels of the whole film ("image"), of the pixels whose primary ray through the pixel centre hits each
// shape (named after the shape; "background" for a miss), and of the experiment's named window if the
// scene has one. Every unbiased algorithm has the same expected value for each of them, whatever its
// sampler, so comparing them across algorithms tests agreement region by region.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "scene.h"

namespace pathlab::experiments {

// Which region each film pixel belongs to.
struct ShapeRegions {
  std::vector<std::string> names;       // one per region, in first-seen order of the shapes list
  std::vector<std::uint32_t> of_pixel;  // region index per film pixel, row-major over the film
  int width = 0, height = 0;
};

// Traces the primary ray through each film pixel's centre. Shapes of the same name share a region; a
// shape without a name is "shape<index>", and characters other than letters, digits and . - _ + become -.
ShapeRegions shape_regions(const Scene& scene);

// A window of fractions of a w x h film ([x0, x1) x [y0, y1), as a crop) rounded to pixels; may be empty.
PixelBounds window_pixels(const std::array<float, 4>& window, int w, int h);

// A region's pixels are dealt, in raster order, to kRegionGroups groups in turn (pixel k of the region to
// group k mod kRegionGroups). Every algorithm has the same expectation for a group's mean, and for samplers
// whose pixels are independent of each other the groups of one run are independent estimates: the unit
// of pairing of `pathlab agreement`.
inline constexpr std::size_t kRegionGroups = 16;

struct RegionMean {
  std::string region;
  std::size_t pixels = 0;
  double mean = 0, reference_mean = 0;
  std::array<double, kRegionGroups> groups{};  // each group's mean
};

// "image" first, then the shapes' regions that hold at least kRegionGroups pixels (in name order), then `window`
// (window_pixels) under `window_name`. `image`
// and `reference` are the film's RGB means.
std::vector<RegionMean> region_means(const std::vector<float>& image, const std::vector<float>& reference,
                                     const ShapeRegions& regions, const std::string& window_name = "",
                                     const std::optional<std::array<float, 4>>& window = std::nullopt);

}  // namespace pathlab::experiments
