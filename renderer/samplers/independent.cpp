// # independent: uniform random numbers, independent across samples, dimensions, pixels and seeds
//
// No parameters. The default, and what references use: the per-pixel sample variance divided by N is the
// variance of the pixel's mean only for this sampler.
#include "independent.h"

namespace pathlab {

PATHLAB_REGISTER_SAMPLER(IndependentSampler, "independent", true,
                         "independent uniform values (pcg32, one stream per pixel, sample i at offset i 2^16)");

}  // namespace pathlab
