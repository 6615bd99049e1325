// The timed renders of `pathlab bench` (timing.cpp).
#pragma once

#include "results.h"
#include "scene.h"

namespace pathlab::bench {

// Measures everything bench.md reports on the scene d at o's settings: the probes first, then the renders.
BenchResults measure(const BenchOptions& o, SceneDesc d);

}  // namespace pathlab::bench
