// `pathlab algorithms`, `pathlab samplers`, `pathlab catalog`, `pathlab scenes` and `pathlab columns`: what the
// registries, the scene folder and the experiment outputs' schema hold.
#include <algorithm>
#include <charconv>
#include <cmath>
#include <iostream>
#include <span>
#include <string>

#include "algorithm.h"
#include "catalog.h"
#include "commands.h"
#include "driver.h"
#include "experiment_config.h"
#include "sampler.h"
#include "scene_loader.h"

namespace pathlab {

namespace {

void run_scenes(const std::string& dir) {
  for (const json& sc : experiments::scenes_json(dir, "--dir")) {
    const std::string purpose = sc["purpose"];
    std::cout << sc["name"].get<std::string>() << "  " << sc["width"] << "x" << sc["height"] << "  "
              << (purpose.empty() ? "(no purpose given)" : purpose) << "\n";
  }
}

// A parameter's value as the listing prints it: a number stored from a float (every float key) in the float's
// shortest form (0.01, not the double 0.009999999776482582); strings unquoted; the rest as JSON.
std::string display(const json& value) {
  if (value.is_string()) return value.get<std::string>();
  if (value.is_number_float()) {
    const double d = value.get<double>();
    const float f = static_cast<float>(d);
    if (std::isfinite(d) && static_cast<double>(f) == d) {
      char buf[32];
      const auto [end, ec] = std::to_chars(buf, buf + sizeof buf, f);
      if (ec == std::errc()) return std::string(buf, end);
    }
  }
  return value.dump();
}

void add_algorithms_command(CLI::App& app) {
  auto* algorithms = app.add_subcommand("algorithms", "List the registered algorithms of the ladder");
  auto as_json = std::make_shared<bool>(false), params = std::make_shared<bool>(false);
  algorithms->add_flag("--json", *as_json, "Print name, description, traits and default parameters as JSON");
  algorithms->add_flag("--params", *params, "Print every parameter of each algorithm with its effective default");
  algorithms->callback([as_json, params] {
    const json list = experiments::algorithms_json();
    if (*as_json) {
      std::cout << list.dump(2) << "\n";
      return;
    }
    for (const json& a : list) {
      std::cout << a["name"].get<std::string>() << "  " << a["description"].get<std::string>() << "\n";
      if (!*params) continue;
      for (const auto& [key, value] : a["params"].items())
        std::cout << "    " << key << " = " << display(value) << "\n";
    }
  });
}

void add_samplers_command(CLI::App& app) {
  auto* samplers = app.add_subcommand("samplers", "List the registered samplers");
  auto samplers_as_json = std::make_shared<bool>(false);
  samplers->add_flag("--json", *samplers_as_json, "Print name, description and independence as JSON");
  samplers->callback([samplers_as_json] {
    if (*samplers_as_json) {
      std::cout << experiments::samplers_json().dump(2) << "\n";
      return;
    }
    for (const auto& [name, info] : Samplers::entries())
      std::cout << name << "  "
                << (info.independence.within_pixel ? "[independent samples]  " : "[correlated within a pixel]  ")
                << info.description << "\n";
  });
}

void add_columns_command(CLI::App& app) {
  auto* columns = app.add_subcommand("columns", "List the columns of an experiment's runs.csv with their meanings");
  auto format = std::make_shared<std::string>("text");
  columns
      ->add_option("--format", *format, "text (default), json (as OUT/columns.json) or markdown (docs/experiments.md)")
      ->check(CLI::IsMember({"text", "json", "markdown"}));
  columns->callback([format] {
    if (*format == "json") {
      std::cout << experiments::columns_json().dump(1) << "\n";
      return;
    }
    if (*format == "markdown") std::cout << "| column | kind | meaning |\n|---|---|---|\n";
    for (const auto& c : experiments::run_columns()) {
      const char* kind = experiments::kind_name(c.kind);
      if (*format == "markdown")
        std::cout << "| `" << c.name << "` | " << kind << " | " << c.meaning << " |\n";
      else
        std::cout << c.name << "  [" << kind << "]  " << c.meaning << "\n";
    }
  });
}

// `pathlab keys FORMAT`: a file format's key table, as the readers document it (scene_keys(), experiment_keys()).
void add_keys_command(CLI::App& app) {
  auto* keys = app.add_subcommand("keys", "List the keys of the scene or experiment file format with their meanings");
  auto which = std::make_shared<std::string>();
  keys->add_option("kind", *which, "scene or experiment")->required()->check(CLI::IsMember({"scene", "experiment"}));
  auto format = std::make_shared<std::string>("text");
  keys->add_option("--format", *format, "text (default) or markdown (docs/scenes.md, docs/experiments.md)")
      ->check(CLI::IsMember({"text", "markdown"}));
  keys->callback([which, format] {
    const std::span<const KeyDoc> rows = *which == "scene" ? scene_keys() : experiments::experiment_keys();
    const bool defaults = *which == "experiment";
    if (*format == "markdown")
      std::cout << (defaults ? "| key | value | default |\n|---|---|---|\n" : "| key | value |\n|---|---|\n");
    for (const KeyDoc& k : rows) {
      if (*format == "markdown")
        std::cout << "| " << k.key << " | " << k.value << (defaults ? std::string(" | ") + k.default_value : "")
                  << " |\n";
      else
        std::cout << k.key << "  " << k.value << (defaults ? std::string("  [default: ") + k.default_value + "]" : "")
                  << "\n";
    }
  });
}

}  // namespace

void add_catalog_commands(CLI::App& app) {
  add_algorithms_command(app);
  add_samplers_command(app);
  add_keys_command(app);
  auto* catalog = app.add_subcommand(
      "catalog", "Print every fact the scripts read: algorithms, samplers, pixel groups, check defaults, columns");
  auto catalog_as_json = std::make_shared<bool>(false);
  catalog->add_flag("--json", *catalog_as_json, "As JSON (the only format; the flag states it in scripts)");
  catalog->callback([] { std::cout << experiments::catalog_json().dump(2) << "\n"; });
  add_columns_command(app);
  auto dir = std::make_shared<std::string>("configs/scenes");
  auto* scenes = app.add_subcommand("scenes", "List the scenes with their default resolution and one-line purpose");
  scenes->add_option("--dir", *dir, "Folder of scene files (default configs/scenes)");
  scenes->callback([dir] { run_scenes(*dir); });
}

}  // namespace pathlab
