// libFuzzer target for the experiment loader: any input, read from a file beside copies of the committed
// scenes (so relative scene paths and their extends chains work), must either load or raise ConfigError.
#include "experiment_config.h"
#include "fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace pathlab;
  const std::filesystem::path file = fuzz::scratch() / "experiment.json";
  fuzz::write_file(file, data, size);
  fuzz::expect_loads_or_config_error([&] { experiments::load_experiment(file); });
  return 0;
}
