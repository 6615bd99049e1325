#include "camera.h"

#include <gtest/gtest.h>

#include "scene_loader.h"
#include "test_util.h"

namespace pathlab {

TEST(Camera, CentreRayLooksAlongTheViewDirection) {
  const Camera cam(Vec3(278, 273, -800), Vec3(278, 273, 0), Vec3::UnitY(), 39.3077f);
  const Ray r = cam.generate_ray(128, 128, 256, 256);
  EXPECT_NEAR(r.d.z(), 1.0f, 1e-6f);
  // The ray reaches z = 559.2 (the back wall) at x = 278, y = 273.
  const float t = (559.2f + 800.0f) / r.d.z();
  EXPECT_NEAR(r.o.x() + t * r.d.x(), 278.0f, 1e-3f);
  EXPECT_NEAR(r.o.y() + t * r.d.y(), 273.0f, 1e-3f);
}

TEST(Camera, EdgesSpanTheFieldOfView) {
  const float fov = 39.3077f;
  const Camera cam(Vec3::Zero(), Vec3::UnitZ(), Vec3::UnitY(), fov);
  const float tan_half = std::tan(0.5f * fov * kPi / 180.0f);
  // Top edge centre: y / z = tan(fov / 2); image rows grow downwards.
  Ray top = cam.generate_ray(50, 0, 100, 100);
  EXPECT_NEAR(top.d.y() / top.d.z(), tan_half, 1e-5f);
  // Left edge centre: +x is on the left of a camera looking down +z with up +y (right-handed).
  Ray left = cam.generate_ray(0, 50, 100, 100);
  EXPECT_NEAR(left.d.x() / left.d.z(), tan_half, 1e-5f);
  // A 2:1 image keeps the vertical field and widens the horizontal one.
  Ray wide = cam.generate_ray(0, 50, 200, 100);
  EXPECT_NEAR(wide.d.x() / wide.d.z(), 2.0f * tan_half, 1e-5f);
}

// The raster's folded form d00 + x dx + y dy against the field-of-view formula evaluated in double,
// d = forward + (2x/w - 1) tan(fov/2) aspect right + (1 - 2y/h) tan(fov/2) up, over a 3:2 film with an
// oblique camera: the same unit directions to rounding (measured 1.4e-7).
TEST(Camera, RasterMatchesTheFieldOfViewFormula) {
  const Vec3 pos(1.0f, 2.0f, -3.0f), target(0.3f, 1.1f, 4.0f), up(0.1f, 1.0f, 0.2f);
  const float fov = 52.0f;
  const Camera cam(pos, target, up, fov);
  const int w = 300, h = 200;
  const Camera::Raster raster = cam.raster(w, h);
  const Vec3d f = (target - pos).cast<double>().normalized();
  const Vec3d r = f.cross(up.cast<double>()).normalized(), u = r.cross(f);
  const double t = std::tan(0.5 * fov * 3.14159265358979323846 / 180.0), aspect = 1.5;
  double worst = 0.0;
  for (float y = 0.0f; y <= h; y += 12.5f)
    for (float x = 0.0f; x <= w; x += 12.5f) {
      const Ray ray = raster.ray(x, y);
      const Vec3d d = (f + (2.0 * x / w - 1.0) * t * aspect * r + (1.0 - 2.0 * y / h) * t * u).normalized();
      worst = std::max(worst, (ray.d.cast<double>() - d).norm());
      EXPECT_EQ(ray.o, pos);
    }
  EXPECT_LT(worst, 1e-6) << "worst direction error";
}

TEST(Camera, CornellCameraRaysHitTheExpectedSurfaces) {
  const Scene scene(load_scene_desc(test::kSourceDir + "/configs/scenes/cornell-box.json"));
  const int w = scene.desc().width, h = scene.desc().height;
  // The image centre sees the back wall (z = 559.2); a tenth of the way in from the left
  // edge, the red wall (x ~ 550; nearer the edge the ray leaves the open front of the box).
  const auto centre = scene.intersect(scene.camera().generate_ray(0.5f * w, 0.3f * h, w, h));
  ASSERT_TRUE(centre);
  EXPECT_NEAR(centre->p.z(), 559.2f, 1e-2f);
  const auto left = scene.intersect(scene.camera().generate_ray(0.1f * w, 0.5f * h, w, h));
  ASSERT_TRUE(left);
  EXPECT_GT(left->p.x(), 549.0f);
  EXPECT_EQ(scene.desc().shapes[left->shape].name, "left wall");
}

}  // namespace pathlab
