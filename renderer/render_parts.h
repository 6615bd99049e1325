// The parts of the render loop that render() (render.cpp) dispatches to, in files of their own: one call's
// samples over the tiles (render.cpp), the iterations of a learning algorithm (render_learning.cpp) and
// adaptive sampling (render_adaptive.cpp). Not for use outside renderer/.
#pragma once

#include <memory>

#include "render.h"

namespace pathlab::detail {

// One call's samples [st.first_sample, st.first_sample + st.spp) into `film`, with the pass that
// algorithm.prepare() builds for `setup` (returned, every tile's record merged into it; the seconds
// prepare() took in *prepare_seconds).
std::unique_ptr<RenderPass> render_samples(const Scene& scene, const Algorithm& algorithm, const RenderSettings& st,
                                           PassSetup setup, Film& film, RenderStats& total,
                                           double* prepare_seconds = nullptr);
// The iterations of a learning algorithm (render.h), each a call of render_samples.
void render_iterations(const Scene& scene, const Algorithm& algorithm, const RenderSettings& st, Film& film,
                       RenderStats& total);
// Adaptive sampling (adaptive.h), in calls of render_samples with per-pixel counts.
void render_adaptive(const Scene& scene, const Algorithm& algorithm, const RenderSettings& st, Film& film,
                     RenderStats& total);

}  // namespace pathlab::detail
