#include "../sampler.h"

namespace pathlab {

json SamplerSpec::describe() const { return {{"sampler", name}, {"params", params}}; }

void validate_sampler(const SamplerSpec& spec, const std::string& source, const std::string& where) {
  Samplers::make(spec.name, spec.params, source, where);
}

std::unique_ptr<Sampler> create_sampler(const SamplerSpec& spec, const SamplerSetup& setup) {
  return Samplers::make(spec.name, spec.params, "sampler")(setup);
}

}  // namespace pathlab
