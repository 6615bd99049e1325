#include "scene_loader.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>

#include "config.h"
#include "test_util.h"

namespace pathlab {

namespace fs = std::filesystem;

TEST(SceneLoader, CornellBoxLoadsAsMeasured) {
  const SceneDesc d = load_scene_desc(test::kSourceDir + "/configs/scenes/cornell-box.json");
  EXPECT_EQ(d.shapes.size(), 16u);  // light, 5 walls, 2 blocks of 5 quads
  EXPECT_NEAR(d.camera.fov_y_degrees(), 39.3077f, 1e-3f);
  const Scene scene(d);
  // The light, a 130 x 105 mm rectangle, is the only emitter: one quad luminaire.
  ASSERT_EQ(scene.lights().size(), 1u);
  EXPECT_EQ(scene.lights()[0].kind, Light::Kind::Quad);
  EXPECT_TRUE(scene.lights()[0].rectangle);
  EXPECT_NEAR(scene.lights()[0].area, 130.0f * 105.0f, 1e-2f);
}

// Every file of the malformed corpus is rejected with one line naming the file, the JSON path and
// what was expected (tests/data/bad/expected-scenes.json holds the expected fragment per file).
TEST(SceneLoader, RejectsEveryFileOfTheMalformedCorpus) {
  const std::string dir = test::kSourceDir + "/tests/data/bad";
  const auto n = test::expect_corpus_rejected(dir + "/scenes", dir + "/expected-scenes.json",
                                              [](const std::string& f) { load_scene_desc(f); });
  EXPECT_GE(n, 30u);
}

TEST(SceneLoader, MissingFileAndDirectory) {
  EXPECT_THROW(load_scene_desc("/nonexistent/scene.json"), ConfigError);
  try {
    load_scene_desc(test::kSourceDir + "/configs");
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("expected a JSON file, got a directory"), std::string::npos);
  }
}

TEST(SceneLoader, ObjMeshesLoadRelativeToTheScene) {
  const fs::path dir = fs::temp_directory_path() / "pathlab_obj_test";
  fs::create_directories(dir);
  std::ofstream(dir / "tri.obj") << "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 4 3\n";
  std::ofstream(dir / "scene.json") << R"({"camera": {"position": [0.5, 0.5, 3], "look_at": [0.5, 0.5, 0], "fov_y": 30},
    "materials": {"m": {"type": "diffuse"}},
    "shapes": [{"type": "obj", "file": "tri.obj", "material": "m", "emission": [1, 1, 1], "scale": 2,
                "translate": [-0.5, -0.5, 0]}]})";
  const SceneDesc d = load_scene_desc(dir / "scene.json");
  ASSERT_EQ(d.shapes.size(), 1u);
  EXPECT_EQ(d.shapes[0].indices.size(), 6u);  // the quad face triangulated
  EXPECT_EQ(d.shapes[0].positions[3], Vec3(1.5f, 1.5f, 0.0f));
  EXPECT_EQ(scene_dependencies(dir / "scene.json").size(), 2u);
  fs::remove_all(dir);
}

TEST(SceneLoader, CommandLineRejectsBadSceneWithOneLineAndStatusTwo) {
  const fs::path dir = fs::path(test::kSourceDir) / "tests/data/bad/scenes";
  for (const char* name : {"syntax-error.json", "no-light.json", "unknown-top-key.json"}) {
    std::string out;
    const int status = test::run_command(test::kBinary + " render --scene " + (dir / name).string() +
                                             " --algorithm v1.1 --spp 1 --out /tmp/pathlab_bad_scene.exr",
                                         &out);
    EXPECT_EQ(status, 2) << out;
    EXPECT_EQ(std::count(out.begin(), out.end(), '\n'), 1) << out;
    EXPECT_NE(out.find(name), std::string::npos) << out;
  }
}

}  // namespace pathlab

