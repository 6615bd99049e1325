// Atomic output: every result file is written to a temporary name in its folder and renamed into place,
// so a killed process never leaves a truncated file and earlier results stay intact until replaced.
#pragma once

#include <filesystem>
#include <functional>
#include <optional>
#include <string>

namespace pathlab {

// Raises ConfigError (one line naming the folder) unless `dir` exists or can be created and is writable.
void ensure_writable_directory(const std::filesystem::path& dir);

// Calls write(tmp) with a temporary path of the same extension, then renames tmp to `file`.
void write_atomically(const std::filesystem::path& file,
                      const std::function<void(const std::filesystem::path&)>& write);
void write_text_atomically(const std::filesystem::path& file, const std::string& text);

// An advisory lock (flock(2)) on a lock file, held until destruction, so that processes sharing an output
// folder or a cache entry take turns. The file is created if needed and left in place (removing it would
// let a third process lock a new file while the second holds the old one). It records the (latest) holder's
// host and pid for the messages of the others. Where the file system offers no locks (ENOLCK, EOPNOTSUPP: some
// network mounts), a lock is granted at once: such a mount runs as without locking.
class FileLock {
 public:
  enum class Mode { Shared, Exclusive };
  // Takes the lock if it is free; nullopt when another process holds it in a conflicting mode.
  static std::optional<FileLock> try_lock(const std::filesystem::path& file, Mode mode);
  // Takes the lock, waiting as long as another process holds it; `on_wait` is called once, before waiting.
  static FileLock wait_for(const std::filesystem::path& file, Mode mode, const std::function<void()>& on_wait = {});
  // The holder a file records ("host pid N"), or "" if it records none.
  static std::string holder(const std::filesystem::path& file);

  FileLock(FileLock&& other) noexcept : m_fd(other.m_fd) { other.m_fd = -1; }
  FileLock& operator=(FileLock&&) = delete;
  FileLock(const FileLock&) = delete;
  ~FileLock();

 private:
  explicit FileLock(int fd) : m_fd(fd) {}
  int m_fd;
};

}  // namespace pathlab
