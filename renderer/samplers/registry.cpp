#include "../sampler.h"

namespace pathlab {

namespace {
std::map<std::string, SamplerInfo>& table() {
  static std::map<std::string, SamplerInfo> entries;  // function-local: safe during static initialisation
  return entries;
}
}  // namespace

json SamplerSpec::describe() const { return {{"sampler", name}, {"params", params}}; }

bool SamplerRegistry::add(SamplerInfo info) {
  const std::string name = info.name;
  return table().emplace(name, std::move(info)).second;
}

const std::map<std::string, SamplerInfo>& SamplerRegistry::entries() { return table(); }

std::vector<std::string> SamplerRegistry::names() {
  std::vector<std::string> out;
  for (const auto& [name, info] : table()) out.push_back(name);
  return out;
}

const SamplerInfo& SamplerRegistry::info(const std::string& name) { return table().at(name); }

void SamplerRegistry::validate(const SamplerSpec& spec, const std::string& source, const std::string& where) {
  const auto it = table().find(spec.name);
  if (it == table().end()) {
    std::string list;
    for (const auto& n : names()) list += (list.empty() ? "" : ", ") + n;
    throw ConfigError(source + ": " + where + "/sampler: unknown sampler \"" + spec.name + "\" (registered: " + list +
                      ")");
  }
  const json params = spec.params.is_null() ? json::object() : spec.params;  // the reader keeps a reference
  JsonReader r(params, source, where + "/params");
  it->second.make(r);
  r.finish();
}

std::unique_ptr<Sampler> SamplerRegistry::create(const SamplerSpec& spec, const SamplerSetup& setup) {
  validate(spec, "sampler");
  const json params = spec.params.is_null() ? json::object() : spec.params;
  JsonReader r(params, "sampler");
  return table().at(spec.name).make(r)(setup);
}

}  // namespace pathlab
