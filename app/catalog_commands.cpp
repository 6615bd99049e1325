// `pathlab algorithms`, `pathlab samplers` and `pathlab scenes`: what the registries and the scene folder hold.
#include <algorithm>
#include <filesystem>
#include <iostream>

#include "commands.h"
#include "integrator.h"
#include "sampler.h"
#include "scene_loader.h"

namespace pathlab {

namespace fs = std::filesystem;

namespace {

void run_scenes(const std::string& dir) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw ConfigError(dir + ": --dir: expected a folder of scene files");
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().extension() == ".json") files.push_back(e.path());
  std::sort(files.begin(), files.end());
  for (const auto& f : files) {
    const SceneDesc d = load_scene_desc(f);
    std::cout << f.stem().string() << "  " << d.width << "x" << d.height << "  "
              << (d.purpose.empty() ? "(no purpose given)" : d.purpose) << "\n";
  }
}

}  // namespace

void add_catalog_commands(CLI::App& app) {
  auto* algorithms = app.add_subcommand("algorithms", "List the registered versions of the ladder");
  algorithms->callback([] {
    for (const auto& [name, info] : Registry::entries()) std::cout << name << "  " << info.description << "\n";
  });

  auto* samplers = app.add_subcommand("samplers", "List the registered samplers");
  samplers->callback([] {
    for (const auto& [name, info] : SamplerRegistry::entries())
      std::cout << name << "  " << (info.independent ? "[independent samples]  " : "[correlated within a pixel]  ")
                << info.description << "\n";
  });

  auto dir = std::make_shared<std::string>("configs/scenes");
  auto* scenes = app.add_subcommand("scenes", "List the scenes with their default resolution and one-line purpose");
  scenes->add_option("--dir", *dir, "Folder of scene files (default configs/scenes)");
  scenes->callback([dir] { run_scenes(*dir); });
}

}  // namespace pathlab
