// A progress bar with ETA on a terminal (stderr), silent otherwise.
#pragma once

#include <chrono>
#include <string>

namespace pathlab {

class ProgressBar {
 public:
  explicit ProgressBar(std::string label, bool enabled);
  void update(double fraction);
  void finish();
  bool enabled() const { return m_enabled; }
  static bool stderr_is_terminal();

 private:
  std::string m_label;
  bool m_enabled;
  int m_last_percent = -1;
  std::chrono::steady_clock::time_point m_start;
};

}  // namespace pathlab
