// How the driver runs an experiment (DriverOptions): the output and cache folders, resuming, the committed
// folders a registration is held against, progress and cancellation. The driver (driver.h) and the job
// executor (executor.h) both read it.
#pragma once

#include <atomic>
#include <cstdint>
#include <filesystem>
#include <iosfwd>

namespace pathlab::experiments {

struct DriverOptions {
  std::filesystem::path out_dir;  // default results/<name>
  std::filesystem::path cache_dir = "results/cache";
  bool fresh = false;  // ignore finished runs and start over
  // Render expectations changed after runs of the experiment's seed existed, reporting them post hoc
  // (registration.h); without it such a render is refused.
  bool post_hoc = false;
  std::filesystem::path committed_dir = "results";  // the committed output folders a registration is held against
  std::int64_t max_runs = -1;                       // stop after this many new runs (for tests); -1: all
  std::ostream* log = nullptr;                      // plain progress lines when not on a terminal
  bool progress_bars = true;                        // progress bars when stderr is a terminal
  // When set and it turns true, the run or reference in progress is abandoned (nothing of it is written) and
  // the experiment stops with the finished runs assembled, as if killed between two runs.
  const std::atomic<bool>* cancel = nullptr;
};

}  // namespace pathlab::experiments
