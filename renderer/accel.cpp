#include "accel.h"

#include <embree3/rtcore.h>
#include <oneapi/tbb/global_control.h>

#include <stdexcept>

namespace pathlab {

// Embree reports errors through a C callback. Exceptions must not unwind through Embree's C ABI, so the
// callback records the first error and every wrapper call raises it as std::runtime_error on return.
struct Accel::Impl {
  RTCDevice device = nullptr;
  RTCScene scene = nullptr;
  std::string error;

  void raise_if_error() {
    if (!error.empty()) {
      std::string e = std::move(error);
      error.clear();
      throw std::runtime_error("embree: " + e);
    }
  }
};

Accel::Accel() : m_impl(std::make_unique<Impl>()) {
  // oneTBB gives a worker thread the stack size in force when the thread starts, and the first BVH build
  // starts the workers, before any render: the render loop's recursive estimators (as deep as Russian
  // roulette lets them) need their 64 MiB set here, for the whole process.
  static const tbb::global_control worker_stacks(tbb::global_control::thread_stack_size, 64u << 20);
  // No "threads=N" here: Embree's TBB build turns it into a process-wide tbb::global_control that would
  // also cap the render loop's parallelism.
  m_impl->device = rtcNewDevice("set_affinity=0");
  if (!m_impl->device)
    throw std::runtime_error("embree: cannot create device (error " + std::to_string(rtcGetDeviceError(nullptr)) + ")");
  auto error_callback = [](void* user, RTCError code, const char* message) {
    auto* impl = static_cast<Impl*>(user);
    if (impl->error.empty())
      impl->error = "error " + std::to_string(static_cast<int>(code)) + ": " + (message ? message : "");
  };
  rtcSetDeviceErrorFunction(m_impl->device, error_callback, m_impl.get());
  m_impl->scene = rtcNewScene(m_impl->device);
  rtcSetSceneBuildQuality(m_impl->scene, RTC_BUILD_QUALITY_HIGH);
  rtcSetSceneFlags(m_impl->scene, RTC_SCENE_FLAG_ROBUST);
  m_impl->raise_if_error();
}

std::string Accel::isa() {
  RTCDevice device = rtcNewDevice("set_affinity=0");
  if (!device) return "unknown";
  const bool w16 = rtcGetDeviceProperty(device, RTC_DEVICE_PROPERTY_NATIVE_RAY16_SUPPORTED) != 0;
  const bool w8 = rtcGetDeviceProperty(device, RTC_DEVICE_PROPERTY_NATIVE_RAY8_SUPPORTED) != 0;
  rtcReleaseDevice(device);
  if (w16) return "AVX512";
  if (w8) return __builtin_cpu_supports("avx2") ? "AVX2" : "AVX";
  return "SSE";
}

Accel::~Accel() {
  if (m_impl->scene) rtcReleaseScene(m_impl->scene);
  if (m_impl->device) rtcReleaseDevice(m_impl->device);
}

std::uint32_t Accel::add_triangles(std::span<const Vec3> positions, std::span<const std::uint32_t> indices) {
  RTCGeometry geom = rtcNewGeometry(m_impl->device, RTC_GEOMETRY_TYPE_TRIANGLE);
  m_impl->raise_if_error();
  // Embree reads 16 bytes at the last vertex; the buffer it allocates is padded for that.
  auto* v = static_cast<float*>(
      rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), positions.size()));
  auto* i = static_cast<unsigned*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                           3 * sizeof(unsigned), indices.size() / 3));
  if (!v || !i) {
    rtcReleaseGeometry(geom);
    m_impl->raise_if_error();
    throw std::runtime_error("embree: buffer allocation failed");
  }
  for (std::size_t k = 0; k < positions.size(); ++k)
    for (int c = 0; c < 3; ++c) v[3 * k + c] = positions[k][c];
  for (std::size_t k = 0; k < indices.size(); ++k) i[k] = indices[k];
  rtcCommitGeometry(geom);
  const unsigned id = rtcAttachGeometry(m_impl->scene, geom);
  rtcReleaseGeometry(geom);
  m_impl->raise_if_error();
  return id;
}

