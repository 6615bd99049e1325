// `pathlab plot`, `check`, `agreement`, `report` and `summarize`: modules of the analysis package (analysis/),
// given an experiment's output folder; they read only its result files.
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "commands.h"

namespace pathlab {

namespace fs = std::filesystem;

namespace {
// plot, check, agreement, report and summarize are modules of the analysis package (analysis/) that read only
// the result files; the binary hands over to Debian's interpreter (which has numpy and matplotlib) as
// `python3 -m analysis.MODULE ARGS`, keeping one command-line interface.
[[noreturn]] void exec_analysis(const std::string& module, const std::vector<std::string>& args) {
  const std::string name = "analysis." + module;
  const char* python = "/usr/bin/python3";
  // The scripts ask this binary for the facts a result folder's manifest does not carry (analysis/catalog.py).
  std::error_code ec;
  const fs::path self = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) setenv("PATHLAB_EXE", self.c_str(), 1);
  // The package is found from the source tree's root; images and facts are read through the Python module where
  // this build made it (results.read_image).
  std::string python_path = fs::path(PATHLAB_ANALYSIS_DIR).parent_path().string();
  if (fs::exists(fs::path(PATHLAB_PYTHON_DIR) / "pathlab", ec)) python_path += std::string(":") + PATHLAB_PYTHON_DIR;
  if (const char* old = std::getenv("PYTHONPATH"); old && *old) python_path += std::string(":") + old;
  setenv("PYTHONPATH", python_path.c_str(), 1);
  std::vector<char*> argv{const_cast<char*>(python), const_cast<char*>("-m"), const_cast<char*>(name.c_str())};
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  execv(python, argv.data());
  throw std::runtime_error(std::string("cannot run ") + python + " -m " + name + ": " + std::strerror(errno));
}

}  // namespace

int run_analysis(const std::string& module, const std::vector<std::string>& args) {
  std::cout.flush();
  const pid_t pid = fork();
  if (pid < 0) throw std::runtime_error(std::string("cannot start ") + module + ": " + std::strerror(errno));
  if (pid == 0) {
    try {
      exec_analysis(module, args);
    } catch (const std::exception& e) {
      std::cerr << "pathlab: " << e.what() << "\n";
    }
    _exit(127);
  }
  int status = 0;
  while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  return WIFEXITED(status) ? WEXITSTATUS(status) : 1;
}

void add_analysis_commands(CLI::App& app) {
  auto dir = std::make_shared<std::string>();
  auto* plot =
      app.add_subcommand("plot", "Regenerate an experiment's plots and cost tables from its CSV files (DIR/plots/)");
  plot->add_option("dir", *dir, "Experiment output folder")->required();
  plot->callback([dir] { exec_analysis("plot", {*dir}); });
  auto* summarize = app.add_subcommand(
      "summarize",
      "An experiment's summary as Markdown tables, each column headed by its statistic (results READMEs quote them)");
  // DIR --markdown [--spp N] [--scene S], handed over as given (the script parses and checks them).
  summarize->prefix_command();
  summarize->callback([summarize] { exec_analysis("summarize", summarize->remaining()); });
  auto* check = app.add_subcommand("check",
                                   "Regression check: paired tests of each scene's expectations (Holm, alpha 0.01); "
                                   "exit 0 when the confirmatory hold");
  check->add_option("dir", *dir, "Experiment output folder")->required();
  auto post_hoc = std::make_shared<bool>(false);
  check->add_flag("--include-post-hoc", *post_hoc,
                  "Let the expectations added or changed after the runs decide the exit status too");
  auto check_markdown = std::make_shared<bool>(false);
  check->add_flag("--markdown", *check_markdown, "Print only the verdicts, as one Markdown table");
  check->callback([dir, post_hoc, check_markdown] {
    std::vector<std::string> args{*dir};
    if (*post_hoc) args.push_back("--include-post-hoc");
    if (*check_markdown) args.push_back("--markdown");
    exec_analysis("check", args);
  });
  auto* agreement = app.add_subcommand(
      "agreement",
      "Agreement test: every pair of labels on the image mean and each region's (paired t, Sidak); exit 0 when all "
      "agree. DIR [--pair A,B] [--markdown [--scene S] [--bias-against LABEL]] [--tolerance TAU] "
      "(python3 -m analysis.agreement --help)");
  // DIR [--pair A,B] [--markdown [--scene S] [--bias-against LABEL]] [--tolerance TAU], handed over as given
  // (the script parses and checks them, as for summarize).
  agreement->prefix_command();
  agreement->callback([agreement] { exec_analysis("agreement", agreement->remaining()); });
  auto spp = std::make_shared<int>(16);
  auto* report = app.add_subcommand(
      "report", "Write DIR/report.html: plots, tables, the check and an image comparison, opened from the file system");
  report->add_option("dir", *dir, "Experiment output folder")->required();
  report->add_option("--spp", *spp, "The spp of the image comparison (default: the available one nearest 16)")
      ->check(CLI::PositiveNumber);
  report->callback([dir, spp] { exec_analysis("report", {*dir, "--spp", std::to_string(*spp)}); });
}

}  // namespace pathlab
