// libFuzzer target for the scene loader: any input, read from a file beside copies of the committed scenes
// (so "extends" reaches them, a missing file or a cycle), must either load and build or raise ConfigError.
#include <algorithm>

#include "fuzz_util.h"
#include "scene.h"
#include "scene_loader.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace pathlab;
  const std::filesystem::path file = fuzz::scratch() / "fuzz-input.json";
  fuzz::write_file(file, data, size);
  fuzz::expect_loads_or_config_error([&] {
    SceneDesc d = load_scene_desc(file);
    d.width = std::min(d.width, 8);
    d.height = std::min(d.height, 8);
    const Scene scene(std::move(d));  // building the accelerator and light table must not fail either
  });
  return 0;
}