std::uint32_t Accel::add_sphere(const Vec3& center, float radius) {
  RTCGeometry geom = rtcNewGeometry(m_impl->device, RTC_GEOMETRY_TYPE_SPHERE_POINT);
  m_impl->raise_if_error();
  auto* v = static_cast<float*>(
      rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT4, 4 * sizeof(float), 1));
  if (!v) {
    rtcReleaseGeometry(geom);
    m_impl->raise_if_error();
    throw std::runtime_error("embree: buffer allocation failed");
  }
  v[0] = center.x();
  v[1] = center.y();
  v[2] = center.z();
  v[3] = radius;
  rtcCommitGeometry(geom);
  const unsigned id = rtcAttachGeometry(m_impl->scene, geom);
  rtcReleaseGeometry(geom);
  m_impl->raise_if_error();
  return id;
}

void Accel::commit() {
  rtcCommitScene(m_impl->scene);
  m_impl->raise_if_error();
}

std::optional<RayHit> Accel::intersect(const Ray& ray, bool coherent) const {
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  ctx.flags = coherent ? RTC_INTERSECT_CONTEXT_FLAG_COHERENT : RTC_INTERSECT_CONTEXT_FLAG_INCOHERENT;
  RTCRayHit rh;
  rh.ray.org_x = ray.o.x();
  rh.ray.org_y = ray.o.y();
  rh.ray.org_z = ray.o.z();
  rh.ray.dir_x = ray.d.x();
  rh.ray.dir_y = ray.d.y();
  rh.ray.dir_z = ray.d.z();
  rh.ray.tnear = 0.0f;
  rh.ray.tfar = ray.tmax;
  rh.ray.time = 0.0f;
  rh.ray.mask = 0xffffffffu;
  rh.ray.id = 0;
  rh.ray.flags = 0;
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  rtcIntersect1(m_impl->scene, &ctx, &rh);
  if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return std::nullopt;
  return RayHit{rh.ray.tfar, Vec3(rh.hit.Ng_x, rh.hit.Ng_y, rh.hit.Ng_z), Vec2(rh.hit.u, rh.hit.v), rh.hit.geomID,
                rh.hit.primID};
}

void Accel::intersect_packet(const Ray* rays, int n, std::optional<RayHit>* hits) const {
  static_assert(kPacketSize == 8, "intersect_packet is written for rtcIntersect8");
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
  alignas(32) int valid[8];
  alignas(32) RTCRayHit8 rh;
  for (int i = 0; i < 8; ++i) {
    // Inactive lanes repeat lane 0 (Embree ignores them; their values only need to be finite).
    const Ray& r = rays[i < n ? i : 0];
    valid[i] = i < n ? -1 : 0;
    rh.ray.org_x[i] = r.o.x();
    rh.ray.org_y[i] = r.o.y();
    rh.ray.org_z[i] = r.o.z();
    rh.ray.dir_x[i] = r.d.x();
    rh.ray.dir_y[i] = r.d.y();
    rh.ray.dir_z[i] = r.d.z();
    rh.ray.tnear[i] = 0.0f;
    rh.ray.tfar[i] = r.tmax;
    rh.ray.time[i] = 0.0f;
    rh.ray.mask[i] = 0xffffffffu;
    rh.ray.id[i] = static_cast<unsigned>(i);
    rh.ray.flags[i] = 0;
    rh.hit.geomID[i] = RTC_INVALID_GEOMETRY_ID;
    rh.hit.instID[0][i] = RTC_INVALID_GEOMETRY_ID;
  }
  rtcIntersect8(valid, m_impl->scene, &ctx, &rh);
  for (int i = 0; i < n; ++i) {
    if (rh.hit.geomID[i] == RTC_INVALID_GEOMETRY_ID) {
      hits[i] = std::nullopt;
    } else {
      hits[i] = RayHit{rh.ray.tfar[i], Vec3(rh.hit.Ng_x[i], rh.hit.Ng_y[i], rh.hit.Ng_z[i]),
                       Vec2(rh.hit.u[i], rh.hit.v[i]), rh.hit.geomID[i], rh.hit.primID[i]};
    }
  }
}

bool Accel::occluded(const Vec3& o, const Vec3& d, float tmax) const {
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  RTCRay r;
  r.org_x = o.x();
  r.org_y = o.y();
  r.org_z = o.z();
  r.dir_x = d.x();
  r.dir_y = d.y();
  r.dir_z = d.z();
  r.tnear = 0.0f;
  r.tfar = tmax;
  r.time = 0.0f;
  r.mask = 0xffffffffu;
  r.id = 0;
  r.flags = 0;
  rtcOccluded1(m_impl->scene, &ctx, &r);
  return r.tfar < 0.0f;  // Embree sets tfar to -inf on a hit
}

}  // namespace pathlab
