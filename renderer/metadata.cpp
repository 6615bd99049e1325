#include "metadata.h"

#include <sys/resource.h>
#include <unistd.h>

#include <chrono>
#include <ctime>
#include <fstream>
#include <string>
#include <thread>

#include "accel.h"
#include "version.h"

namespace pathlab {

nlohmann::json machine_description() {
  char host[256] = {};
  ::gethostname(host, sizeof(host) - 1);
  std::string cpu = "unknown";
  std::ifstream info("/proc/cpuinfo");
  for (std::string line; std::getline(info, line);)
    if (line.rfind("model name", 0) == 0) {
      cpu = line.substr(line.find(':') + 2);
      break;
    }
  // Asked of Embree once per process: it creates a device.
  static const std::string isa = Accel::isa();
  return {{"host", host}, {"cpu", cpu}, {"embree_isa", isa}, {"hardware_threads", std::thread::hardware_concurrency()}};
}

nlohmann::json provenance() {
  const std::time_t now = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  char buf[32];
  std::strftime(buf, sizeof(buf), "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&now));
  nlohmann::json p = {{"git_revision", git_revision()},
                      {"renderer_version", kRendererVersion},
                      {"machine", machine_description()},
                      {"time_utc", buf}};
  if (*git_diff_hash()) p["git_diff"] = git_diff_hash();
  return p;
}

double peak_resident_mib() {
  rusage u{};
  ::getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_maxrss) / 1024.0;  // KiB on Linux
}

}  // namespace pathlab
