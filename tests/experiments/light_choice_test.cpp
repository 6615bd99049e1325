// The light-choice study (experiments/light_choice.h):
//   - pbrt-v4's tree, rebuilt: by each rule its probabilities sum to 1 over the lights from random points (one
//     leaf: 1);
//   - the study's figures where they are known exactly: with one light every selection is the ideal one
//     (R - 1 = 0); with a second light of the same power mirrored below the floor (so E = 0 for it from every
//     first hit), uniform and power choose it half the time (R - 1 = 1), pbrt-v4's importance, which takes
//     |cos theta_i| for surfaces that transmit, gives the mirror image the same importance (R - 1 = 1), and bvh's
//     horizon test gives it none (R - 1 = 0), as pathlab's importance and Cycles' rule do on pbrt-v4's tree;
//   - a scene with a sphere light is refused.
#include "light_choice.h"

#include <gtest/gtest.h>

#include <cmath>

#include "config.h"
#include "rng.h"

namespace pathlab::experiments {

namespace {
// A quad from corner c along e1 then e2 (emitting toward e2 x e1 when `emission` > 0).
ShapeDesc quad(const Vec3& c, const Vec3& e1, const Vec3& e2, float emission) {
  ShapeDesc s;
  s.positions = {c, c + e2, c + e1 + e2, c + e1};
  s.indices = {0, 1, 2, 0, 2, 3};
  s.quad = true;
  s.emission = Color::Constant(emission);
  return s;
}

// A floor at y = 0 seen from above, a 0.2 x 0.2 light facing down at height 1 and, with `mirrored`, its
// mirror image at -1 facing up (toward the floor's underside).
Scene floor_scene(bool mirrored) {
  SceneDesc d;
  d.camera = Camera(Vec3(0.0f, 0.5f, 0.0f), Vec3(0.0f, 0.0f, 0.0f), Vec3(0.0f, 0.0f, 1.0f), 60.0f);
  d.width = d.height = 16;
  d.materials = {Material::diffuse(Color::Constant(0.5f))};
  d.shapes = {quad(Vec3(-5, 0, -5), Vec3(10, 0, 0), Vec3(0, 0, 10), 0.0f),             // floor, facing up
              quad(Vec3(-0.1f, 1, -0.1f), Vec3(0, 0, 0.2f), Vec3(0.2f, 0, 0), 1.0f)};  // facing down
  if (mirrored) d.shapes.push_back(quad(Vec3(-0.1f, -1, -0.1f), Vec3(0.2f, 0, 0), Vec3(0, 0, 0.2f), 1.0f));
  return Scene(d);
}
}  // namespace

TEST(ReferenceLightTree, ProbabilitiesSumToOneOverTheLights) {
  SceneDesc d;
  d.materials = {Material::diffuse(Color::Constant(0.5f))};
  Rng rng(5, 0, 0);
  for (int k = 0; k < 64; ++k) {
    const Vec3 c(8.0f * rng.next_1d(), 2.0f + rng.next_1d(), 8.0f * rng.next_1d());
    d.shapes.push_back(quad(c, Vec3(0, 0, 0.1f), Vec3(0.1f, 0, 0), 1.0f + 9.0f * rng.next_1d()));
  }
  const Scene scene(d);
  const ReferenceLightTree tree(scene.light_set());
  EXPECT_EQ(tree.nodes(), 2u * 64 - 1);
  for (int i = 0; i < 200; ++i) {
    const Vec3d x(8.0 * rng.next_1d(), 1.9 * rng.next_1d(), 8.0 * rng.next_1d());
    const Vec3d n = i % 2 ? Vec3d(0, 1, 0) : Vec3d::Zero();
    for (const auto rule :
         {ReferenceLightTree::Rule::Pbrt, ReferenceLightTree::Rule::Pathlab, ReferenceLightTree::Rule::Cycles}) {
      double sum = 0.0;
      for (std::uint32_t l = 0; l < 64; ++l) sum += tree.pmf(x, n, l, rule);
      EXPECT_NEAR(sum, 1.0, 1e-12) << i << " rule " << static_cast<int>(rule);
    }
  }
  EXPECT_EQ(tree.pmf(Vec3d::Zero(), Vec3d::Zero(), 64), 0.0);  // no such light
  const ReferenceLightTree one(floor_scene(false).light_set());
  EXPECT_EQ(one.pmf(Vec3d(0, 0, 0), Vec3d(0, 1, 0), 0), 1.0);
}

TEST(LightChoice, ExactFiguresWhereTheyAreKnown) {
  const ChoiceStudy alone = study_light_choice(floor_scene(false), 16, 16, 4);
  EXPECT_EQ(alone.points, 256);
  EXPECT_EQ(alone.points_without, 0);
  for (const ChoiceRow& row : alone.rows) {
    EXPECT_NEAR(row.mean_relative_variance, 0.0, 1e-12) << row.selection;
    EXPECT_EQ(row.misses, 0u) << row.selection;
  }
  const ChoiceStudy mirrored = study_light_choice(floor_scene(true), 16, 16, 4);
  ASSERT_EQ(mirrored.rows.size(), 6u);
  EXPECT_EQ(mirrored.points, 256);
  EXPECT_NEAR(mirrored.rows[0].mean_relative_variance, 1.0, 1e-6) << "uniform";
  EXPECT_NEAR(mirrored.rows[1].mean_relative_variance, 1.0, 1e-6) << "power";
  EXPECT_NEAR(mirrored.rows[2].mean_relative_variance, 0.0, 1e-12) << "bvh: the horizon test";
  EXPECT_NEAR(mirrored.rows[3].mean_relative_variance, 1.0, 1e-9) << "pbrt-v4: |cos theta_i|";
  EXPECT_NEAR(mirrored.rows[4].mean_relative_variance, 0.0, 1e-12) << "pathlab's importance on pbrt-v4's tree";
  EXPECT_NEAR(mirrored.rows[5].mean_relative_variance, 0.0, 1e-12) << "Cycles' two bounds (its horizon test)";
  for (const ChoiceRow& row : mirrored.rows) EXPECT_EQ(row.misses, 0u) << row.selection;
}

TEST(LightChoice, RefusesLightsOtherThanTrianglesAndQuads) {
  SceneDesc d;
  d.materials = {Material::diffuse(Color::Constant(0.5f))};
  ShapeDesc sphere;
  sphere.kind = ShapeDesc::Kind::Sphere;
  sphere.radius = 1.0f;
  sphere.emission = Color::Ones();
  d.shapes = {sphere};
  EXPECT_THROW(study_light_choice(Scene(d), 4, 4, 2), ConfigError);
}

}  // namespace pathlab::experiments
