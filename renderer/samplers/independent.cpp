// # independent: uniform random numbers, independent across samples, dimensions, pixels and seeds
//
// No parameters. The default, and what references use: the per-pixel sample variance divided by N is the
// variance of the pixel's mean only for this sampler.
#include "independent.h"

namespace pathlab {

PATHLAB_REGISTER_SAMPLER(
    IndependentSampler, "independent", kIidSamples,
    "independent uniform values: a counter-based hash of (seed, pixel, sample, dimension) (splitmix64)");

}  // namespace pathlab
