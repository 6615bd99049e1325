// The whole malformed corpus through the binary: for each file exactly one line naming the file, exit
// status 2, no crash, and the results already in the output folder left untouched.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "config.h"
#include "test_util.h"

namespace pathlab {

namespace fs = std::filesystem;

namespace {

void run_corpus(const std::string& kind, const std::function<std::string(const fs::path&, const fs::path&)>& command) {
  const fs::path dir = fs::path(test::kSourceDir) / "tests/data/bad";
  const json expected = load_json_file(dir / ("expected-" + kind + ".json"));
  const fs::path out = fs::temp_directory_path() / ("pathlab_bad_cli_" + kind);
  fs::remove_all(out);
  fs::create_directories(out);
  const std::string keep = "earlier results\n";
  for (const char* f : {"out.exr", "runs.csv", "summary.csv"}) std::ofstream(out / f) << keep;
  for (auto it = expected.begin(); it != expected.end(); ++it) {
    const fs::path file = dir / kind / it.key();
    std::string output;
    const int status = test::run_command(command(file, out), &output);
    EXPECT_EQ(status, 2) << it.key() << ": " << output;
    EXPECT_EQ(std::count(output.begin(), output.end(), '\n'), 1) << it.key() << ": " << output;
    EXPECT_NE(output.find(file.string()), std::string::npos) << it.key() << ": " << output;
    for (const char* f : {"out.exr", "runs.csv", "summary.csv"})
      EXPECT_EQ(test::read_file_bytes(out / f), keep) << it.key() << " touched " << f;
  }
  fs::remove_all(out);
}
}  // namespace

TEST(BadInputCli, EveryMalformedSceneGivesOneLineAndStatusTwo) {
  run_corpus("scenes", [](const fs::path& file, const fs::path& out) {
    return test::kBinary + " render --scene " + file.string() + " --algorithm v1.1 --spp 1 --out " +
           (out / "out.exr").string();
  });
}

TEST(BadInputCli, EveryMalformedExperimentGivesOneLineAndStatusTwo) {
  run_corpus("experiments", [](const fs::path& file, const fs::path& out) {
    return test::kBinary + " experiment " + file.string() + " --out " + out.string() + " --cache " +
           (out / "cache").string();
  });
}

TEST(BadInputCli, CommandLineMistakesGiveStatusTwo) {
  const std::string scene = test::kSourceDir + "/configs/scenes/cornell-box.json";
  for (const std::string& args :
       {std::string("render --scene ") + scene + " --algorithm v9 --spp 1 --out /tmp/pathlab_x.exr",
        std::string("render --scene ") + scene + " --algorithm v1.1 --spp -4 --out /tmp/pathlab_x.exr",
        std::string("render --scene ") + scene + " --algorithm v1.1 --spp 1 --out /tmp/pathlab_x.png",
        std::string("render --scene ") + scene + " --algorithm v1.1 --set q_max=2 --spp 1 --out /tmp/pathlab_x.exr",
        std::string("render --scene ") + scene + " --algorithm v1.1 --spp 1 --out /proc/pathlab/x.exr",
        std::string("render --scene ") + scene + " --algorithm v1.1 --spp lots --out /tmp/pathlab_x.exr",
        std::string("render --scene ") + scene + " --algorithm v1.1 --sampler halton --spp 1 --out /tmp/pathlab_x.exr",
        std::string("render --scene ") + scene +
            " --algorithm v1.1 --pixel-filter gauss --spp 1 --out /tmp/pathlab_x.exr",
        std::string("render --scene ") + scene +
            " --algorithm v1.1 --set light_sampling=cone --spp 1 --out /tmp/pathlab_x.exr",
        std::string("render --scene ") + scene +
            " --algorithm v0.75 --set light_sampling=area --spp 1 --out /tmp/pathlab_x.exr",
        std::string("render --scene ") + scene +
            " --algorithm v1.1 --set light_selection=nearest --spp 1 --out /tmp/pathlab_x.exr",
        std::string("render --scene ") + scene +
            " --algorithm v0.75 --set light_selection=bvh --spp 1 --out /tmp/pathlab_x.exr",
        std::string("render --scene ") + scene +
            " --algorithm v0 --set light_selection=power --spp 1 --out /tmp/pathlab_x.exr",
        std::string("render --scene ") + scene +
            " --algorithm v1.1 --sampler sobol --sampler-set scramble=xor --spp 1 --out /tmp/pathlab_x.exr",
        std::string("render --scene ") + scene +
            " --algorithm v1.1 --sampler sobol --variance --spp 1 --out /tmp/pathlab_x.exr",
        std::string("render --scene ") + scene +
            " --algorithm v1.1 --crop 0.8,0.2,0,1 --spp 1 --out /tmp/pathlab_x.exr",
        std::string("render --scene ") + scene + " --algorithm v1.1 --crop 0,1.5,0,1 --spp 1 --out /tmp/pathlab_x.exr",
        std::string("render --scene ") + scene + " --algorithm v1.1 --crop 0,1 --spp 1 --out /tmp/pathlab_x.exr",
        std::string("render --scene ") + scene +
            " --algorithm v1.1 --adaptive-mode fast --spp 16 --out /tmp/pathlab_x.exr",
        std::string("render --scene ") + scene +
            " --algorithm v1.1 --adaptive-mode cycles --adaptive-threshold 0 --spp 16 --out /tmp/pathlab_x.exr",
        std::string("render --scene ") + scene +
            " --algorithm v1.1 --adaptive-mode cycles --adaptive-threshold nan --spp 16 --out /tmp/pathlab_x.exr",
        std::string("render --scene ") + scene +
            " --algorithm v1.1 --adaptive-mode cycles --adaptive-step 6 --spp 16 --out /tmp/pathlab_x.exr",
        std::string("render --scene ") + scene +
            " --algorithm v1.1 --adaptive-mode two_stage --adaptive-min-spp 64 --spp 16 --out /tmp/pathlab_x.exr",
        std::string("render --scene ") + scene +
            " --algorithm bdpt --adaptive-mode cycles --spp 16 --out /tmp/pathlab_x.exr",
        std::string("render --scene ") + scene +
            " --algorithm v1.1 --sampler stratified --adaptive-mode cycles --spp 16 --out /tmp/pathlab_x.exr",
        std::string("experiment /nonexistent.json"), std::string("frobnicate"),
        // bench: a bad scene is reported before the memory-measuring child renders it
        std::string("bench --scene /nonexistent.json --out /tmp/pathlab_bench_x"),
        std::string("bench --scene ") + test::kSourceDir +
            "/tests/data/bad/scenes/unknown-top-key.json --out /tmp/pathlab_bench_x",
        std::string("bench --width 4 --out /tmp/pathlab_bench_x"),
        std::string("bench --memory-width 100000 --out /tmp/pathlab_bench_x"),
        std::string("bench --threads 0 --out /tmp/pathlab_bench_x"),
        std::string("bench --repeats 1000 --out /tmp/pathlab_bench_x"),
        std::string("bench --spp 0 --out /tmp/pathlab_bench_x")}) {
    std::string output;
    EXPECT_EQ(test::run_command(test::kBinary + " " + args, &output), 2) << args << ": " << output;
    EXPECT_EQ(std::count(output.begin(), output.end(), '\n'), 1) << args << ": " << output;
  }
}

}  // namespace pathlab
