// The measurements that need a process of their own: a child `pathlab render`'s peak resident memory, and what
// loading the image module alone adds to a process.
#include <fcntl.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <set>
#include <stdexcept>

#include "config.h"
#include "fileio.h"
#include "image_io/image_io.h"
#include "results.h"

namespace pathlab::bench {

namespace fs = std::filesystem;

PeakMemory child_peak_memory(const BenchOptions& o) {
  const std::string exe = fs::read_symlink("/proc/self/exe").string();
  const fs::path tmp = fs::temp_directory_path() / ("pathlab_bench_mem_" + std::to_string(::getpid()) + ".exr");
  const pid_t pid = ::fork();
  if (pid == 0) {
    const std::string w = std::to_string(o.memory_width), t = std::to_string(o.threads);
    const int null_fd = ::open("/dev/null", O_WRONLY);
    ::dup2(null_fd, 1);
    ::execl(exe.c_str(), exe.c_str(), "render", "--scene", o.scene.c_str(), "--algorithm", o.algorithm.c_str(), "--spp",
            "4", "--width", w.c_str(), "--threads", t.c_str(), "--out", tmp.c_str(), static_cast<char*>(nullptr));
    ::_exit(127);
  }
  int status = 0;
  rusage usage{};
  ::wait4(pid, &status, 0, &usage);
  fs::path meta = tmp;
  meta.replace_extension(".json");
  double rendering = 0.0;
  if (WIFEXITED(status) && WEXITSTATUS(status) == 0)
    rendering = load_json_file(meta)["memory"]["peak_resident_mib_rendering"].get<double>();
  std::error_code ec;
  for (const char* ext : {".exr", ".png", ".json"}) fs::remove(fs::path(tmp).replace_extension(ext), ec);
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0)
    throw std::runtime_error("bench: the memory-measuring render failed");
  return {rendering, static_cast<double>(usage.ru_maxrss) / 1024.0};  // ru_maxrss is in KiB on Linux
}

namespace {

// VmRSS or VmHWM of this process from /proc/self/status, KiB.
long status_kib(const char* key) {
  std::ifstream in("/proc/self/status");
  for (std::string line; std::getline(in, line);)
    if (line.rfind(key, 0) == 0) return std::atol(line.c_str() + std::strlen(key));
  return -1;
}

// Distinct mapped files whose name contains ".so" (shared objects), from /proc/self/maps.
long mapped_shared_objects() {
  std::ifstream in("/proc/self/maps");
  std::set<std::string> names;
  for (std::string line; std::getline(in, line);) {
    const auto slash = line.find('/');
    if (slash != std::string::npos && line.find(".so", slash) != std::string::npos) names.insert(line.substr(slash));
  }
  return static_cast<long>(names.size());
}

}  // namespace

ImageModuleCost image_module_cost() {
  int fds[2];
  if (::pipe(fds) != 0) throw std::runtime_error("bench: cannot create a pipe");
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::close(fds[0]);
    const long rss0 = status_kib("VmRSS:"), so0 = mapped_shared_objects();
    int rc = 0;
    try {
      load_image_module();
    } catch (const std::exception&) {
      rc = 1;
    }
    const long hwm = status_kib("VmHWM:"), so1 = mapped_shared_objects();
    const long out[3] = {rss0, hwm, so1 - so0};
    if (::write(fds[1], out, sizeof out) != static_cast<ssize_t>(sizeof out)) rc = 1;
    ::_exit(rc);
  }
  ::close(fds[1]);
  long in[3] = {0, 0, 0};
  const ssize_t got = ::read(fds[0], in, sizeof in);
  ::close(fds[0]);
  int status = 0;
  ::waitpid(pid, &status, 0);
  if (got != static_cast<ssize_t>(sizeof in) || !WIFEXITED(status) || WEXITSTATUS(status) != 0 || in[0] < 0 ||
      in[1] < 0)
    throw std::runtime_error("bench: the image module could not be loaded for its memory measurement");
  return {static_cast<double>(in[1] - in[0]) / 1024.0, in[2]};
}

}  // namespace pathlab::bench
