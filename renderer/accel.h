// The Embree wrapper: the only file of the project that includes embree3/rtcore.h.
// One device, one committed scene, RAII for both; Embree errors become exceptions.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>

#include "math.h"

namespace pathlab {

struct RayHit {
  float t;
  Vec3 ng;  // Embree's geometric normal, not normalised (the scene keeps its own unit normals)
  Vec2 uv;  // Embree's barycentrics (triangles) or unused (spheres)
  std::uint32_t geom_id;
  std::uint32_t prim_id;
};

class Accel {
 public:
  Accel();
  ~Accel();
  Accel(const Accel&) = delete;
  Accel& operator=(const Accel&) = delete;

  // The widest ISA the Embree library runs with on this CPU, from its native ray-packet support (Embree 3
  // names no ISA): "AVX512" with 16-wide packets, "AVX2" or "AVX" with 8-wide (by the CPU's avx2 flag),
  // "SSE" with 4-wide. Traversal code, and so the last bits of a hit, can differ between them.
  static std::string isa();

  // Returns the geometry id. Index triples refer to `positions`.
  std::uint32_t add_triangles(std::span<const Vec3> positions, std::span<const std::uint32_t> indices);
  std::uint32_t add_sphere(const Vec3& center, float radius);
  void commit();

  // Closest hit in (0, ray.tmax]; the caller offsets ray origins (see offset_origin in scene.h).
  std::optional<RayHit> intersect(const Ray& ray, bool coherent = false) const;
  // Closest hits of n <= kPacketSize coherent rays traced together (rtcIntersect8, the coherent flag):
  // camera rays through one pixel. Lane i gives the same hit as intersect(rays[i], true).
  static constexpr int kPacketSize = 8;
  void intersect_packet(const Ray* rays, int n, std::optional<RayHit>* hits) const;
  // True when anything lies on the segment (0, tmax).
  bool occluded(const Vec3& o, const Vec3& d, float tmax) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> m_impl;
};

}  // namespace pathlab
