"""One-off studies behind a results README, each run as `python3 -m analysis.studies.NAME ARGS` from the
repository root; they read result files and images, as the subcommands do."""
