// The facts the scripts read instead of re-declaring them: the registered algorithms with their traits and
// default parameters, the samplers with their independence, the pixel groups of region means, the check's
// and the agreement test's defaults, and the runs.csv schema. `pathlab catalog --json` prints catalog_json();
// every experiment's manifest carries catalog_facts(), so a folder is read with the facts it was made with.
#pragma once

#include "config.h"

namespace pathlab::experiments {

// [{name, description, unbiased, samples_lights, light_tracing, required: {key: probe}, params: {...}}],
// params with every default filled in and a required key shown as "required".
json algorithms_json();
// [{name, description, independent, independent_pixels}]: independent = the samples of one pixel are
// independent; independent_pixels = different pixels' values are (SamplerIndependence).
json samplers_json();
// {renderer_version, algorithms, samplers, pixel_groups, check_defaults: {alpha, margin, min_spp, expectations,
// slope_margin}, agreement_defaults: {alpha, tolerance, tolerance_max}, defaults: {sampler,
// efficiency_baseline}, columns}: the defaults of check_config.h and of the plots, which the Python reads
// instead of repeating them. An algorithm's traits include its rung on the ladder (AlgorithmTraits::rung).
json catalog_json();
// catalog_json() less the algorithms' parameters and the columns (columns.json holds those).
json catalog_facts();
// The scene files of a folder, by name: [{name, path, width, height, purpose}]. A path that is no folder raises
// ConfigError "DIR: KEY: expected a folder of scene files"; a bad scene file, its own one-line error.
json scenes_json(const std::string& dir, const std::string& key);

}  // namespace pathlab::experiments