namespace pathlab {

// "extends": shapes patched, removed and appended by name, other keys merge-patched (RFC 7386), and the
// chain's files among the dependencies; a shape name the base holds twice cannot be overridden.
TEST(SceneLoader, ExtendsMergesByTheDocumentedRules) {
  const auto dir = test::scratch_dir("extends");
  const json base = {
      {"camera", {{"position", {0, 0, 5}}, {"look_at", {0, 0, 0}}, {"fov_y", 40}}},
      {"film", {{"width", 8}, {"height", 8}}},
      {"materials", {{"white", {{"type", "diffuse"}, {"albedo", 0.5}}}}},
      {"shapes",
       {{{"name", "a"},
         {"type", "sphere"},
         {"center", {0, 0, 0}},
         {"radius", 1},
         {"material", "white"},
         {"emission", {1, 1, 1}}},
        {{"name", "b"}, {"type", "sphere"}, {"center", {2, 0, 0}}, {"radius", 1}, {"material", "white"}},
        {{"name", "c"}, {"type", "sphere"}, {"center", {4, 0, 0}}, {"radius", 1}, {"material", "white"}}}}};
  std::ofstream(dir / "base.json") << base.dump();
  const json child = {
      {"extends", "base.json"},
      {"camera", {{"fov_y", 30}}},
      {"film", {{"height", nullptr}}},
      {"shapes",
       {{{"name", "b"}, {"radius", 0.5}},
        {{"name", "c"}, {"remove", true}},
        {{"name", "d"}, {"type", "sphere"}, {"center", {6, 0, 0}}, {"radius", 1}, {"material", "white"}}}}};
  fs::create_directories(dir / "sub");
  std::ofstream(dir / "sub" / "child.json") << json{{"extends", "../mid.json"}}.dump();
  std::ofstream(dir / "mid.json") << child.dump();
  const json r = load_scene_json(dir / "sub" / "child.json");
  EXPECT_EQ(r["camera"]["fov_y"], 30);
  EXPECT_EQ(r["camera"]["position"], json({0, 0, 5}));
  EXPECT_FALSE(r["film"].contains("height"));
  ASSERT_EQ(r["shapes"].size(), 3u);
  EXPECT_EQ(r["shapes"][0]["name"], "a");
  EXPECT_EQ(r["shapes"][1]["radius"], 0.5);
  EXPECT_EQ(r["shapes"][1]["center"], json({2, 0, 0}));
  EXPECT_EQ(r["shapes"][2]["name"], "d");
  const auto deps = scene_dependencies(dir / "sub" / "child.json");
  ASSERT_EQ(deps.size(), 3u);
  EXPECT_EQ(deps[2].filename(), "base.json");
  EXPECT_EQ(load_scene_desc(dir / "sub" / "child.json").shapes.size(), 3u);

  json dup = base;
  dup["shapes"][2]["name"] = "b";
  std::ofstream(dir / "dup.json") << dup.dump();
  std::ofstream(dir / "over-dup.json")
      << json{{"extends", "dup.json"}, {"shapes", {{{"name", "b"}, {"radius", 2}}}}}.dump();
  try {
    load_scene_json(dir / "over-dup.json");
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("/shapes/0/name: the extended scene has 2 shapes named \"b\""),
              std::string::npos)
        << e.what();
  }
}

// The committed variants are short files over cornell-box.json.
TEST(SceneLoader, CornellVariantsAreShortExtensions) {
  for (const char* n :
       {"cornell-glossy", "cornell-large-light", "cornell-mirror", "cornell-sky", "cornell-small-light"}) {
    const std::string path = test::kSourceDir + "/configs/scenes/" + n + ".json";
    const std::string text = test::read_file_bytes(path);
    EXPECT_LE(std::count(text.begin(), text.end(), '\n'), 60) << n;
    EXPECT_EQ(load_json_file(path)["extends"], "cornell-box.json") << n;
  }
}

}  // namespace pathlab
