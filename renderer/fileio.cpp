#include "fileio.h"

#include <unistd.h>

#include <fstream>

#include "config.h"

namespace pathlab {

namespace fs = std::filesystem;

void ensure_writable_directory(const fs::path& dir_in) {
  const fs::path dir = dir_in.empty() ? fs::path(".") : dir_in;
  std::error_code ec;
  if (fs::exists(dir, ec) && !fs::is_directory(dir, ec))
    throw ConfigError(dir.string() + ": expected an output folder, got a file");
  if (!fs::exists(dir, ec)) {
    // The tasks of a sweep start together and may race to create the same folder: create_directories then
    // returns false with no error for the loser, so success is judged by the folder being there afterwards.
    fs::create_directories(dir, ec);
    std::error_code ec_dir;
    if (!fs::is_directory(dir, ec_dir))
      throw ConfigError(dir.string() + ": cannot create the output folder (" +
                        (ec ? ec.message() : std::string("it is missing after creation")) + ")");
  }
  if (::access(dir.c_str(), W_OK | X_OK) != 0) throw ConfigError(dir.string() + ": the output folder is not writable");
}

void write_atomically(const fs::path& file, const std::function<void(const fs::path&)>& write) {
  std::string name = ".";  // built by appending: GCC 12 warns falsely (-Wrestrict) on "." + string
  name += file.stem().string();
  name += ".tmp";
  // Host and process make the name unique among the tasks of a sweep sharing a file system.
  char host[256] = {};
  if (::gethostname(host, sizeof host - 1) == 0) {
    name += host;
    name += "-";
  }
  name += std::to_string(::getpid());
  name += file.extension().string();
  const fs::path tmp = file.parent_path() / name;
  try {
    write(tmp);
    fs::rename(tmp, file);
  } catch (...) {
    std::error_code ec;
    fs::remove(tmp, ec);
    throw;
  }
}

void write_text_atomically(const fs::path& file, const std::string& text) {
  write_atomically(file, [&](const fs::path& tmp) {
    std::ofstream out(tmp, std::ios::binary);
    out << text;
    out.flush();
    if (!out) throw std::runtime_error(tmp.string() + ": write failed");
  });
}

}  // namespace pathlab
