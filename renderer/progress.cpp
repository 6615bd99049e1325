#include "progress.h"

#include <unistd.h>

#include <cstdio>

namespace pathlab {

ProgressBar::ProgressBar(std::string label, bool enabled)
    : m_label(std::move(label)), m_enabled(enabled), m_start(std::chrono::steady_clock::now()) {}

bool ProgressBar::stderr_is_terminal() { return ::isatty(STDERR_FILENO) == 1; }

void ProgressBar::update(double fraction) {
  if (!m_enabled) return;
  const int percent = static_cast<int>(fraction * 100.0);
  if (percent == m_last_percent) return;
  m_last_percent = percent;
  const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - m_start).count();
  const double eta = fraction > 0.0 ? elapsed * (1.0 - fraction) / fraction : 0.0;
  constexpr int kWidth = 30;
  const int filled = static_cast<int>(fraction * kWidth);
  std::fprintf(stderr, "\r%s [%.*s%*s] %3d%%  ETA %5.0fs ", m_label.c_str(), filled, "##############################",
               kWidth - filled, "", percent, eta);
  std::fflush(stderr);
}

void ProgressBar::finish() {
  if (!m_enabled || m_last_percent < 0) return;
  std::fprintf(stderr, "\n");
  m_last_percent = -1;
}

}  // namespace pathlab
