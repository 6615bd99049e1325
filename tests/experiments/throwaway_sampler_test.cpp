// A sampler registered outside the renderer's own files (in this test binary only) goes through the experiment
// driver, `pathlab agreement` (analysis.agreement) and the report (analysis.plot, analysis.report) although analysis/
// never names it: the scripts read its independence from the manifest's catalog. Its own executable, so that
// no other test sees a fourth sampler.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "driver.h"
#include "experiment_config.h"
#include "fileio.h"
#include "samplers/independent.h"
#include "test_util.h"

namespace pathlab {

namespace {

// The independent sampler's values under another seed: pixel-independent, like every registered sampler.
class ThrowawaySampler final : public Sampler {
 public:
  struct Params {
    static Params read(JsonReader&) { return {}; }
  };
  ThrowawaySampler(Params p, const SamplerSetup& s)
      : m_inner({}, SamplerSetup{s.seed ^ 0x5eedu, s.first_sample, s.spp}) {
    (void)p;
  }
  void start_pixel_sample(std::uint64_t pixel, std::uint32_t index) override {
    m_inner.start_pixel_sample(pixel, index);
  }
  float next_1d() override { return m_inner.next_1d(); }
  Vec2 next_2d() override { return m_inner.next_2d(); }
  std::unique_ptr<Sampler> clone() const override { return std::make_unique<ThrowawaySampler>(*this); }

 private:
  IndependentSampler m_inner;
};

PATHLAB_REGISTER_SAMPLER(ThrowawaySampler, "throwaway", kIndependentPixels, "a test's sampler, unknown to analysis/");

namespace fs = std::filesystem;

}  // namespace

TEST(ThrowawaySampler, AgreementAndTheReportAcceptASamplerTheScriptsDoNotName) {
  const fs::path dir = test::scratch_dir("throwaway_sampler");
  const json cfg = {{"name", "throwaway"},
                    {"scenes", {test::kSourceDir + "/configs/scenes/cornell-box.json"}},
                    {"algorithms", {"v1.1"}},
                    {"samplers", {"independent", "throwaway"}},
                    {"spp", {4, 16}},
                    {"trials", 2},
                    {"resolution", 16},
                    {"write_images", true},
                    {"reference", {{"algorithm", "v1.1"}, {"spp", 256}}},
                    {"agreement", json::object()}};
  std::ofstream(dir / "exp.json") << cfg.dump(2);
  experiments::DriverOptions o;
  o.out_dir = dir / "out";
  o.cache_dir = dir / "cache";
  const auto r = experiments::run_experiment(experiments::load_experiment(dir / "exp.json"), o);
  ASSERT_TRUE(r.complete);
  const json manifest = load_json_file(dir / "out/manifest.json");
  bool listed = false;
  for (const json& s : manifest["catalog"]["samplers"])
    if (s["name"] == "throwaway") listed = s["independent_pixels"] == true && s["independent"] == false;
  EXPECT_TRUE(listed) << manifest["catalog"]["samplers"].dump();

  std::string out;
  // The built CLI's catalog has no throwaway sampler: PATHLAB_EXE points at a binary that cannot be run, so
  // a module that fell back to it instead of reading the manifest would fail.
  const std::string python =
      "PATHLAB_EXE=/nonexistent PYTHONPATH=" + test::kSourceDir + " /usr/bin/python3 -m analysis.";
  const std::string folder = (dir / "out").string();
  ASSERT_EQ(test::run_command(python + "agreement " + folder + " 2>&1", &out), 0) << out;
  EXPECT_NE(out.find("v1.1+throwaway"), std::string::npos) << out;
  ASSERT_EQ(test::run_command(python + "plot " + folder + " 2>&1", &out), 0) << out;
  ASSERT_EQ(test::run_command(python + "report " + folder + " --spp 16 2>&1", &out), 0) << out;
  const std::string html = test::read_file_bytes((dir / "out/report.html").string());
  EXPECT_NE(html.find("v1.1+throwaway"), std::string::npos);
}

}  // namespace pathlab
