#include "reference.h"

#include <unistd.h>

#include <cmath>
#include <fstream>
#include <iomanip>
#include <sstream>
#include <stdexcept>

#include "algorithm.h"
#include "fileio.h"
#include "film.h"
#include "hash.h"
#include "image_io/image_io.h"
#include "metadata.h"
#include "render.h"
#include "scene_loader.h"
#include "version.h"

namespace pathlab::experiments {

namespace fs = std::filesystem;

namespace {
// The cache's own raw copy of a reference, KEY.ref: the line "pathlab-reference 1", a byte-order mark
// (uint32 0x01020304), width and height (uint32), then the mean and the variance images (float32 RGB,
// row-major), in the writer's byte order. Run jobs read it without loading the image module, which costs
// a sweep task about 0.6 s and 130 MiB; the EXRs beside it are for people and image tools.
constexpr char kRawMagic[] = "pathlab-reference 1\n";
constexpr std::uint32_t kByteOrder = 0x01020304u;

void write_raw_reference(const fs::path& file, int w, int h, const std::vector<float>& mean,
                         const std::vector<float>& var) {
  write_atomically(file, [&](const fs::path& tmp) {
    std::ofstream out(tmp, std::ios::binary);
    const std::uint32_t dims[3] = {kByteOrder, static_cast<std::uint32_t>(w), static_cast<std::uint32_t>(h)};
    out.write(kRawMagic, sizeof kRawMagic - 1);
    out.write(reinterpret_cast<const char*>(dims), sizeof dims);
    out.write(reinterpret_cast<const char*>(mean.data()), static_cast<std::streamsize>(mean.size() * sizeof(float)));
    out.write(reinterpret_cast<const char*>(var.data()), static_cast<std::streamsize>(var.size() * sizeof(float)));
    out.close();
    if (!out) throw std::runtime_error(tmp.string() + ": write failed");
  });
}

// True, with both images filled, when `file` is a complete raw reference of w x h pixels; anything else
// (absent, truncated, another size or byte order) is false.
bool read_raw_reference(const fs::path& file, int w, int h, std::vector<float>& mean, std::vector<float>& var) {
  std::ifstream in(file, std::ios::binary);
  if (!in) return false;
  const std::size_t n = 3ull * w * h;
  char magic[sizeof kRawMagic - 1];
  std::uint32_t dims[3];
  in.read(magic, sizeof magic);
  in.read(reinterpret_cast<char*>(dims), sizeof dims);
  if (!in || std::string(magic, sizeof magic) != std::string(kRawMagic, sizeof kRawMagic - 1) ||
      dims[0] != kByteOrder || dims[1] != static_cast<std::uint32_t>(w) || dims[2] != static_cast<std::uint32_t>(h))
    return false;
  std::vector<float> m(n), v(n);
  in.read(reinterpret_cast<char*>(m.data()), static_cast<std::streamsize>(n * sizeof(float)));
  in.read(reinterpret_cast<char*>(v.data()), static_cast<std::streamsize>(n * sizeof(float)));
  if (!in || in.peek() != std::char_traits<char>::eof()) return false;
  mean = std::move(m);
  var = std::move(v);
  return true;
}
}  // namespace

std::string reference_key(const std::string& scene_hash, int width, int height, const std::array<float, 4>& crop,
                          bool point_filter, const ReferenceSpec& spec) {
  const json key = {{"scene", scene_hash},
                    {"width", width},
                    {"height", height},
                    {"crop", crop},
                    {"point_filter", point_filter},
                    {"algorithm", spec.algorithm},
                    {"params", spec.effective},
                    {"spp", spec.spp},
                    {"seed", spec.seed},
                    {"sampler", "independent"},
                    {"renderer_version", kRendererVersion}};
  return hash_text(key.dump());
}

ReferenceSpec second_reference_spec(const ReferenceSpec& spec) {
  ReferenceSpec s = spec;
  s.seed = spec.second_seed.value_or(spec.seed);
  s.second_seed.reset();
  return s;
}

json reference_agreement(const Reference& a, const Reference& b) {
  double sum_d2 = 0.0, sum_v = 0.0, sum_v2 = 0.0;
  std::size_t terms = 0, mismatches = 0;
  for (std::size_t i = 0; i < a.mean.size() && i < b.mean.size(); ++i) {
    const double d = static_cast<double>(a.mean[i]) - b.mean[i];
    const double v = static_cast<double>(a.variance[i]) + b.variance[i];
    if (v > 0.0) {
      sum_d2 += d * d;
      sum_v += v;
      sum_v2 += v * v;
      ++terms;
    } else if (std::abs(d) > 1e-6 * std::max(1.0, std::abs(static_cast<double>(a.mean[i])))) {
      ++mismatches;
    }
  }
  const double z = sum_v > 0.0 ? sum_d2 / sum_v : 0.0, se = sum_v > 0.0 ? std::sqrt(2.0 * sum_v2) / sum_v : 0.0;
  return {{"z", z},
          {"z_se", se},
          {"agree", mismatches == 0 && std::abs(z - 1.0) <= 3.0 * se},
          {"terms", terms},
          {"zero_variance_mismatches", mismatches}};
}

std::optional<double> analytic_reference_value(const ExperimentConfig& config, const SceneDesc& scene) {
  if (config.reference.analytic) return config.reference.analytic;
  if (config.reference.use_analytic && scene.analytic_radiance) return scene.analytic_radiance->mean();
  return std::nullopt;
}

namespace {
// One cache entry: the sidecar KEY.json is written last and records what made the reference, the checksum
// of each of the other files ("files": name -> file_checksum) and its own ("checksum": of its JSON without
// that key, dumped compactly). Every checksum is verified whenever the entry is used. A damaged sidecar
// or EXR makes the entry unusable; KEY.ref, the copy runs read, is made again from intact EXRs.
struct CacheEntry {
  fs::path exr, var, raw, meta, lock;
  CacheEntry(const fs::path& dir, const std::string& key)
      : exr(dir / (key + ".exr")),
        var(dir / (key + ".variance.exr")),
        raw(dir / (key + ".ref")),
        meta(dir / (key + ".json")),
        lock(dir / (key + ".lock")) {}
};

std::string sidecar_checksum(json meta) {
  meta.erase("checksum");
  return hash_text(meta.dump());
}

void write_sidecar(const CacheEntry& e, json meta) {
  json files = json::object();
  for (const fs::path* f : {&e.exr, &e.var, &e.raw})
    if (std::error_code ec; fs::exists(*f, ec)) files[f->filename().string()] = file_checksum(*f);
  meta["files"] = files;
  meta["checksum"] = sidecar_checksum(meta);
  write_text_atomically(e.meta, meta.dump(2) + "\n");
}

// "" when `file` exists and its checksum is the one the sidecar records, else what is wrong, naming it.
std::string file_problem(const json& meta, const fs::path& file) {
  const std::string name = file.filename().string();
  std::error_code ec;
  if (!fs::exists(file, ec)) return file.string() + ": missing";
  if (!meta["files"].contains(name)) return file.string() + ": not recorded in its sidecar";
  if (meta["files"][name] != file_checksum(file))
    return file.string() + ": checksum mismatch (the file changed after it was written)";
  return "";
}

// The entry's sidecar when it and both EXRs are intact, else nullopt with `problem` set to one line naming
// the damaged file.
std::optional<json> verified_sidecar(const CacheEntry& e, std::string& problem) {
  json meta;
  try {
    meta = load_json_file(e.meta);
  } catch (const ConfigError& err) {
    problem = err.what();
    return std::nullopt;
  }
  if (!meta.is_object() || !meta.contains("checksum") || !meta.contains("files") || !meta["files"].is_object()) {
    problem = e.meta.string() + ": expected a cache sidecar with checksums, got one without (an older pathlab's)";
    return std::nullopt;
  }
  if (meta["checksum"] != sidecar_checksum(meta)) {
    problem = e.meta.string() + ": checksum mismatch (the file changed after it was written)";
    return std::nullopt;
  }
  for (const fs::path* f : {&e.exr, &e.var})
    if (problem = file_problem(meta, *f); !problem.empty()) return std::nullopt;
  return meta;
}
}  // namespace

namespace {
// The provenance a manifest records of a rendered reference, from its sidecar (a sidecar written before
// the machine's ISA was recorded says "not recorded").
json provenance_of(const json& sidecar) {
  const json prov = sidecar.value("provenance", json::object());
  const json machine = prov.value("machine", json::object());
  json p = {{"git_revision", prov.value("git_revision", std::string("not recorded"))},
            {"renderer_version", prov.value("renderer_version", std::string("not recorded"))},
            {"cpu", machine.value("cpu", std::string("not recorded"))},
            {"embree_isa", machine.value("embree_isa", std::string("not recorded"))},
            {"spp", sidecar.value("spp", 0)},
            {"seed", sidecar.value("seed", std::uint64_t{0})},
            {"time_utc", prov.value("time_utc", std::string("not recorded"))}};
  if (prov.contains("git_diff")) p["git_diff"] = prov["git_diff"];
  return p;
}

// The entry's cached reference read into ref (from_cache then set), its raw copy made again from the EXRs
// where it is missing or of another size (and written back when the caller holds the entry's lock); a
// problem is warned, and the reference is then to be rendered again.
void read_cached_reference(const CacheEntry& e, int w, int h, bool locked, bool may_render,
                           const std::function<void(const std::string&)>& warn, Reference& ref) {
  std::error_code ec;
  if (!fs::exists(e.meta, ec)) return;  // the sidecar is written last: without it the rest may be incomplete
  std::string problem;
  if (const auto meta = verified_sidecar(e, problem)) {
    ref.provenance = provenance_of(*meta);
    const std::string raw_problem = file_problem(*meta, e.raw);
    if (raw_problem.empty() && read_raw_reference(e.raw, w, h, ref.mean, ref.variance)) {
      ref.from_cache = true;
    } else {
      // The raw copy is made again from the EXRs (which need the image module).
      if (fs::exists(e.raw, ec))
        warn((raw_problem.empty() ? e.raw.string() + ": expected a " + std::to_string(w) + " x " + std::to_string(h) +
                                        " reference, got another"
                                  : raw_problem) +
             "; made again from the EXRs");
      int rw = 0, rh = 0, vw = 0, vh = 0;
      ref.mean = read_image(e.exr, rw, rh);
      ref.variance = read_image(e.var, vw, vh);
      ref.from_cache = rw == w && rh == h && vw == w && vh == h;
      if (!ref.from_cache) {
        problem = e.exr.string() + ": expected a " + std::to_string(w) + " x " + std::to_string(h) + " image, got " +
                  std::to_string(rw) + " x " + std::to_string(rh);
      } else if (locked) {
        write_raw_reference(e.raw, w, h, ref.mean, ref.variance);
        write_sidecar(e, *meta);
      }
    }
  }
  if (!ref.from_cache) {
    ref.mean.clear();
    ref.variance.clear();
    ref.provenance = nullptr;
    warn(problem + (may_render ? "; the reference is rendered again" : ""));
  }
}

// The reference rendered into ref and written to its entry: the EXRs and the raw copy, then the sidecar.
void render_reference(const ExperimentConfig& config, const std::string& scene_hash, const Scene& scene,
                      const CacheEntry& e, const std::function<void(double)>& progress, const std::atomic<bool>* cancel,
                      Reference& ref) {
  const PixelBounds b = scene.pixel_bounds();
  const int w = b.width(), h = b.height();
  const auto algorithm =
      Algorithms::make(config.reference.algorithm, config.reference.params, config.file.string(), "/reference");
  Film film = make_film(scene);
  RenderSettings st = render_settings(config, reference_seed(config.reference.seed), cancel);
  st.spp = config.reference.spp;
  st.progress = progress;
  const RenderStats stats = render(scene, *algorithm, st, film);  // RenderCancelled: the entry stays as it was
  ref.mean = film.mean_image();
  ref.variance = film.variance_image();
  std::error_code ec;
  fs::remove(e.meta, ec);  // the entry is incomplete until its sidecar is written again
  write_atomically(e.exr, [&](const fs::path& tmp) { write_exr(tmp, ref.mean, w, h); });
  write_atomically(e.var, [&](const fs::path& tmp) { write_exr(tmp, ref.variance, w, h); });
  write_raw_reference(e.raw, w, h, ref.mean, ref.variance);
  const json sidecar = {{"scene_hash", scene_hash},
                        {"width", w},
                        {"height", h},
                        {"algorithm", config.reference.algorithm},
                        {"params", config.reference.effective},
                        {"spp", config.reference.spp},
                        {"seed", reference_seed(config.reference.seed)},
                        {"stats", stats.to_json()},
                        {"provenance", provenance()}};
  write_sidecar(e, sidecar);
  ref.provenance = provenance_of(sidecar);
}
}  // namespace

Reference obtain_reference(const ExperimentConfig& config, const std::string& scene_hash, const Scene& scene,
                           const fs::path& cache_dir, const std::function<void(double)>& progress, bool may_render,
                           const std::function<void(const std::string&)>& warn, const std::atomic<bool>* cancel) {
  const PixelBounds b = scene.pixel_bounds();
  const int w = b.width(), h = b.height();
  const std::size_t n = 3ull * w * h;
  Reference ref;
  if (const auto analytic = analytic_reference_value(config, scene.desc())) {
    ref.key = "analytic";
    ref.analytic = true;
    ref.mean.assign(n, static_cast<float>(*analytic));
    return ref;
  }
  ref.key = reference_key(scene_hash, scene.desc().width, scene.desc().height, scene.desc().crop, config.point_filter,
                          config.reference);
  const CacheEntry e(cache_dir, ref.key);
  std::error_code ec;
  // Processes sharing the cache take turns on an entry: a second one waits while the first renders it,
  // then finds it cached. A cache folder that cannot hold a lock file (read-only) is only read.
  if (may_render && !fs::exists(cache_dir, ec)) ensure_writable_directory(cache_dir);
  std::optional<FileLock> lock;
  if (fs::is_directory(cache_dir, ec) && ::access(cache_dir.c_str(), W_OK) == 0)
    lock.emplace(FileLock::wait_for(e.lock, FileLock::Mode::Exclusive, [&] {
      warn(e.meta.string() + ": waiting for " + FileLock::holder(e.lock) + ", which is rendering this reference");
    }));
  read_cached_reference(e, w, h, lock.has_value(), may_render, warn, ref);
  if (!ref.from_cache && !may_render) return ref;
  if (!ref.from_cache) {
    ensure_writable_directory(cache_dir);
    render_reference(config, scene_hash, scene, e, progress, cancel, ref);
  }
  for (float v : ref.variance) ref.mean_variance += v;
  ref.mean_variance /= static_cast<double>(n);
  return ref;
}

}  // namespace pathlab::experiments
