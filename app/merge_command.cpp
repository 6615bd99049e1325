// `pathlab merge`: assembles the shards of a sharded experiment into its CSV files.
#include <cstdlib>
#include <iostream>
#include <memory>

#include "commands.h"
#include "driver.h"

namespace pathlab {

void add_merge_command(CLI::App& app) {
  auto dir = std::make_shared<std::string>();
  auto* merge = app.add_subcommand(
      "merge", "Assemble the shards of a sharded experiment (--job, Slurm) into runs.csv, summary.csv, costs.csv");
  merge->add_option("dir", *dir, "Experiment output folder (with plan.json and shards/)")->required();
  merge->callback([dir] {
    const auto r = experiments::merge_shards(*dir);
    if (!r.complete) {
      std::string missing;
      for (std::size_t i = 0; i < r.missing_runs.size() && i < 20; ++i)
        missing += (i ? " " : "") + std::to_string(r.missing_runs[i]);
      if (r.missing_runs.size() > 20) missing += " ...";
      std::cerr << "pathlab merge: " << *dir << ": " << r.missing_runs.size() << " of " << r.runs_total
                << " run jobs have no current shard (jobs " << missing << "); runs.csv holds the other "
                << r.runs_merged << "\n";
      std::exit(1);
    }
    std::cout << "merge: " << r.runs_merged << " runs; runs.csv, summary.csv, costs.csv in " << *dir << "/\n";
  });
}

}  // namespace pathlab
