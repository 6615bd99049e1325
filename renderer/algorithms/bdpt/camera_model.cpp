#include "camera_model.h"

#include <cmath>

namespace pathlab::algorithms::bdpt {

CameraModel::CameraModel(const Scene& scene, bool pixel_centre)
    : raster(scene.camera().raster(scene.desc().width, scene.desc().height)),
      bounds(scene.pixel_bounds()),
      inv_film_area(1.0f /
                    (static_cast<float>(bounds.width()) * static_cast<float>(bounds.height()) * raster.pixel_area())),
      delta(pixel_centre) {}

std::optional<std::array<int, 2>> CameraModel::pixel_of(const Vec3& p) const {
  const auto r = raster.project(p);
  if (!r) return std::nullopt;
  const float fx = std::floor(r->x()), fy = std::floor(r->y());
  if (!(fx >= static_cast<float>(bounds.x0) && fx < static_cast<float>(bounds.x1) &&
        fy >= static_cast<float>(bounds.y0) && fy < static_cast<float>(bounds.y1)))
    return std::nullopt;
  return std::array<int, 2>{static_cast<int>(fx), static_cast<int>(fy)};
}

float CameraModel::pdf(const Vec3& d) const { return pixel_of(raster.o + d) ? pdf_inside(d) : 0.0f; }

float CameraModel::pdf_inside(const Vec3& d) const {
  const float c = d.dot(raster.f);
  return c > 0.0f ? inv_film_area / (c * c * c) : 0.0f;
}

}  // namespace pathlab::algorithms::bdpt
