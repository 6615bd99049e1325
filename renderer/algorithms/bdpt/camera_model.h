// bdpt's model of the camera: the pinhole as a sensor, for light tracing (t = 1) and the MIS densities.
#pragma once

#include <array>
#include <optional>

#include "../../scene.h"

namespace pathlab::algorithms::bdpt {

// The pinhole as a sensor of the rendered (cropped) film: a camera ray's direction has density
// 1 / (A cos^3 theta) over the film (A: its area on the plane at distance 1, theta: the angle to the
// axis), and the importance is the same function, so that a splat divided by the samples per pixel is
// the light-tracing estimate of the pixel (sample_sink.h).
struct CameraModel {
  Camera::Raster raster;
  PixelBounds bounds;
  float inv_film_area;
  bool delta;  // the point filter
  CameraModel(const Scene& scene, bool pixel_centre);
  // The image pixel that the direction from the pinhole toward p falls into, if it is rendered.
  std::optional<std::array<int, 2>> pixel_of(const Vec3& p) const;
  // Density (and importance) of direction d (unit) from the pinhole; 0 outside the rendered film.
  float pdf(const Vec3& d) const;
  // The same for a direction already known to fall inside the rendered film (pixel_of found its pixel).
  float pdf_inside(const Vec3& d) const;
};

}  // namespace pathlab::algorithms::bdpt
