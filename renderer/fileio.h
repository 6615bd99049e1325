// Atomic output: every result file is written to a temporary name in its folder and renamed into place,
// so a killed process never leaves a truncated file and earlier results stay intact until replaced.
#pragma once

#include <filesystem>
#include <functional>
#include <string>

namespace pathlab {

// Raises ConfigError (one line naming the folder) unless `dir` exists or can be created and is writable.
void ensure_writable_directory(const std::filesystem::path& dir);

// Calls write(tmp) with a temporary path of the same extension, then renames tmp to `file`.
void write_atomically(const std::filesystem::path& file,
                      const std::function<void(const std::filesystem::path&)>& write);
void write_text_atomically(const std::filesystem::path& file, const std::string& text);

}  // namespace pathlab
