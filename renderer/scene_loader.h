// The JSON scene format (configs/scenes/*.json), read strictly: documented in docs/scenes.md.
//   camera      {position, look_at | direction, up = [0,1,0], fov_y | focal_length + film_size}
//   film        {width, height, crop = [x0, x1, y0, y1] fractions (pbrt's cropwindow)}
//   materials   {name: {type: diffuse, albedo} | {type: glossy, diffuse, specular, exponent | roughness}
//                     | {type: mirror, reflectance}}
//   shapes      [{type: quad, vertices: 4 points} | {type: triangles, vertices, indices}
//                | {type: obj, file, scale, translate} | {type: sphere, center, radius};
//                each with material, optional emission [r,g,b] and name]
//   background  [r,g,b] constant radiance of escaping rays (default black)
//   analytic_radiance  [r,g,b] the exact value of every pixel, for analytic scenes (the furnace)
//   purpose, comment   free text; purpose is the one line `pathlab scenes` prints
//   extends     a scene file (relative to this one) that this file overrides:
//                 shapes merge by name: an entry whose name is a shape of the extended scene patches it
//                 in place, as below ({name, remove: true} deletes it); any other entry is appended;
//                 every other key is a JSON merge patch (RFC 7386): objects merge key by key, this file
//                 winning, null deletes a key, any other value (arrays included) replaces the old one.
#pragma once

#include <filesystem>

#include "config.h"
#include "scene.h"

namespace pathlab {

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
