// The JSON scene format (configs/scenes/*.json), read strictly: its keys are scene_keys() below, which
// `pathlab keys scene` prints and docs/scenes.md quotes.
#pragma once

#include <filesystem>
#include <span>

#include "config.h"
#include "scene.h"

namespace pathlab {

// The scene format's keys, one row each, in the order docs/scenes.md gives them.
std::span<const KeyDoc> scene_keys();

// A crop window [x0, x1, y0, y1] (fractions of the image, y downwards), validated.
std::array<float, 4> read_crop(const json& v, const std::string& file, const std::string& key_path);

// Parses and validates a scene file; every problem raises ConfigError naming the file and JSON path.
SceneDesc load_scene_desc(const std::filesystem::path& file);
// A scene file's JSON with its "extends" chain resolved (one document without "extends"); the relative
// OBJ paths of extended files are made relative to `file`'s folder. The second form resolves parsed JSON
// as if it were read from `file`.
json load_scene_json(const std::filesystem::path& file);
json resolve_scene_json(const json& root, const std::filesystem::path& file);
// The same from parsed JSON; `file` names the source in messages and anchors relative OBJ paths.
SceneDesc parse_scene_desc(const json& root, const std::filesystem::path& file);

// The files a scene's content depends on (the scene, the scenes it extends and every OBJ it includes), for
// cache keys.
std::vector<std::filesystem::path> scene_dependencies(const std::filesystem::path& file);

}  // namespace pathlab
