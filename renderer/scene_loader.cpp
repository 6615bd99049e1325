#include "scene_loader.h"

#include <tiny_obj_loader.h>

#include <algorithm>
#include <map>

#include "config.h"

namespace pathlab {

namespace fs = std::filesystem;

namespace {

Camera read_camera(JsonReader r) {
  const Vec3 position = r.vec3("position");
  Vec3 target;
  if (r.has("look_at") == r.has("direction"))
    r.fail("look_at", "expected exactly one of \"look_at\" and \"direction\"");
  if (r.has("look_at")) {
    target = r.vec3("look_at");
    if (!((target - position).norm() > 0.0f)) r.fail_value("look_at", "a point different from the position");
  } else {
    const Vec3 d = r.vec3("direction");
    if (!(d.norm() > 0.0f)) r.fail_value("direction", "a non-zero vector");
    target = position + d.normalized();
  }
  const Vec3 up = r.has("up") ? r.vec3("up") : Vec3::UnitY();
  if (!((target - position).normalized().cross(up).norm() > 1e-6f * up.norm()))
    r.fail_value("up", "a vector not parallel to the view direction");
  double fov;
  if (r.has("fov_y")) {
    fov = r.number("fov_y");
    if (!(fov > 0.0 && fov < 180.0)) r.fail_value("fov_y", "a vertical field of view in degrees, in (0, 180)");
  } else {
    // Focal length and film height in the same unit (the Cornell data: 35 mm lens, 25 mm film).
    const double f = r.positive("focal_length");
    double film;
    const json& fs_v = r.raw("film_size");
    if (fs_v.is_array() && fs_v.size() == 2 && fs_v[1].is_number())
      film = fs_v[1].get<double>();
    else if (fs_v.is_number())
      film = fs_v.get<double>();
    else
      r.fail_value("film_size", "a number or [width, height]");
    if (!(film > 0.0) || !std::isfinite(film)) r.fail_value("film_size", "a positive film size");
    fov = 2.0 * std::atan(0.5 * film / f) * 180.0 / M_PI;
  }
  r.finish();
  return Camera(position, target, up, static_cast<float>(fov));
}

Material read_material(JsonReader r) {
  const std::string type = r.choice("type", "", {"diffuse", "glossy", "mirror"});
  Material m;
  if (type == "diffuse") {
    m = Material::diffuse(r.unit_color("albedo", Color::Constant(0.5f)));
  } else if (type == "mirror") {
    m = Material::mirror(r.unit_color("reflectance", Color::Constant(1.0f)));
  } else {
    const Color kd = r.unit_color("diffuse", Color::Zero());
    const Color ks = r.unit_color("specular", Color::Constant(1.0f) - kd);
    if (((kd + ks) > 1.0f + 1e-6f).any())
      r.fail_value("specular", "diffuse + specular <= 1 per channel (energy conservation)");
    double n;
    if (r.has("roughness")) {
      // Beckmann alpha to Phong exponent, n = 2 / alpha^2 - 2 (Walter et al. 2007).
      const double alpha = r.in_range("roughness", 0.1, 1e-4, 1.0);
      if (r.has("exponent")) r.fail("exponent", "expected only one of \"exponent\" and \"roughness\"");
      n = std::max(0.0, 2.0 / (alpha * alpha) - 2.0);
    } else {
      n = r.in_range("exponent", 100.0, 0.0, 1e7);
    }
    m = Material::glossy(kd, ks, n);
  }
  r.finish();
  return m;
}

void load_obj(JsonReader& r, const fs::path& base, ShapeDesc& s) {
  const fs::path file = base / r.string("file");
  std::error_code ec;
  if (!fs::exists(file, ec)) r.fail_value("file", "an existing OBJ file (" + file.string() + " not found)");
  if (fs::is_directory(file, ec)) r.fail_value("file", "an OBJ file, not a directory");
  tinyobj::ObjReader obj;
  tinyobj::ObjReaderConfig cfg;
  cfg.triangulate = true;
  if (!obj.ParseFromFile(file.string(), cfg)) r.fail_value("file", "a valid OBJ file (" + obj.Error() + ")");
  const double scale = r.positive("scale", 1.0);
  const Vec3 translate = r.has("translate") ? r.vec3("translate") : Vec3::Zero();
  for (std::size_t i = 0; i + 2 < obj.GetAttrib().vertices.size(); i += 3) {
    const auto& v = obj.GetAttrib().vertices;
    s.positions.push_back(Vec3(v[i], v[i + 1], v[i + 2]) * static_cast<float>(scale) + translate);
  }
  for (const auto& shape : obj.GetShapes())
    for (const auto& idx : shape.mesh.indices) {
      if (idx.vertex_index < 0 || static_cast<std::size_t>(idx.vertex_index) >= s.positions.size())
        r.fail_value("file", "an OBJ file with valid vertex indices");
      s.indices.push_back(static_cast<std::uint32_t>(idx.vertex_index));
    }
  if (s.indices.empty()) r.fail_value("file", "an OBJ file with at least one face");
}

// Shape coordinates (and a sphere's radius) of at most this magnitude keep every float quantity the scene
// derives from its geometry finite: a triangle's area is half the norm of an edge cross product, whose
// squared norm, up to 3 (2 (2 x 1e9)^2)^2 = 1.9e38 here, overflows float past 3.4e38.
constexpr float kMaxCoordinate = 1e9f;
const char* const kCoordinateBound = "coordinates of magnitude at most 1e9";

void check_extent(const JsonReader& r, const std::string& type, const ShapeDesc& s, const json* vertices) {
  if (type == "sphere") {
    if (!(s.center.cwiseAbs().maxCoeff() <= kMaxCoordinate)) r.fail_value("center", kCoordinateBound);
    if (!(s.radius <= kMaxCoordinate)) r.fail_value("radius", "a radius of at most 1e9");
    return;
  }
  for (std::size_t k = 0; k < s.positions.size(); ++k) {
    if (s.positions[k].cwiseAbs().maxCoeff() <= kMaxCoordinate) continue;
    if (!vertices)
      r.fail_value("file", std::string("an OBJ file whose vertices, scaled and translated, have ") + kCoordinateBound);
    throw ConfigError(r.file() + ": " + r.key_path("vertices") + "/" + std::to_string(k) + ": expected " +
                      kCoordinateBound + ", got " + describe_value((*vertices)[k]));
  }
}

ShapeDesc read_shape(JsonReader r, const std::map<std::string, std::uint32_t>& materials, const fs::path& base) {
  ShapeDesc s;
  const std::string type = r.choice("type", "", {"quad", "triangles", "obj", "sphere"});
  s.name = r.string("name", type);
  const std::string mat = r.string("material");
  const auto it = materials.find(mat);
  if (it == materials.end()) r.fail_value("material", "the name of a material defined under /materials");
  s.material = it->second;
  s.emission = r.color("emission", Color::Zero());
  if (type == "sphere") {
    s.kind = ShapeDesc::Kind::Sphere;
    s.center = r.vec3("center");
    s.radius = static_cast<float>(r.positive("radius"));
  } else if (type == "quad") {
    const json& v = r.array("vertices");
    if (v.size() != 4) r.fail_value("vertices", "an array of 4 points");
    for (std::size_t k = 0; k < 4; ++k)
      s.positions.push_back(r.vec3_value(v[k], r.key_path("vertices") + "/" + std::to_string(k)));
    s.indices = {0, 1, 2, 0, 2, 3};
    s.quad = true;
  } else if (type == "triangles") {
    const json& v = r.array("vertices");
    const json& idx = r.array("indices");
    if (v.size() < 3) r.fail_value("vertices", "an array of at least 3 points");
    if (idx.empty()) r.fail_value("indices", "a non-empty array of [i, j, k] triples");
    for (std::size_t k = 0; k < v.size(); ++k)
      s.positions.push_back(r.vec3_value(v[k], r.key_path("vertices") + "/" + std::to_string(k)));
    for (std::size_t k = 0; k < idx.size(); ++k) {
      const json& t = idx[k];
      bool ok = t.is_array() && t.size() == 3;
      for (std::size_t c = 0; ok && c < 3; ++c)
        ok = t[c].is_number_unsigned() && t[c].get<std::uint64_t>() < s.positions.size();
      if (!ok)
        throw ConfigError(r.file() + ": " + r.key_path("indices") + "/" + std::to_string(k) +
                          ": expected 3 vertex indices below " + std::to_string(s.positions.size()) + ", got " +
                          describe_value(t));
      for (std::size_t c = 0; c < 3; ++c) s.indices.push_back(t[c].get<std::uint32_t>());
    }
  } else {
    load_obj(r, base, s);
  }
  check_extent(r, type, s, type == "quad" || type == "triangles" ? &r.array("vertices") : nullptr);
  // An emitter is sampled by its area or its solid angle: both triangles must span one. (A quad that
  // only reflects may be degenerate: Embree skips its empty triangles.)
  if (type == "quad" && s.emission.maxCoeff() > 0.0f) {
    const Vec3 &p0 = s.positions[0], &p1 = s.positions[1], &p2 = s.positions[2], &p3 = s.positions[3];
    const float scale = std::max({(p1 - p0).norm(), (p2 - p0).norm(), (p3 - p0).norm()});
    const float eps = 1e-6f * scale * scale;
    if (!((p1 - p0).cross(p2 - p0).norm() > eps) || !((p2 - p0).cross(p3 - p0).norm() > eps))
      r.fail_value("vertices",
                   "the 4 corners of an emitting quad (\"" + s.name + "\") with non-zero area and no three collinear");
  }
  r.finish();
  return s;
}

}  // namespace

std::array<float, 4> read_crop(const json& v, const std::string& file, const std::string& key_path) {
  bool ok = v.is_array() && v.size() == 4;
  for (std::size_t i = 0; ok && i < 4; ++i)
    ok = v[i].is_number() && v[i].get<double>() >= 0.0 && v[i].get<double>() <= 1.0;
  ok = ok && v[0].get<double>() < v[1].get<double>() && v[2].get<double>() < v[3].get<double>();
  if (!ok)
    throw ConfigError(
        file + ": " + key_path +
        ": expected [x0, x1, y0, y1] fractions of the image with 0 <= x0 < x1 <= 1 and 0 <= y0 < y1 <= 1, got " +
        describe_value(v));
  return {v[0].get<float>(), v[1].get<float>(), v[2].get<float>(), v[3].get<float>()};
}

namespace {

constexpr int kMaxExtendsDepth = 16;

// Shapes merge by name; `file` and the JSON path name the overriding entry in messages.
void merge_shapes(json& base, const json& over, const std::string& file) {
  if (!over.is_array()) throw ConfigError(file + ": /shapes: expected an array of shapes, got " + describe_value(over));
  if (!base.is_array()) base = json::array();
  for (std::size_t i = 0; i < over.size(); ++i) {
    const json& entry = over[i];
    const std::string where = file + ": /shapes/" + std::to_string(i);
    if (!entry.is_object()) throw ConfigError(where + ": expected a shape object, got " + describe_value(entry));
    const bool remove = entry.contains("remove");
    if (remove && !(entry["remove"].is_boolean() && entry["remove"].get<bool>()))
      throw ConfigError(where + "/remove: expected true, got " + describe_value(entry["remove"]));
    std::vector<std::size_t> matches;
    if (entry.contains("name") && entry["name"].is_string())
      for (std::size_t j = 0; j < base.size(); ++j)
        if (base[j].is_object() && base[j].value("name", json()) == entry["name"]) matches.push_back(j);
    if (matches.size() > 1)
      throw ConfigError(where + "/name: the extended scene has " + std::to_string(matches.size()) + " shapes named " +
                        entry["name"].dump() + "; expected a unique name to override");
    if (remove) {
      if (matches.empty() || entry.size() != 2)
        throw ConfigError(where + ": expected {\"name\": a shape of the extended scene, \"remove\": true}");
      base.erase(base.begin() + static_cast<std::ptrdiff_t>(matches[0]));
    } else if (!matches.empty()) {
      base[matches[0]].merge_patch(entry);  // RFC 7386, like the other keys
    } else {
      base.push_back(entry);
    }
  }
}

// An OBJ path of `from_dir`'s file, made valid from `to_dir`.
void rebase_obj_paths(json& root, const fs::path& from_dir, const fs::path& to_dir) {
  if (!root.contains("shapes") || !root["shapes"].is_array() || from_dir == to_dir) return;
  for (auto& shape : root["shapes"])
    if (shape.is_object() && shape.value("type", "") == "obj" && shape.contains("file") && shape["file"].is_string()) {
      const fs::path f = shape["file"].get<std::string>();
      if (f.is_relative()) shape["file"] = (from_dir / f).lexically_normal().lexically_relative(to_dir).string();
    }
}

json resolve(const json& root, const fs::path& file, std::vector<fs::path>& chain) {
  if (!root.is_object() || !root.contains("extends")) return root;
  const std::string where = file.string() + ": /extends";
  const json& ext = root["extends"];
  if (!ext.is_string() || ext.get<std::string>().empty())
    throw ConfigError(where + ": expected the file name of a scene to extend, got " + describe_value(ext));
  const fs::path base_file = (file.parent_path() / ext.get<std::string>()).lexically_normal();
  std::error_code ec;
  if (!fs::is_regular_file(base_file, ec))
    throw ConfigError(where + ": expected an existing scene file, " + base_file.string() + " is not one");
  const fs::path canonical = fs::weakly_canonical(base_file, ec);
  for (const auto& f : chain)
    if (f == canonical)
      throw ConfigError(where + ": " + base_file.string() + " extends, directly or not, " + file.string() +
                        " (a cycle)");
  if (chain.size() >= kMaxExtendsDepth)
    throw ConfigError(where + ": more than " + std::to_string(kMaxExtendsDepth) + " scenes extend one another");
  chain.push_back(canonical);
  json merged = resolve(load_json_file(base_file), base_file, chain);
  if (!merged.is_object()) throw ConfigError(base_file.string() + ": expected a JSON object (a scene)");
  rebase_obj_paths(merged, base_file.parent_path(), file.parent_path());
  json patch = root;
  patch.erase("extends");
  if (patch.contains("shapes")) {
    merge_shapes(merged["shapes"], patch["shapes"], file.string());
    patch.erase("shapes");
  }
  merged.merge_patch(patch);  // RFC 7386
  return merged;
}

// The scene files of an "extends" chain, the file itself first.
std::vector<fs::path> extends_chain(const fs::path& file) {
  std::vector<fs::path> out{file};
  json root = load_json_file(file);
  while (root.is_object() && root.contains("extends") && root["extends"].is_string() &&
         out.size() <= kMaxExtendsDepth) {
    out.push_back((out.back().parent_path() / root["extends"].get<std::string>()).lexically_normal());
    root = load_json_file(out.back());
  }
  return out;
}

}  // namespace

json resolve_scene_json(const json& root, const fs::path& file) {
  require_json_depth(root, file.string());  // before the copies and merges of resolve()
  std::error_code ec;
  std::vector<fs::path> chain{fs::weakly_canonical(file, ec)};
  return resolve(root, file, chain);
}

std::span<const KeyDoc> scene_keys() {
  static const KeyDoc keys[] = {
      {"`purpose`, `comment`",
       "one line for `pathlab scenes`; free text (a `comment` may stand in any object; neither is part of what the "
       "scene renders from, so editing them invalidates no reference)"},
      {"`camera`",
       "`position`, and `look_at` or `direction`; `up` (default `[0, 1, 0]`); `fov_y` in degrees, or `focal_length` "
       "with `film_size`"},
      {"`film`", "`width`, `height` (default: the width), `crop` `[x0, x1, y0, y1]` fractions (pbrt's cropwindow)"},
      {"`materials`",
       "name to `{\"type\": \"diffuse\", \"albedo\"}`, `{\"type\": \"glossy\", \"diffuse\", \"specular\", "
       "\"exponent\" or \"roughness\"}` (normalised modified Phong, or Beckmann roughness) or `{\"type\": \"mirror\", "
       "\"reflectance\"}`"},
      {"`shapes`",
       "a list; each has a `type`, a `material`, an optional `name` and an optional `emission` `[r, g, b]` "
       "(one-sided, along the normal); coordinates (after an OBJ's `scale` and `translate`) and radii are at most 1e9 "
       "in magnitude, so that areas stay finite in single precision"},
      {"shape `quad`",
       "`vertices`: 4 points p0 p1 p2 p3, counter-clockwise seen from the lit side (the triangles p0 p1 p2 and p0 p2 "
       "p3). An emitting quad that is a parallelogram (p0 + p2 = p1 + p3 to 1e-5 of its edges) is one luminaire: "
       "`area` light sampling draws a point uniformly on it, `solid_angle` a direction uniformly in its solid angle "
       "(spherical-rectangle sampling when its edges are orthogonal, else its two spherical triangles, one chosen by "
       "its solid angle). Any other emitting quad (the measured box's walls are not exact parallelograms) is its two "
       "triangle lights, chosen by power. An emitting quad with zero area or three collinear corners is rejected"},
      {"shape `triangles`", "`vertices` (points) and `indices` (3 per triangle)"},
      {"shape `obj`", "`file` (relative to the scene file), optional `scale` and `translate`"},
      {"shape `sphere`", "`center`, `radius`"},
      {"`background`", "constant radiance `[r, g, b]` of escaping rays, itself a light (default black)"},
      {"`analytic_radiance`", "the exact value of every pixel, for analytic scenes (the furnace)"},
      {"`extends`", "a scene file this one changes (below)"},
  };
  return keys;
}

json load_scene_json(const fs::path& file) { return resolve_scene_json(load_json_file(file), file); }

SceneDesc load_scene_desc(const fs::path& file) { return parse_scene_desc(load_scene_json(file), file); }

SceneDesc parse_scene_desc(const json& root, const fs::path& file) {
  JsonReader r(root, file.string());
  SceneDesc desc;
  desc.purpose = r.string("purpose", "");
  desc.camera = read_camera(r.object("camera"));
  if (r.has("film")) {
    JsonReader film = r.object("film");
    desc.width = static_cast<int>(film.integer("width", 256, 1, 16384));
    desc.height = static_cast<int>(film.integer("height", desc.width, 1, 16384));
    if (film.has("crop")) desc.crop = read_crop(film.raw("crop"), film.file(), film.key_path("crop"));
    film.finish();
  }
  std::map<std::string, std::uint32_t> names;
  {
    JsonReader mats = r.object("materials");
    const json& m = r.raw("materials");
    if (m.empty()) r.fail_value("materials", "at least one material");
    for (auto it = m.begin(); it != m.end(); ++it) {
      if (it.key() == "comment") continue;
      names[it.key()] = static_cast<std::uint32_t>(desc.materials.size());
      desc.materials.push_back(read_material(mats.object(it.key())));
    }
  }
  for (auto& shape : r.object_array("shapes")) desc.shapes.push_back(read_shape(shape, names, file.parent_path()));
  desc.background = r.color("background", Color::Zero());
  if (r.has("analytic_radiance")) desc.analytic_radiance = r.color("analytic_radiance");
  r.finish();

  bool any_light = desc.background.mean() > 0.0f;
  for (const auto& s : desc.shapes) any_light = any_light || s.emission.mean() > 0.0f;
  if (!any_light)
    r.fail("shapes",
           "expected at least one emitter (a shape with a non-zero \"emission\") or a non-zero \"background\"");
  return desc;
}

std::vector<fs::path> scene_dependencies(const fs::path& file) {
  std::vector<fs::path> out = extends_chain(file);
  const json root = load_scene_json(file);
  if (root.contains("shapes") && root["shapes"].is_array())
    for (const auto& s : root["shapes"])
      if (s.is_object() && s.value("type", "") == "obj" && s.contains("file") && s["file"].is_string())
        out.push_back(file.parent_path() / s["file"].get<std::string>());
  return out;
}

}  // namespace pathlab
