// One registry template for everything that registers itself by name (algorithms, samplers): a file
// defines its class and adds one Info record at static-initialisation time; the tools list, describe and
// build entries by name. Info has a `name` member, a `make(JsonReader&)` member that reads the entry's
// parameters, and a `static constexpr const char* kKind` ("algorithm", "sampler") that error messages and
// JSON paths use.
#pragma once

#include <map>
#include <string>
#include <utility>
#include <vector>

#include "config.h"

namespace pathlab {

template <typename Info>
class Registry {
 public:
  // False when the name is taken (the first registration stays).
  static bool add(Info info) {
    std::string name = info.name;
    return table().emplace(std::move(name), std::move(info)).second;
  }
  static const std::map<std::string, Info>& entries() { return table(); }
  static std::vector<std::string> names() {
    std::vector<std::string> out;
    for (const auto& entry : table()) out.push_back(entry.first);
    return out;
  }
  static const Info& info(const std::string& name) { return table().at(name); }  // the name must be registered

  // Reads `params` (null: none) with the entry's reader and returns what it makes. An unknown name raises
  // ConfigError "SOURCE: WHERE/KIND: unknown KIND "NAME" (registered: ...)", an unknown or out-of-range
  // parameter one naming WHERE/params/KEY.
  static auto make(const std::string& name, const json& params, const std::string& source,
                   const std::string& where = "") {
    const auto it = table().find(name);
    if (it == table().end()) {
      std::string list;
      for (const auto& n : names()) list += (list.empty() ? "" : ", ") + n;
      throw ConfigError(source + ": " + where + "/" + Info::kKind + ": unknown " + Info::kKind + " \"" + name +
                        "\" (registered: " + list + ")");
    }
    const json p = params.is_null() ? json::object() : params;  // the reader keeps a reference
    JsonReader r(p, source, where + "/params");
    auto made = it->second.make(r);
    r.finish();
    return made;
  }

 private:
  static std::map<std::string, Info>& table() {
    static std::map<std::string, Info> entries;  // function-local: safe during static initialisation
    return entries;
  }
};

}  // namespace pathlab
