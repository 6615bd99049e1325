#include "fileio.h"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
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

namespace {
int open_lock_file(const fs::path& file) {
  const int fd = ::open(file.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd < 0) throw ConfigError(file.string() + ": cannot create the lock file (" + std::strerror(errno) + ")");
  return fd;
}

// flock's outcome: 0 locked, 1 held by another process; locks the file system does not offer count as
// locked.
int lock_fd(int fd, FileLock::Mode mode, bool wait) {
  const int op = (mode == FileLock::Mode::Exclusive ? LOCK_EX : LOCK_SH) | (wait ? 0 : LOCK_NB);
  while (::flock(fd, op) != 0) {
    if (errno == EINTR) continue;
    if (errno == EWOULDBLOCK) return 1;
    if (errno == ENOLCK || errno == EOPNOTSUPP) return 0;
    throw std::runtime_error(std::string("flock: ") + std::strerror(errno));
  }
  return 0;
}

// The holder's line (of the latest, when several share the lock).
void record_holder(int fd) {
  char host[256] = {};
  ::gethostname(host, sizeof host - 1);
  const std::string line = std::string(host) + " pid " + std::to_string(::getpid()) + "\n";
  if (::ftruncate(fd, 0) == 0 && ::pwrite(fd, line.data(), line.size(), 0) < 0) {
    // the record only serves messages
  }
}
}  // namespace

std::optional<FileLock> FileLock::try_lock(const fs::path& file, Mode mode) {
  const int fd = open_lock_file(file);
  if (lock_fd(fd, mode, /*wait=*/false) != 0) {
    ::close(fd);
    return std::nullopt;
  }
  record_holder(fd);
  return FileLock(fd);
}

FileLock FileLock::wait_for(const fs::path& file, Mode mode, const std::function<void()>& on_wait) {
  if (auto lock = try_lock(file, mode)) return std::move(*lock);
  if (on_wait) on_wait();
  const int fd = open_lock_file(file);
  lock_fd(fd, mode, /*wait=*/true);
  record_holder(fd);
  return FileLock(fd);
}

std::string FileLock::holder(const fs::path& file) {
  std::ifstream in(file);
  std::string line;
  std::getline(in, line);
  return line;
}

FileLock::~FileLock() {
  if (m_fd >= 0) ::close(m_fd);  // closing releases the lock
}

}  // namespace pathlab
