// A pinhole camera: look-at frame plus vertical field of view (or focal length and film size, which
// give fov = 2 atan(film_height / (2 focal_length)), as in the Cornell data).
#pragma once

#include <optional>

#include "math.h"

namespace pathlab {

class Camera {
 public:
  Camera() = default;
  Camera(const Vec3& position, const Vec3& target, const Vec3& up, float fov_y_degrees);

  // The film's pixel-to-ray map at one resolution, (0, 0) the top-left corner of the image: the ray
  // through film position (x, y) in pixels has direction d00 + x dx + y dy, normalised (the raster-to-
  // camera transform of pbrt, folded into three vectors once per resolution). Inline: the render loop
  // calls ray() for every camera ray.
  struct Raster {
    Vec3 o, d00, dx, dy;
    Vec3 f;  // unit forward: d00 . f = 1, dx and dy orthogonal to it (the film plane at distance 1)
    Ray ray(float x, float y) const {
      Vec3 d = d00;
      d += x * dx;
      d += y * dy;
      return Ray{o, unit(d), kInf};
    }
    // The inverse of ray(): the film position of the ray from o toward p (nullopt behind the camera).
    std::optional<Vec2> project(const Vec3& p) const {
      const Vec3 d = p - o;
      const float z = d.dot(f);
      if (!(z > 0.0f)) return std::nullopt;
      const Vec3 q = d / z - d00;
      return Vec2(q.dot(dx) / dx.squaredNorm(), q.dot(dy) / dy.squaredNorm());
    }
    float pixel_area() const { return dx.norm() * dy.norm(); }  // on the film plane at distance 1
  };
  Raster raster(int width, int height) const {
    // d = forward + sx right + sy up with sx = (2x/w - 1) tan(fov/2) aspect and sy = (1 - 2y/h) tan(fov/2).
    const float aspect = static_cast<float>(width) / static_cast<float>(height);
    const float tx = m_tan_half * aspect;
    return {m_position, m_forward - tx * m_right + m_tan_half * m_up, (2.0f * tx / static_cast<float>(width)) * m_right,
            (-2.0f * m_tan_half / static_cast<float>(height)) * m_up, m_forward};
  }
  Ray generate_ray(float x, float y, int width, int height) const { return raster(width, height).ray(x, y); }
  const Vec3& position() const { return m_position; }
  float fov_y_degrees() const { return m_fov_y; }

 private:
  Vec3 m_position = Vec3::Zero();
  Vec3 m_forward = Vec3::UnitZ(), m_right = -Vec3::UnitX(), m_up = Vec3::UnitY();
  float m_fov_y = 40.0f;
  float m_tan_half = 0.0f;
};

}  // namespace pathlab
