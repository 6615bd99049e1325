// `pathlab light-choice`: how well each light selection chooses from the camera's first hits, the choice
// alone (experiments/light_choice.h), as a Markdown table.
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <string>

#include "commands.h"
#include "config.h"
#include "light_choice.h"
#include "scene.h"
#include "scene_loader.h"

namespace pathlab {

namespace {
struct Options {
  std::string scene;
  int grid = 64, rule = 8;
};

void run(const Options& o) {
  require_in_range("--grid", o.grid, 1, 4096);
  require_in_range("--rule", o.rule, 1, 64);
  const Scene scene(load_scene_desc(o.scene));
  const int width = o.grid;
  const int height = std::max(
      1, static_cast<int>(std::lround(static_cast<double>(o.grid) * scene.desc().height / scene.desc().width)));
  const experiments::ChoiceStudy s = experiments::study_light_choice(scene, width, height, o.rule);
  std::cout << "light choice on " << o.scene << ": " << scene.lights().size() << " lights, the first hits of a "
            << width << " x " << height << " grid of pixel centres (" << s.points << " lit, " << s.points_without
            << " lit by no light), each light's unshadowed contribution by a " << o.rule << " x " << o.rule
            << " rule\n\n";
  std::cout << "| selection | R - 1, mean over the points | total variance of the choice over power's | misses |\n"
               "|---|---|---|---|\n";
  double power = 0.0;
  for (const auto& row : s.rows)
    if (row.selection == "power") power = row.weighted_variance;
  for (const auto& row : s.rows) {
    char line[256];
    std::snprintf(line, sizeof line, "| %s | %.4g | %.4g | %llu |\n", row.selection.c_str(), row.mean_relative_variance,
                  power > 0.0 ? row.weighted_variance / power : 0.0, static_cast<unsigned long long>(row.misses));
    std::cout << line;
  }
  std::cout << "\nR = sum_l E_l^2 / p_l / (sum_l E_l)^2 at each point, 1 for the ideal choice p_l ~ E_l; the total "
               "variance sums (sum_l E_l)^2 (R - 1) over the points; a miss is a light with E_l > 0 and p_l = 0.\n";
}
}  // namespace

void add_light_choice_command(CLI::App& app) {
  auto o = std::make_shared<Options>();
  auto* cmd = app.add_subcommand("light-choice", "How well each light selection chooses, the choice alone (no render)");
  cmd->add_option("--scene", o->scene, "Scene file (JSON) whose lights are triangles and quads")->required();
  cmd->add_option("--grid", o->grid, "Pixels across the grid of first hits (default 64; rows from the scene's aspect)");
  cmd->add_option("--rule", o->rule, "Points per side of each light's midpoint rule (default 8)");
  cmd->callback([o] { run(*o); });
}

}  // namespace pathlab
