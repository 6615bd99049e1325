// libFuzzer target for the scene loader: any input must either load or raise ConfigError (the one-line
// diagnostic of exit status 2); any other exception, crash or sanitizer report is a finding.
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <iostream>

#include "config.h"
#include "scene.h"
#include "scene_loader.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace pathlab;
  const json root = json::parse(data, data + size, nullptr, false);
  if (root.is_discarded()) return 0;  // syntax errors are load_json_file's, tested elsewhere
  try {
    // Read as if from configs/scenes/, so "extends" reaches the committed scenes (and a missing base file
    // is a ConfigError like any other).
    const std::filesystem::path file = PATHLAB_SOURCE_DIR "/configs/scenes/fuzz-input.json";
    SceneDesc d = parse_scene_desc(resolve_scene_json(root, file), file);
    d.width = std::min(d.width, 8);
    d.height = std::min(d.height, 8);
    const Scene scene(std::move(d));  // building the accelerator and light table must not fail either
  } catch (const ConfigError&) {
  } catch (const std::exception& e) {
    std::cerr << "unexpected exception: " << e.what() << "\n";
    std::abort();
  }
  return 0;
}
