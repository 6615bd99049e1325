// Aggregation of runs.csv: summary.csv (per scene, label and spp or budget: mean and 95% CI over trials
// of every metric) and costs.csv (per scene and label: rays per sample by kind, rays per bounce, path
// length, throughput). Also used by tests on hand-made tables.
#pragma once

#include "csv.h"

namespace pathlab::experiments {

Table summarise_runs(const Table& runs);
Table cost_table(const Table& runs);

}  // namespace pathlab::experiments
