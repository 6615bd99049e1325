// The algorithm interface and its registry. Each version lives in one file under integrators/, reads its
// Params from JSON (parse), is constructed from them (construct), and registers itself with one line.
#pragma once

#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "config.h"
#include "rng.h"
#include "scene.h"
#include "stats.h"

namespace pathlab {

class Integrator {
 public:
  virtual ~Integrator() = default;
  // One sample of the radiance arriving along a camera ray (the ray is not yet traced).
  virtual Color radiance(const Ray& camera_ray, const Scene& scene, Sampler& sampler, PathCounters& counters) const = 0;
  // The effective parameters, echoed into every result's metadata.
  virtual json describe() const = 0;
};

struct AlgorithmInfo {
  std::string name;
  std::string description;  // one line
  std::function<std::unique_ptr<Integrator>(JsonReader&)> make;  // reads the Params; the caller calls finish()
};

class Registry {
 public:
  static bool add(AlgorithmInfo info);
  static const std::map<std::string, AlgorithmInfo>& entries();
  static std::vector<std::string> names();
  // Builds a version from its parameters; unknown names and parameters raise ConfigError naming `source`
  // and the JSON path `where` (e.g. "/algorithms/2").
  static std::unique_ptr<Integrator> create(const std::string& name, const json& params, const std::string& source,
                                            const std::string& where = "");
};

// Self-registration, one line at the end of an integrator file:
//   PATHLAB_REGISTER_ALGORITHM(V11Shared, "v1.1", "one-line description");
template <typename T>
std::unique_ptr<Integrator> make_integrator(JsonReader& r) {
  return std::make_unique<T>(T::Params::read(r));
}
#define PATHLAB_REGISTER_ALGORITHM(Type, name, description) \
  static const bool registered_##Type = ::pathlab::Registry::add({name, description, &::pathlab::make_integrator<Type>})

}  // namespace pathlab
