#include "film.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>

#include "image_io/image_io.h"
#include "test_util.h"

namespace pathlab {

TEST(Film, MeanAndVarianceOfTheMean) {
  Film f(2, 1);
  for (float v : {1.0f, 2.0f, 3.0f, 4.0f}) f.add(0, Color::Constant(v));
  EXPECT_DOUBLE_EQ(f.mean(0)[0], 2.5);
  // Sample variance of {1,2,3,4} is 5/3; the variance of the mean divides by n = 4.
  EXPECT_NEAR(f.variance_of_mean(0)[0], 5.0 / 12.0, 1e-12);
  EXPECT_EQ(f.count(1), 0u);
  EXPECT_DOUBLE_EQ(f.mean(1)[0], 0.0);
}

TEST(Film, ExrRoundTripIsExact) {
  const int w = 5, h = 3;
  std::vector<float> rgb(3 * w * h);
  for (std::size_t i = 0; i < rgb.size(); ++i) rgb[i] = 0.001f * static_cast<float>(i * i) + 1e-7f;
  rgb[4] = 1e8f;
  const auto file = std::filesystem::temp_directory_path() / "pathlab_roundtrip.exr";
  write_exr(file, rgb, w, h);
  int rw = 0, rh = 0;
  const auto back = read_image(file, rw, rh);
  ASSERT_EQ(rw, w);
  ASSERT_EQ(rh, h);
  for (std::size_t i = 0; i < rgb.size(); ++i) EXPECT_EQ(back[i], rgb[i]) << i;
  std::filesystem::remove(file);
}

// OpenImageIO sits in a module loaded on the first image read or write: a command that touches no
// image runs without it, and one that needs it and cannot load it fails with one line, status 1.
TEST(ImageModule, IsLoadedOnlyWhenAnImageIsReadOrWritten) {
  const std::string missing = "PATHLAB_IMAGE_MODULE=/nonexistent/libpathlab_imageio.so ";
  std::string out;
  EXPECT_EQ(test::run_command(missing + test::kBinary + " algorithms", &out), 0) << out;
  EXPECT_EQ(test::run_command(missing + test::kBinary + " experiment " + test::kSourceDir +
                                  "/configs/experiments/demo.json --list-jobs",
                              &out),
            0)
      << out;
  const auto dir = test::scratch_dir("image_module");
  EXPECT_EQ(test::run_command(missing + test::kBinary + " render --scene " + test::kSourceDir +
                                  "/configs/scenes/furnace.json --algorithm v1.1 --spp 1 --width 4 --out " +
                                  (dir / "x.exr").string(),
                              &out),
            1);
  EXPECT_EQ(std::count(out.begin(), out.end(), '\n'), 1) << out;
  EXPECT_NE(out.find("cannot load the image module /nonexistent/libpathlab_imageio.so"), std::string::npos) << out;
  EXPECT_FALSE(std::filesystem::exists(dir / "x.exr"));
}

}  // namespace pathlab
