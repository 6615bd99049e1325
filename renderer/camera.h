// A pinhole camera: look-at frame plus vertical field of view (or focal length and film size, which
// give fov = 2 atan(film_height / (2 focal_length)), as in the Cornell data).
#pragma once

#include "math.h"

namespace pathlab {

class Camera {
 public:
  Camera() = default;
  Camera(const Vec3& position, const Vec3& target, const Vec3& up, float fov_y_degrees);

  // A ray through film position (x, y) in pixels, (0, 0) the top-left corner of the image. Inline: the
  // render loop calls it for every camera ray.
  Ray generate_ray(float x, float y, int width, int height) const {
    const float aspect = static_cast<float>(width) / static_cast<float>(height);
    const float sx = (2.0f * x / static_cast<float>(width) - 1.0f) * m_tan_half * aspect;
    const float sy = (1.0f - 2.0f * y / static_cast<float>(height)) * m_tan_half;
    Vec3 d = m_forward;
    d += sx * m_right;
    d += sy * m_up;
    return Ray{m_position, unit(d), kInf};
  }
  const Vec3& position() const { return m_position; }
  float fov_y_degrees() const { return m_fov_y; }

 private:
  Vec3 m_position = Vec3::Zero();
  Vec3 m_forward = Vec3::UnitZ(), m_right = -Vec3::UnitX(), m_up = Vec3::UnitY();
  float m_fov_y = 40.0f;
  float m_tan_half = 0.0f;
};

}  // namespace pathlab
