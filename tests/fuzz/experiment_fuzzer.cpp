// libFuzzer target for the experiment loader: any input must either load or raise ConfigError.
// Inputs are written to a scratch file next to a copy of the Cornell box, so relative scene paths work.
#include <unistd.h>

#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>

#include "config.h"
#include "experiment_config.h"

namespace fs = std::filesystem;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace pathlab;
  static const fs::path dir = [] {
    const fs::path d = fs::temp_directory_path() / ("pathlab_fuzz_" + std::to_string(::getpid()));
    fs::create_directories(d);
    fs::copy_file(PATHLAB_SOURCE_DIR "/configs/scenes/cornell-box.json", d / "cornell-box.json",
                  fs::copy_options::overwrite_existing);
    return d;
  }();
  const fs::path file = dir / "experiment.json";
  {
    std::ofstream out(file, std::ios::binary);
    out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  }
  try {
    experiments::load_experiment(file);
  } catch (const ConfigError&) {
  } catch (const std::exception& e) {
    std::cerr << "unexpected exception: " << e.what() << "\n";
    std::abort();
  }
  return 0;
}
