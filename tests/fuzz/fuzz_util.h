// What the fuzzers share: a scratch folder per process holding copies of the committed scenes and two
// scenes that extend each other (a cycle), so that an input's "extends" reaches real files, missing ones
// and cycles; and the rule that an input either loads or raises ConfigError.
#pragma once

#include <unistd.h>

#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <string>

#include "config.h"

namespace pathlab::fuzz {

inline const std::filesystem::path& scratch() {
  namespace fs = std::filesystem;
  static const fs::path dir = [] {
    // A folder named scenes, so that an experiment's "../scenes/NAME.json" (configs/experiments/' form)
    // and a plain "NAME.json" both reach the copies.
    const fs::path d = fs::temp_directory_path() / ("pathlab_fuzz_" + std::to_string(::getpid())) / "scenes";
    fs::create_directories(d);
    fs::copy(PATHLAB_SOURCE_DIR "/configs/scenes", d,
             fs::copy_options::recursive | fs::copy_options::overwrite_existing);  // subfolders too (qmc/)
    std::ofstream(d / "cycle-a.json") << R"({"extends": "cycle-b.json"})";
    std::ofstream(d / "cycle-b.json") << R"({"extends": "cycle-a.json", "film": {"width": 4}})";
    return d;
  }();
  return dir;
}

inline void write_file(const std::filesystem::path& file, const std::uint8_t* data, std::size_t size) {
  std::ofstream out(file, std::ios::binary);
  out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
}

// Runs `load`; a ConfigError (the one-line diagnostic of exit status 2) is an accepted outcome, any other
// exception a finding (as are crashes and sanitizer reports).
template <typename F>
void expect_loads_or_config_error(F&& load) {
  try {
    load();
  } catch (const ConfigError&) {
  } catch (const std::exception& e) {
    std::cerr << "unexpected exception: " << e.what() << "\n";
    std::abort();
  }
}

}  // namespace pathlab::fuzz
