#include "accel.h"

#include <gtest/gtest.h>

namespace pathlab {

TEST(Accel, TriangleHitDistanceAndNormal) {
  Accel a;
  const std::vector<Vec3> p = {Vec3(-1, -1, 5), Vec3(1, -1, 5), Vec3(0, 1, 5)};
  const std::vector<std::uint32_t> idx = {0, 1, 2};
  const auto id = a.add_triangles(p, idx);
  a.commit();
  const auto hit = a.intersect(Ray{Vec3(0, 0, 0), Vec3(0, 0, 1), kInf});
  ASSERT_TRUE(hit);
  EXPECT_EQ(hit->geom_id, id);
  EXPECT_FLOAT_EQ(hit->t, 5.0f);
  EXPECT_NEAR(std::abs(hit->ng.normalized().z()), 1.0f, 1e-6f);
  EXPECT_FALSE(a.intersect(Ray{Vec3(0, 0, 0), Vec3(0, 0, -1), kInf}));
  EXPECT_FALSE(a.intersect(Ray{Vec3(0, 0, 0), Vec3(0, 0, 1), 4.9f}));  // tmax respected
}

TEST(Accel, SphereHitDistancesFromOutsideAndInside) {
  Accel a;
  a.add_sphere(Vec3(0, 0, 10), 2.0f);
  a.commit();
  const auto outside = a.intersect(Ray{Vec3(0, 0, 0), Vec3(0, 0, 1), kInf});
  ASSERT_TRUE(outside);
  EXPECT_NEAR(outside->t, 8.0f, 1e-5f);
  const auto inside = a.intersect(Ray{Vec3(0, 0, 10), Vec3(1, 0, 0), kInf});
  ASSERT_TRUE(inside);
  EXPECT_NEAR(inside->t, 2.0f, 1e-5f);
  const auto grazing_miss = a.intersect(Ray{Vec3(2.01f, 0, 0), Vec3(0, 0, 1), kInf});
  EXPECT_FALSE(grazing_miss);
}

TEST(Accel, OccludedRespectsTheSegment) {
  Accel a;
  const std::vector<Vec3> p = {Vec3(-1, -1, 5), Vec3(1, -1, 5), Vec3(1, 1, 5), Vec3(-1, 1, 5)};
  const std::vector<std::uint32_t> idx = {0, 1, 2, 0, 2, 3};
  a.add_triangles(p, idx);
  a.commit();
  EXPECT_TRUE(a.occluded(Vec3::Zero(), Vec3::UnitZ(), 6.0f));
  EXPECT_FALSE(a.occluded(Vec3::Zero(), Vec3::UnitZ(), 4.99f));
  EXPECT_FALSE(a.occluded(Vec3::Zero(), -Vec3::UnitZ(), kInf));
}

TEST(Accel, EmbreeErrorsBecomeExceptions) {
  Accel a;
  const std::vector<Vec3> p = {Vec3(0, 0, 0)};
  const std::vector<std::uint32_t> idx;  // zero primitives: Embree rejects a zero-sized index buffer
  EXPECT_THROW(a.add_triangles(p, idx), std::runtime_error);
}

}  // namespace pathlab
