// Every scene of configs/scenes loads and renders at 16 spp with every algorithm without a NaN or Inf.
#include <gtest/gtest.h>

#include <filesystem>

#include "scene_loader.h"
#include "test_util.h"

namespace pathlab {

namespace fs = std::filesystem;

namespace {
std::vector<std::string> scene_names() {
  std::vector<std::string> out;
  for (const auto& e : fs::directory_iterator(test::kSourceDir + "/configs/scenes"))
    if (e.path().extension() == ".json") out.push_back(e.path().stem().string());
  std::sort(out.begin(), out.end());
  return out;
}
}  // namespace

class SceneAlgorithmTest : public ::testing::TestWithParam<std::tuple<std::string, std::string>> {};

TEST_P(SceneAlgorithmTest, RendersWithoutInvalidSamples) {
  const auto& [scene_name, algorithm] = GetParam();
  SceneDesc d = load_scene_desc(test::kSourceDir + "/configs/scenes/" + scene_name + ".json");
  EXPECT_FALSE(d.purpose.empty());
  const double aspect = static_cast<double>(d.width) / d.height;
  d.height = 12;
  d.width = static_cast<int>(std::lround(12 * aspect));
  const Scene scene(std::move(d));
  const json params = test::test_params(algorithm, 20);
  const auto r = test::render_scene(scene, algorithm, params, 16, 5);
  EXPECT_EQ(r.stats.nan_samples, 0u);
  EXPECT_EQ(r.stats.inf_samples, 0u);
  EXPECT_EQ(r.stats.negative_samples, 0u);
  EXPECT_EQ(r.stats.samples, static_cast<std::uint64_t>(scene.desc().width) * scene.desc().height * 16);
  // Light-sampling algorithms see every scene's light at once; BRDF sampling may miss the small light at 16 spp.
  if (Algorithms::info(algorithm).traits.samples_lights) {
    EXPECT_GT(r.film.mean_luminance(), 0.0);
  }
  for (std::size_t p = 0; p < r.film.pixel_count(); ++p) ASSERT_TRUE(r.film.mean(p).allFinite());
}

INSTANTIATE_TEST_SUITE_P(AllScenesAllAlgorithms, SceneAlgorithmTest,
                         ::testing::Combine(::testing::ValuesIn(scene_names()),
                                            ::testing::ValuesIn(test::algorithms())),
                         [](const auto& info) {
                           return test::gtest_name(std::get<0>(info.param) + "_" + std::get<1>(info.param));
                         });

TEST(Scenes, FurnaceConfigCarriesItsAnalyticAnswer) {
  const SceneDesc d = load_scene_desc(test::kSourceDir + "/configs/scenes/furnace.json");
  ASSERT_TRUE(d.analytic_radiance);
  EXPECT_FLOAT_EQ((*d.analytic_radiance)[0], 5.0f);
}

TEST(Scenes, CommandListsEveryScene) {
  std::string out;
  ASSERT_EQ(test::run_command("cd " + test::kSourceDir + " && " + test::kBinary + " scenes", &out), 0) << out;
  for (const auto& n : scene_names()) EXPECT_NE(out.find(n + "  "), std::string::npos) << n;
  EXPECT_EQ(std::count(out.begin(), out.end(), '\n'), static_cast<long>(scene_names().size()));
}

// cornell-door's comment states that at most 5% of the camera's first hits are on the light: traced here
// through the centres of 256 x 256 pixels. The light is closed in a lantern, so it is seen only through the
// lantern's opening.
TEST(Scenes, CornellDoorShowsTheCameraLittleOfItsLight) {
  SceneDesc d = load_scene_desc(test::kSourceDir + "/configs/scenes/cornell-door.json");
  d.width = d.height = 256;
  const Scene scene(std::move(d));
  int on_light = 0, hits = 0, inside = 0;
  for (int y = 0; y < 256; ++y)
    for (int x = 0; x < 256; ++x) {
      const Ray ray = scene.camera().generate_ray(x + 0.5f, y + 0.5f, 256, 256);
      const auto h = scene.intersect(ray);
      if (!h) continue;
      ++hits;
      if (scene.is_emitter(*h)) ++on_light;
      // Above the lantern's bottom and within its walls: the lit inside, which the black skirt hides.
      const Vec3& p = h->p;
      if (p.y() > 508.4f && p.x() > 198.1f && p.x() < 357.9f && p.z() > 212.1f && p.z() < 346.9f) ++inside;
    }
  EXPECT_EQ(inside, 0);
  EXPECT_GT(hits, 256 * 256 * 9 / 10);  // the box is open toward the camera: its edge pixels see nothing
  const double share = static_cast<double>(on_light) / hits;
  std::cout << "cornell-door: " << on_light << " of " << hits << " first hits on the light (" << 100.0 * share
            << "%)\n";
  EXPECT_LE(share, 0.05);
}

}  // namespace pathlab
