// `pathlab plot` and `pathlab check`: the analysis scripts under analysis/, given an experiment's output
// folder; they read only its result files.
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <memory>
#include <stdexcept>
#include <string>

#include "commands.h"

namespace pathlab {

namespace {
// plot and check are Python programs under analysis/ that read only the result files; the binary hands
// over to Debian's interpreter (which has numpy and matplotlib), keeping one command-line interface.
[[noreturn]] void exec_analysis(const std::string& script, const std::string& dir) {
  const std::string path = std::string(PATHLAB_ANALYSIS_DIR) + "/" + script;
  const char* python = "/usr/bin/python3";
  execl(python, python, path.c_str(), dir.c_str(), static_cast<char*>(nullptr));
  throw std::runtime_error(std::string("cannot run ") + python + " " + path + ": " + std::strerror(errno));
}

}  // namespace

void add_analysis_commands(CLI::App& app) {
  auto dir = std::make_shared<std::string>();
  auto* plot =
      app.add_subcommand("plot", "Regenerate an experiment's plots and cost tables from its CSV files (DIR/plots/)");
  plot->add_option("dir", *dir, "Experiment output folder")->required();
  plot->callback([dir] { exec_analysis("plot.py", *dir); });
  auto* check = app.add_subcommand(
      "check", "Regression check: paired tests of each scene's expectations (Holm, alpha 0.01); exit 0 when all hold");
  check->add_option("dir", *dir, "Experiment output folder")->required();
  check->callback([dir] { exec_analysis("check.py", *dir); });
}

}  // namespace pathlab
