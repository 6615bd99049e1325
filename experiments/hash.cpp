#include "hash.h"

#include <cstdint>
#include <fstream>
#include <iomanip>
#include <sstream>

#include "scene_loader.h"

namespace pathlab::experiments {

namespace fs = std::filesystem;

namespace {
struct Fnv128 {
  // Two independent 64-bit FNV-1a lanes (different offset bases) make a 128-bit key.
  std::uint64_t a = 0xcbf29ce484222325ULL, b = 0x84222325cbf29ce4ULL;
  void update(const char* data, std::size_t n) {
    for (std::size_t i = 0; i < n; ++i) {
      const auto c = static_cast<unsigned char>(data[i]);
      a = (a ^ c) * 0x100000001b3ULL;
      b = (b ^ c) * 0x100000001b3ULL;
      b ^= b >> 29;
    }
  }
  std::string hex() const {
    std::ostringstream os;
    os << std::hex << std::setfill('0') << std::setw(16) << a << std::setw(16) << b;
    return os.str();
  }
};

}  // namespace

void drop_free_text(json& node) {
  if (node.is_object()) {
    node.erase("comment");
    for (auto& [key, value] : node.items()) drop_free_text(value);
  } else if (node.is_array()) {
    for (auto& value : node) drop_free_text(value);
  }
}

std::string hash_text(const std::string& text) {
  Fnv128 h;
  h.update(text.data(), text.size());
  return h.hex();
}

std::string scene_content_hash(const fs::path& scene_file) {
  std::vector<fs::path> objs;
  for (const auto& f : scene_dependencies(scene_file))
    if (f.extension() != ".json") objs.push_back(f);
  json scene = load_scene_json(scene_file);
  drop_free_text(scene);  // and the top-level "purpose"
  if (scene.is_object()) scene.erase("purpose");
  return hash_text(scene.dump() + hash_files(objs));
}

std::string hash_files(const std::vector<fs::path>& files) {
  Fnv128 h;
  for (const auto& f : files) {
    std::ifstream in(f, std::ios::binary);
    std::stringstream ss;
    ss << in.rdbuf();
    const std::string s = ss.str();
    const std::string len = std::to_string(s.size()) + ":";
    h.update(len.data(), len.size());
    h.update(s.data(), s.size());
  }
  return h.hex();
}

std::string file_checksum(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) return "";
  Fnv128 h;
  std::vector<char> block(1 << 16);
  while (in) {
    in.read(block.data(), static_cast<std::streamsize>(block.size()));
    h.update(block.data(), static_cast<std::size_t>(in.gcount()));
  }
  return in.eof() ? h.hex() : "";
}

json file_record(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) return nullptr;
  std::uint32_t table[256];
  for (std::uint32_t n = 0; n < 256; ++n) {
    std::uint32_t c = n;
    for (int k = 0; k < 8; ++k) c = (c & 1u) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
    table[n] = c;
  }
  std::uint32_t crc = 0xFFFFFFFFu;
  std::uint64_t bytes = 0;
  std::vector<char> block(1 << 16);
  while (in) {
    in.read(block.data(), static_cast<std::streamsize>(block.size()));
    const auto got = static_cast<std::size_t>(in.gcount());
    for (std::size_t i = 0; i < got; ++i)
      crc = table[(crc ^ static_cast<unsigned char>(block[i])) & 0xFFu] ^ (crc >> 8);
    bytes += got;
  }
  if (!in.eof()) return nullptr;
  std::ostringstream hex;
  hex << std::hex << std::setfill('0') << std::setw(8) << (crc ^ 0xFFFFFFFFu);
  return {{"bytes", bytes}, {"crc32", hex.str()}};
}

}  // namespace pathlab::experiments
