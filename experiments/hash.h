// The content hashes that key the plan's jobs and the reference cache: 128-bit FNV-1a, as 32 hex digits.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "config.h"

namespace pathlab::experiments {

std::string hash_text(const std::string& text);
// Of the files' bytes, each prefixed by its length.
std::string hash_files(const std::vector<std::filesystem::path>& files);
// A file's content checksum: the hash of its bytes, read in blocks, or "" when it cannot be read. Each
// FNV-1a step is a bijection of the state for a fixed byte and injective in the byte, so files that
// differ in one byte always differ in checksum.
std::string file_checksum(const std::filesystem::path& file);

// What a manifest records of a file the analysis reads: {"bytes", "crc32"} (CRC-32 of IEEE 802.3, as zlib's
// crc32 and Python's zlib.crc32 compute it, 8 hex digits), or null when the file cannot be read. It detects
// damage and hand edits, not tampering.
json file_record(const std::filesystem::path& file);
// What a scene renders from: its JSON with the "extends" chain resolved (so formatting and the split into
// files do not matter), without its free text (every "comment" and the top-level "purpose", which no reader
// renders from), and the bytes of every OBJ it includes.
std::string scene_content_hash(const std::filesystem::path& scene_file);
// Removes every "comment" member, at any depth: the free text that JsonReader skips and no hash or
// registration holds.
void drop_free_text(json& node);

}  // namespace pathlab::experiments
