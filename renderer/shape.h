// A shape as the scene describes it (ShapeDesc: a triangle mesh or a sphere, its material and emission): what
// the loader produces, the Scene builds its geometry from and the LightSet its luminaires from.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "math.h"

namespace pathlab {

struct ShapeDesc {
  enum class Kind { Triangles, Sphere };
  Kind kind = Kind::Triangles;
  std::string name;
  std::uint32_t material = 0;
  Color emission = Color::Zero();  // uniform, one-sided (the side the geometric normal points to)
  std::vector<Vec3> positions;     // triangles: counter-clockwise seen from the front
  std::vector<std::uint32_t> indices;
  // A "quad": positions p0 p1 p2 p3 in order, as the triangles p0 p1 p2 and p0 p2 p3. An emitting quad that
  // is a parallelogram is one luminaire, sampled as one shape.
  bool quad = false;
  Vec3 center = Vec3::Zero();  // sphere; its normal points outwards
  float radius = 0.0f;
};

// Vertex k (0, 1, 2) of triangle `prim` of a triangle shape.
inline Vec3 triangle_vertex(const ShapeDesc& s, std::uint32_t prim, int k) {
  return s.positions[s.indices[3 * prim + k]];
}

}  // namespace pathlab
