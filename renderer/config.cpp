#include "config.h"

#include <fstream>
#include <sstream>

namespace pathlab {

namespace fs = std::filesystem;

void require_json_depth(const json& doc, const std::string& where, std::size_t max_depth) {
  if (!doc.is_structured()) return;
  // Depth-first over the containers, the stack holding the path: each frame is a container, how it is
  // reached from its parent (a key or an index) and the next child to visit.
  struct Frame {
    const json* node;
    json::const_iterator next;
    const std::string* key;  // null: reached by `index` (an array element, or the root)
    std::size_t index, next_index;
  };
  std::vector<Frame> stack;
  stack.push_back({&doc, doc.cbegin(), nullptr, 0, 0});
  while (!stack.empty()) {
    Frame& f = stack.back();
    if (f.next == f.node->cend()) {
      stack.pop_back();
      continue;
    }
    const json& child = *f.next;
    const std::string* key = f.node->is_object() ? &f.next.key() : nullptr;
    const std::size_t index = f.next_index++;
    ++f.next;
    if (!child.is_structured()) continue;
    if (stack.size() >= max_depth) {
      std::string path;
      for (std::size_t i = 1; i < stack.size(); ++i)
        path += "/" + (stack[i].key ? *stack[i].key : std::to_string(stack[i].index));
      path += "/" + (key ? *key : std::to_string(index));
      throw ConfigError(where + ": " + path + ": expected at most " + std::to_string(max_depth) +
                        " levels of nesting, got more");
    }
    stack.push_back({&child, child.cbegin(), key, index, 0});
  }
}

json load_json_file(const fs::path& file) {
  std::error_code ec;
  if (!fs::exists(file, ec)) throw ConfigError(file.string() + ": file not found");
  if (fs::is_directory(file, ec)) throw ConfigError(file.string() + ": expected a JSON file, got a directory");
  std::ifstream in(file, std::ios::binary);
  if (!in) throw ConfigError(file.string() + ": cannot open for reading");
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string text = ss.str();
  json doc;
  try {
    doc = json::parse(text, nullptr, true, /*ignore_comments=*/false);
  } catch (const json::parse_error& e) {
    // Turn the byte offset into line:column for the message.
    std::size_t line = 1, col = 1;
    for (std::size_t i = 0; i + 1 < e.byte && i < text.size(); ++i) {
      if (text[i] == '\n') {
        ++line;
        col = 1;
      } else {
        ++col;
      }
    }
    std::string what = e.what();
    const auto pos = what.find("syntax error");
    throw ConfigError(file.string() + ":" + std::to_string(line) + ":" + std::to_string(col) +
                      ": expected valid JSON, got a " + (pos == std::string::npos ? what : what.substr(pos)));
  } catch (const json::exception& e) {
    // Not a syntax error but still unreadable, e.g. a number literal that overflows a double (found by
    // the experiment fuzzer: tests/fuzz/corpus/experiment/crash-number-overflow.json).
    std::string what = e.what();
    const auto pos = what.find("] ");
    throw ConfigError(file.string() + ": expected valid JSON, got " +
                      (pos == std::string::npos ? what : what.substr(pos + 2)));
  }
  require_json_depth(doc, file.string());
  return doc;
}

void require_in_range(const std::string& option, std::int64_t value, std::int64_t lo, std::int64_t hi) {
  if (value < lo || value > hi)
    throw ConfigError(option + ": expected an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) +
                      "], got " + std::to_string(value));
}

std::string describe_value(const json& v) {
  if (v.is_object()) return "an object";
  if (v.is_null()) return "null";
  std::string s = v.dump();
  if (v.is_array()) return s.size() <= 40 ? s : "an array of " + std::to_string(v.size());
  if (s.size() > 40) s = s.substr(0, 37) + "...";
  return s;
}

JsonReader::JsonReader(const json& node, std::string file, std::string path)
    : m_node(node), m_file(std::move(file)), m_path(std::move(path)) {
  if (!m_node.is_object())
    throw ConfigError(m_file + ": " + (m_path.empty() ? "/" : m_path) + ": expected an object, got " +
                      describe_value(m_node));
}

void JsonReader::fail(const std::string& key, const std::string& expected) const {
  throw ConfigError(m_file + ": " + key_path(key) + ": " + expected);
}

void JsonReader::fail_value(const std::string& key, const std::string& expected) const {
  const std::string got = m_node.contains(key) ? describe_value(m_node.at(key)) : "nothing (the key is missing)";
  throw ConfigError(m_file + ": " + key_path(key) + ": expected " + expected + ", got " + got);
}

const json& JsonReader::raw(const std::string& key, const std::string& expected) {
  m_known.insert(key);
  if (!m_node.contains(key)) fail_value(key, expected);
  m_read.insert(key);
  return m_node.at(key);
}

double JsonReader::number(const std::string& key) {
  const json& v = raw(key, "a finite number");
  // Non-finite numbers cannot appear in strict JSON; "NaN" as a string is rejected here as a non-number.
  if (!v.is_number() || !std::isfinite(v.get<double>())) fail_value(key, "a finite number");
  return v.get<double>();
}
double JsonReader::number(const std::string& key, double fallback) { return has(key) ? number(key) : fallback; }

double JsonReader::positive(const std::string& key) {
  const double x = number(key);
  if (!(x > 0.0)) fail_value(key, "a positive number");
  return x;
}
double JsonReader::positive(const std::string& key, double fallback) { return has(key) ? positive(key) : fallback; }

double JsonReader::non_negative(const std::string& key, double fallback) {
  if (!has(key)) return fallback;
  const double x = number(key);
  if (!(x >= 0.0)) fail_value(key, "a number >= 0");
  return x;
}

double JsonReader::in_range(const std::string& key, double fallback, double lo, double hi, bool hi_open) {
  if (!has(key)) return fallback;
  const double x = number(key);
  if (x < lo || x > hi || (hi_open && x == hi)) {
    std::ostringstream os;
    os << "a number in [" << lo << ", " << hi << (hi_open ? ")" : "]");
    fail_value(key, os.str());
  }
  return x;
}

std::int64_t JsonReader::integer(const std::string& key, std::int64_t lo, std::int64_t hi) {
  const json& v = raw(key, "an integer");
  if (!v.is_number_integer()) fail_value(key, "an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
  const auto x = v.get<std::int64_t>();
  if (v.is_number_unsigned() && v.get<std::uint64_t>() > static_cast<std::uint64_t>(hi))
    fail_value(key, "an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
  if (x < lo || x > hi) fail_value(key, "an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
  return x;
}
std::int64_t JsonReader::integer(const std::string& key, std::int64_t fallback, std::int64_t lo, std::int64_t hi) {
  return has(key) ? integer(key, lo, hi) : fallback;
}

bool JsonReader::boolean(const std::string& key, bool fallback) {
  if (!has(key)) return fallback;
  const json& v = raw(key);
  if (!v.is_boolean()) fail_value(key, "true or false");
  return v.get<bool>();
}

std::string JsonReader::string(const std::string& key) {
  const json& v = raw(key, "a string");
  if (!v.is_string()) fail_value(key, "a string");
  return v.get<std::string>();
}
std::string JsonReader::string(const std::string& key, const std::string& fallback) {
  return has(key) ? string(key) : fallback;
}

std::string JsonReader::choice(const std::string& key, const std::string& fallback,
                               const std::vector<std::string>& options) {
  const std::string s = string(key, fallback);
  for (const auto& o : options)
    if (o == s) return s;
  std::string list;
  for (const auto& o : options) list += (list.empty() ? "" : " | ") + o;
  fail_value(key, "one of " + list);
}

Vec3 JsonReader::vec3_at(const json& v, const std::string& kp) const {
  auto bad = [&] {
    throw ConfigError(m_file + ": " + kp + ": expected an array of 3 finite numbers, got " + describe_value(v));
  };
  if (!v.is_array() || v.size() != 3) bad();
  Vec3 out;
  for (int i = 0; i < 3; ++i) {
    if (!v[i].is_number() || !std::isfinite(v[i].get<double>())) bad();
    const double x = v[i].get<double>();
    if (std::abs(x) > 1e30) bad();
    out[i] = static_cast<float>(x);
  }
  return out;
}

Vec3 JsonReader::vec3(const std::string& key) {
  return vec3_at(raw(key, "an array of 3 finite numbers"), key_path(key));
}

Color JsonReader::color(const std::string& key) {
  const json& v = raw(key);
  if (v.is_number()) {  // a grey value
    const double x = v.get<double>();
    if (!std::isfinite(x) || x < 0.0 || x > 1e30) fail_value(key, "a number >= 0 or an array of 3 numbers >= 0");
    return Color::Constant(static_cast<float>(x));
  }
  const Vec3 c = vec3_at(v, key_path(key));
  if ((c.array() < 0.0f).any()) fail_value(key, "an array of 3 numbers >= 0");
  return c.array();
}
Color JsonReader::color(const std::string& key, const Color& fallback) { return has(key) ? color(key) : fallback; }

Color JsonReader::unit_color(const std::string& key, const Color& fallback) {
  if (!has(key)) return fallback;
  const Color c = color(key);
  if ((c > 1.0f).any()) fail_value(key, "reflectances in [0, 1]");
  return c;
}

JsonReader JsonReader::object(const std::string& key) {
  const json& v = raw(key, "an object");
  if (!v.is_object()) fail_value(key, "an object");
  return JsonReader(v, m_file, key_path(key));
}

const json& JsonReader::array(const std::string& key) {
  const json& v = raw(key, "an array");
  if (!v.is_array()) fail_value(key, "an array");
  return v;
}

std::vector<JsonReader> JsonReader::object_array(const std::string& key) {
  const json& v = array(key);
  if (v.empty()) fail_value(key, "a non-empty array of objects");
  std::vector<JsonReader> out;
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (!v[i].is_object())
      throw ConfigError(m_file + ": " + key_path(key) + "/" + std::to_string(i) + ": expected an object, got " +
                        describe_value(v[i]));
    out.emplace_back(v[i], m_file, key_path(key) + "/" + std::to_string(i));
  }
  return out;
}

void JsonReader::finish() const {
  for (auto it = m_node.begin(); it != m_node.end(); ++it) {
    if (it.key() == "comment" || m_read.count(it.key())) continue;
    std::string known;
    for (const auto& k : m_known) known += (known.empty() ? "" : ", ") + k;
    throw ConfigError(m_file + ": " + key_path(it.key()) +
                      ": unknown key (expected one of: " + (known.empty() ? "no other keys" : known) + ")");
  }
}

json parse_overrides(const std::vector<std::string>& assignments, const std::string& option) {
  json out = json::object();
  for (const auto& a : assignments) {
    const auto eq = a.find('=');
    if (eq == std::string::npos || eq == 0) throw ConfigError(option + " " + a + ": expected key=value");
    const std::string key = a.substr(0, eq), value = a.substr(eq + 1);
    json v = json::parse(value, nullptr, false);
    if (!v.is_discarded()) require_json_depth(v, option + " " + key);
    out[key] = v.is_discarded() ? json(value) : v;
  }
  return out;
}

}  // namespace pathlab
