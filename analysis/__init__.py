"""pathlab's analysis: programs that read an experiment's result files and never render.

Each command is a module run as `python3 -m analysis.NAME ARGS` from the repository root (the `pathlab`
binary's plot, check, agreement, report and summarize subcommands hand over to it):
  check, agreement, plot, report, summarize   the subcommands' code;
  pairs, expectations, verdict                the check's pairs of runs, its tests, its model of a verdict;
  region_means, agreement_format              the agreement test's reader and formatters;
  results, stats, catalog                     the readers, the statistics, the facts the C++ owns;
  studies/                                    one-off studies a results README cites (error_share,
                                              reference_check, strategy_grid, variance_ratio, auto_threshold).
It never imports the pathlab module (which imports it): the facts come from `pathlab catalog --json`.
"""
