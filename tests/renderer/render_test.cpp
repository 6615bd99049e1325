#include "render.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "scene_loader.h"
#include "test_util.h"

namespace pathlab {

namespace fs = std::filesystem;

TEST(Render, OneAndTwoThreadsWriteByteIdenticalExrs) {
  const fs::path dir = fs::temp_directory_path() / "pathlab_threads_test";
  fs::create_directories(dir);
  const std::string common = test::kBinary + " render --scene " + test::kSourceDir +
                             "/configs/scenes/cornell-box.json --algorithm v1.1 --spp 8 --width 32 --seed 3";
  ASSERT_EQ(test::run_command(common + " --threads 1 --out " + (dir / "t1.exr").string()), 0);
  ASSERT_EQ(test::run_command(common + " --threads 2 --out " + (dir / "t2.exr").string()), 0);
  const std::string a = test::read_file_bytes(dir / "t1.exr"), b = test::read_file_bytes(dir / "t2.exr");
  ASSERT_GT(a.size(), 1000u);
  EXPECT_TRUE(a == b) << "EXRs differ";
  EXPECT_TRUE(fs::exists(dir / "t1.png"));
  const json meta = load_json_file(dir / "t1.json");
  EXPECT_EQ(meta["stats"]["samples"], 32 * 32 * 8);
  EXPECT_EQ(meta["stats"]["rays"]["camera"], 32 * 32 * 8);
  EXPECT_EQ(meta["params"]["heuristic"], "balance");
  fs::remove_all(dir);
}

// --crop renders the window an experiment's crop does: the film of the scene with that crop, its pixels only.
TEST(Render, CropRendersTheWindowOfTheScenesCrop) {
  const fs::path dir = test::scratch_dir("render_crop");
  fs::create_directories(dir);
  const std::string scene_file = test::kSourceDir + "/configs/scenes/veach-mis.json";
  ASSERT_EQ(test::run_command(test::kBinary + " render --scene " + scene_file +
                              " --algorithm v1.1 --spp 2 --width 96 --height 64 --crop 0.2,0.8,0.44,0.8 --out " +
                              (dir / "c.exr").string()),
            0);
  SceneDesc desc = load_scene_desc(scene_file);
  desc.width = 96;
  desc.height = 64;
  desc.crop = {0.2f, 0.8f, 0.44f, 0.8f};
  const Film film = make_film(Scene(std::move(desc)));
  const json meta = load_json_file(dir / "c.json");
  EXPECT_EQ(meta["width"], film.width());
  EXPECT_EQ(meta["height"], film.height());
  EXPECT_LT(film.width() * film.height(), 96 * 64 / 2);
  EXPECT_EQ(meta["stats"]["samples"], film.width() * film.height() * 2);
  fs::remove_all(dir);
}

TEST(Render, SeedsChangeTheImageAndProgressiveRenderingMatchesOneShot) {
  const Scene scene(test::furnace_desc(0.5f, 1.0f, 8));
  auto integ = Algorithms::make("v1.1", json::object(), "test");
  Film one(8, 8), parts(8, 8);
  RenderSettings st;
  st.spp = 16;
  st.seed = 5;
  render(scene, *integ, st, one);
  st.spp = 8;
  render(scene, *integ, st, parts);
  st.first_sample = 8;
  render(scene, *integ, st, parts);
  for (std::size_t p = 0; p < one.pixel_count(); ++p) EXPECT_EQ(one.mean(p)[0], parts.mean(p)[0]);
  Film other(8, 8);
  st.first_sample = 0;
  st.spp = 16;
  st.seed = 6;
  render(scene, *integ, st, other);
  EXPECT_NE(one.mean(0)[0], other.mean(0)[0]);
}

// A copied bin/ + lib/ pair loads its own image module (lib/ beside bin/) before the build tree's: a
// broken module there is reported by its path; the real one copied there writes the image.
TEST(Render, ACopiedBinaryLoadsTheImageModuleBesideIt) {
  const fs::path dir = test::scratch_dir("render_relocated");
  fs::create_directories(dir / "bin");
  fs::create_directories(dir / "lib");
  fs::copy_file(test::kBinary, dir / "bin/pathlab");
  fs::permissions(dir / "bin/pathlab", fs::perms::owner_all);
  const fs::path module = fs::path(test::kBinary).parent_path().parent_path() / "lib/libpathlab_imageio.so";
  ASSERT_TRUE(fs::exists(module)) << module;
  std::ofstream(dir / "lib/libpathlab_imageio.so") << "not a shared library\n";
  const std::string render =
      "env -u PATHLAB_IMAGE_MODULE " + (dir / "bin/pathlab").string() + " render --scene " + test::kSourceDir +
      "/configs/scenes/cornell-box.json --algorithm v1.1 --spp 1 --width 8 --out " + (dir / "out.exr").string();
  std::string out;
  EXPECT_NE(test::run_command(render, &out), 0) << out;
  EXPECT_NE(out.find((dir / "lib/libpathlab_imageio.so").string()), std::string::npos) << out;
  fs::copy_file(module, dir / "lib/libpathlab_imageio.so", fs::copy_options::overwrite_existing);
  EXPECT_EQ(test::run_command(render, &out), 0) << out;
  EXPECT_TRUE(fs::exists(dir / "out.exr"));
  EXPECT_TRUE(fs::exists(dir / "out.png"));
}

TEST(Render, InvalidSamplesAreExcludedAndCounted) {
  // An algorithm that returns NaN, Inf and negative values for chosen pixels.
  struct Broken final : Algorithm {
    Color radiance(const CameraSample& camera, const Scene&, Sampler&, PathCounters&, SampleSink&) const override {
      const Ray& ray = camera.ray;
      if (ray.d.x() > 0.3f) return Color::Constant(std::numeric_limits<float>::quiet_NaN());
      if (ray.d.x() < -0.3f) return Color::Constant(-1.0f);
      return Color::Ones();
    }
    json describe() const override { return {}; }
  } broken;
  const Scene scene(test::furnace_desc(0.5f, 1.0f, 8));
  Film film(8, 8);
  RenderSettings st;
  st.spp = 4;
  const RenderStats stats = render(scene, broken, st, film);
  EXPECT_GT(stats.nan_samples, 0u);
  EXPECT_GT(stats.negative_samples, 0u);
  EXPECT_EQ(stats.samples, 256u);
  for (std::size_t p = 0; p < film.pixel_count(); ++p) {
    if (film.count(p)) {
      EXPECT_EQ(film.mean(p)[0], 1.0);
    }
  }
}

}  // namespace pathlab
