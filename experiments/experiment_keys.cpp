// The experiment file's keys, as `pathlab keys experiment` prints them and docs/experiments.md quotes them: a
// table, read by no parser (experiment_config.cpp and check_config.cpp read the keys themselves).
#include "experiment_config.h"

namespace pathlab::experiments {

std::span<const KeyDoc> experiment_keys() {
  static const KeyDoc keys[] = {
      {"`name`", "the experiment's name (the output folder's default name)", "the file's name without `.json`"},
      {"`scenes`", "scene files, relative to the experiment file", "required"},
      {"`algorithms`",
       "algorithm names, or `{\"algorithm\", \"params\", \"label\", \"adaptive\"}`; `adaptive`: `{\"mode\", "
       "\"threshold\", \"min_spp\", \"step\"}` (docs/adaptive.md; equal-spp only, `spp` the maximum)",
       "required"},
      {"`samplers`",
       "sampler names, or `{\"sampler\", \"params\"}`: every algorithm runs with each, labelled `<label>+<sampler>` "
       "unless the list is the default",
       "`[\"independent\"]`"},
      {"`mode`",
       "`equal-spp` with `spp` (increasing integers), or `equal-time` with `time_budgets` (seconds): each label then "
       "renders progressively until its budget is spent and reports the spp reached; passes double the samples while "
       "the doubled count is predicted to fit at the rate measured so far, then one pass takes what fits in the rest, "
       "so a run at a steady rate ends within 1/16 of its budget; or `time-to-error` with `targets` (decreasing relMSE "
       "values) and `max_seconds` (600 by default): a run per target and trial renders passes of an eighth of its "
       "samples so far (1 at first) until its image's relMSE against the reference is at most the target, or until "
       "`max_seconds` of rendering, and reports the spp and the time it took (`reached` 0 where it stopped at "
       "`max_seconds`)",
       "`equal-spp`"},
      {"`trials`", "independent trials per point, each with its own seed", "3"},
      {"`resolution`", "`[w, h]`, or a height keeping each scene's aspect", "the scene's"},
      {"`crop`", "per scene name, `[x0, x1, y0, y1]` fractions", "none"},
      {"`spp_scale`",
       "per scene name, an integer k in [1, 1024]: that scene renders k times every swept spp (equal-spp mode only), "
       "for a scene that needs more samples to reach the resolution the experiment is for. Its points keep their "
       "seeds; its runs.csv rows carry the spp rendered",
       "1"},
      {"`regions`",
       "per scene name, an object with `name`, `window` (`[x0, x1, y0, y1]`, fractions of the rendered film) and an "
       "optional `comment`: that window is also measured on its own (`region_*` columns; `check`'s `region_mse`)",
       "none"},
      {"`pixel_filter`",
       "`box` (jittered over the pixel) or `point` (camera rays through the pixel centres, so errors are "
       "light-transport noise only)",
       "`box`"},
      {"`reference`",
       "`{\"algorithm\", \"params\", \"spp\", \"seed\"}` (an algorithm with independent samples); `{\"analytic\": "
       "value}`; `\"use_analytic\": false` renders even where the scene has `analytic_radiance`; `\"second_seed\": S` "
       "also renders a second reference of seed S and compares the two (`check` prints it: z = sum (R1 - R2)^2 / sum "
       "(V1 + V2), 1 in expectation, agreeing within 3 standard errors)",
       "v1.1"},
      {"`seed`", "the experiment's seed, from which every trial's seed is hashed", "0"},
      {"`threads`", "render threads (0: all)", "0"},
      {"`write_images`", "write each run's EXR and squared-error EXR under `images/` (the report shows them)", "false"},
      {"`allow_noisy_reference`", "accept a reference below 16 x the largest spp", "false"},
      {"`check`", "the regression check's settings (below): `alpha`, `min_spp`, `margin`, `expectations`",
       "the defaults"},
      {"`agreement`",
       "`{\"alpha\", \"tolerance\", \"exclude\"}`: also record each run's region means in `region_means.csv`, "
       "tested by `pathlab agreement` (below)",
       "none"},
  };
  return keys;
}

}  // namespace pathlab::experiments
