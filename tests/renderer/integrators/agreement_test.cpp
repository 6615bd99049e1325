// Every registered version agrees on the Cornell box: a per-pixel z-test of each version against a v1.1
// reference (the method of Mitsuba's render regression tests), Sidak-corrected alpha = 0.01 over the
// pixels and channels; at least 99% of pixels must pass.
#include <gtest/gtest.h>

#include "scene_loader.h"
#include "test_util.h"

namespace pathlab {

namespace {
constexpr int kRes = 16;

const Scene& cornell() {
  static const Scene scene = [] {
    SceneDesc d = load_scene_desc(test::kSourceDir + "/configs/scenes/cornell-box.json");
    d.width = d.height = kRes;
    return Scene(std::move(d));
  }();
  return scene;
}

const test::RenderResult& reference() {
  static const test::RenderResult r = test::render_scene(cornell(), "v1.1", json::object(), 16384, 1000);
  return r;
}
}  // namespace

class AgreementTest : public ::testing::TestWithParam<std::string> {};

TEST_P(AgreementTest, PerPixelZTestAgainstV11) {
  const std::string& name = GetParam();
  // A biased version gets a depth cap: with albedos <= 0.725 and an open box, the tail beyond 40 bounces
  // is below 0.725^40 = 2.6e-6 of the image, far below the per-pixel noise at these sample counts.
  const json params = test::test_params(name, 40);
  // Without light sampling, pixels lit only indirectly (the blocks' front faces) are heavy-tailed: at
  // 2048 spp v0.5 finds the light in 1 sample of 2048 there, and a z-test on so few non-zero samples is
  // not normal. Versions that do not sample lights get 8 times the samples.
  const bool nee = Registry::info(name).traits.samples_lights;
  const auto r = test::render_scene(cornell(), name, params, nee ? 2048 : 16384, 7);
  const auto z = test::pixel_z_test(r.film, reference().film, test::sidak(0.01, 3.0 * kRes * kRes));
  EXPECT_EQ(r.stats.invalid_samples(), 0u);
  EXPECT_LE(z.failed, static_cast<int>(0.01 * kRes * kRes)) << name << ": " << z.failed << " pixels failed" << z.report;
}

INSTANTIATE_TEST_SUITE_P(Versions, AgreementTest, ::testing::ValuesIn(test::versions()),
                         [](const auto& info) { return test::gtest_name(info.param); });

}  // namespace pathlab
