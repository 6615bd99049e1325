#include "camera.h"

#include <stdexcept>

namespace pathlab {

Camera::Camera(const Vec3& position, const Vec3& target, const Vec3& up, float fov_y_degrees)
    : m_position(position), m_fov_y(fov_y_degrees) {
  const Vec3 f = target - position;
  if (!(f.norm() > 0.0f)) throw std::invalid_argument("camera: target coincides with position");
  m_forward = f.normalized();
  // Right-handed: right = forward x up, so a camera looking down +z with up +y sees +x on its left.
  const Vec3 r = m_forward.cross(up);
  if (!(r.norm() > 1e-6f * up.norm())) throw std::invalid_argument("camera: up is parallel to the view direction");
  m_right = r.normalized();
  m_up = m_right.cross(m_forward);
  m_tan_half = std::tan(0.5f * fov_y_degrees * kPi / 180.0f);
}

}  // namespace pathlab
