#include "integrator.h"

namespace pathlab {

namespace {
std::map<std::string, AlgorithmInfo>& table() {
  static std::map<std::string, AlgorithmInfo> entries;  // function-local: safe during static initialisation
  return entries;
}
}  // namespace

bool Registry::add(AlgorithmInfo info) {
  const std::string name = info.name;
  return table().emplace(name, std::move(info)).second;
}

const std::map<std::string, AlgorithmInfo>& Registry::entries() { return table(); }

std::vector<std::string> Registry::names() {
  std::vector<std::string> out;
  for (const auto& [name, info] : table()) out.push_back(name);
  return out;
}

const AlgorithmInfo& Registry::info(const std::string& name) { return table().at(name); }

std::unique_ptr<Integrator> Registry::create(const std::string& name, const json& params, const std::string& source,
                                             const std::string& where) {
  const auto it = table().find(name);
  if (it == table().end()) {
    std::string list;
    for (const auto& n : names()) list += (list.empty() ? "" : ", ") + n;
    throw ConfigError(source + ": " + where + "/algorithm: unknown algorithm \"" + name + "\" (registered: " + list +
                      ")");
  }
  const json p = params.is_null() ? json::object() : params;
  JsonReader r(p, source, where + "/params");
  auto integrator = it->second.make(r);
  r.finish();
  return integrator;
}

}  // namespace pathlab
