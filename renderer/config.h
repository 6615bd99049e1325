// Strict JSON reading shared by the scene loader, the algorithm parameters and the experiment driver.
// A JsonReader is a view of one JSON object that remembers which keys were read; finish() rejects the
// rest, so a typo fails loudly. Every error is one line: "FILE: /json/path: expected ..., got ...".
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <nlohmann/json.hpp>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "math.h"

namespace pathlab {

using json = nlohmann::json;

// Bad input: the message is the whole one-line diagnostic; the command line prints it and exits with 2.
class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// The deepest nesting a JSON document the program reads may have: the document is level 1, and each
// object or array inside another adds one. Real files use fewer than 10 levels; the bound keeps every
// later recursive walk of a document (copy, merge, dump, hash) far from the stack's limit.
inline constexpr std::size_t kMaxJsonDepth = 64;

// Raises ConfigError "WHERE: /json/path: expected at most 64 levels of nesting, got more" naming the
// first container nested deeper than max_depth. Iterative, so any document the parser returns can be
// checked (nlohmann's parser, a SAX state machine, and its destructor are iterative too).
void require_json_depth(const json& doc, const std::string& where, std::size_t max_depth = kMaxJsonDepth);

// Reads and parses a JSON file; a missing file, a directory, a syntax error or nesting deeper than
// kMaxJsonDepth raise ConfigError.
json load_json_file(const std::filesystem::path& file);

// A short rendering of a JSON value for error messages ("-1", "\"abc\"", "an array").
std::string describe_value(const json& v);

// A command-line option's range: raises ConfigError "OPTION: expected an integer in [LO, HI], got VALUE".
void require_in_range(const std::string& option, std::int64_t value, std::int64_t lo, std::int64_t hi);

// One row of a file format's key table (scene_keys(), experiment_keys()): the key or keys as Markdown (`name`,
// or a shape type's "shape `quad`"), what its value is, and its default ("" where the format's table has no
// default column). The table is the format's one description: `pathlab keys` prints it and docs/ quote it.
struct KeyDoc {
  const char* key;
  const char* value;
  const char* default_value = "";
};

class JsonReader {
 public:
  JsonReader(const json& node, std::string file, std::string path = "");

  const std::string& file() const { return m_file; }
  const std::string& path() const { return m_path; }
  std::string key_path(const std::string& key) const { return m_path + "/" + key; }
  bool has(const std::string& key) const {
    m_known.insert(key);
    return m_node.contains(key);
  }
  const json& raw(const std::string& key, const std::string& expected = "a value");  // marks the key read; must exist

  [[noreturn]] void fail(const std::string& key, const std::string& expected) const;
  [[noreturn]] void fail_value(const std::string& key, const std::string& expected) const;

  double number(const std::string& key);                   // required finite number
  double number(const std::string& key, double fallback);  // optional finite number
  double positive(const std::string& key);
  double positive(const std::string& key, double fallback);
  double non_negative(const std::string& key, double fallback);
  double in_range(const std::string& key, double fallback, double lo, double hi, bool hi_open = false);
  std::int64_t integer(const std::string& key, std::int64_t fallback, std::int64_t lo, std::int64_t hi);
  std::int64_t integer(const std::string& key, std::int64_t lo, std::int64_t hi);
  bool boolean(const std::string& key, bool fallback);
  std::string string(const std::string& key);
  std::string string(const std::string& key, const std::string& fallback);
  std::string choice(const std::string& key, const std::string& fallback, const std::vector<std::string>& options);
  Vec3 vec3(const std::string& key);
  // A point given as an element of an array read with array(); `key_path` names it in errors.
  Vec3 vec3_value(const json& v, const std::string& key_path) const { return vec3_at(v, key_path); }
  Color color(const std::string& key);  // finite, each channel >= 0
  Color color(const std::string& key, const Color& fallback);
  Color unit_color(const std::string& key, const Color& fallback);  // each channel in [0, 1]
  JsonReader object(const std::string& key);
  std::vector<JsonReader> object_array(const std::string& key);  // required, non-empty
  const json& array(const std::string& key);                     // required array

  // Rejects every key not read (the key "comment" is always allowed).
  void finish() const;

 private:
  Vec3 vec3_at(const json& v, const std::string& key_path) const;
  const json& m_node;
  std::string m_file, m_path;
  mutable std::set<std::string> m_read, m_known;  // keys consumed; keys asked about
};

// Parses "key=value" overrides (value as JSON when it parses, else as a string) into an object; `option`
// names them in errors (a value nested deeper than kMaxJsonDepth).
json parse_overrides(const std::vector<std::string>& assignments, const std::string& option = "--set");

}  // namespace pathlab
