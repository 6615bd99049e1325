#include "reference.h"

#include <fstream>
#include <iomanip>
#include <sstream>
#include <stdexcept>

#include "fileio.h"
#include "film.h"
#include "hash.h"
#include "image_io/image_io.h"
#include "integrator.h"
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
// (absent, truncated, another size or byte order) is false and leaves the EXRs to be read instead.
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

std::optional<double> analytic_reference_value(const ExperimentConfig& config, const SceneDesc& scene) {
  if (config.reference.analytic) return config.reference.analytic;
  if (config.reference.use_analytic && scene.analytic_radiance) return scene.analytic_radiance->mean();
  return std::nullopt;
}

Reference obtain_reference(const ExperimentConfig& config, const std::string& scene_hash, const Scene& scene,
                           const fs::path& cache_dir, const std::function<void(double)>& progress, bool may_render) {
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
  const fs::path exr = cache_dir / (ref.key + ".exr"), var = cache_dir / (ref.key + ".variance.exr"),
                 meta = cache_dir / (ref.key + ".json"), raw = cache_dir / (ref.key + ".ref");
  std::error_code ec;
  const bool have_meta = fs::exists(meta, ec);  // written last: without it the rest may be incomplete
  if (have_meta && read_raw_reference(raw, w, h, ref.mean, ref.variance)) {
    ref.from_cache = true;
  } else if (have_meta && fs::exists(exr, ec) && fs::exists(var, ec)) {
    // A cache from before the raw copies (or with a damaged one): the EXRs, then the raw copy for next time.
    int rw = 0, rh = 0, vw = 0, vh = 0;
    ref.mean = read_image(exr, rw, rh);
    ref.variance = read_image(var, vw, vh);
    if (rw == w && rh == h && vw == w && vh == h) {
      ref.from_cache = true;
      try {
        write_raw_reference(raw, w, h, ref.mean, ref.variance);
      } catch (const std::exception&) {
        // a read-only cache: the EXRs serve
      }
    } else {
      ref.mean.clear();
      ref.variance.clear();
    }
  }
  if (!ref.from_cache && !may_render) return ref;
  if (!ref.from_cache) {
    ensure_writable_directory(cache_dir);
    const auto integrator =
        Registry::create(config.reference.algorithm, config.reference.params, config.file.string(), "/reference");
    Film film = make_film(scene);
    RenderSettings st;
    st.spp = config.reference.spp;
    st.seed = reference_seed(config.reference.seed);
    st.threads = config.threads;
    st.filter = config.point_filter ? RenderSettings::PixelFilter::Point : RenderSettings::PixelFilter::Box;
    st.progress = progress;
    const RenderStats stats = render(scene, *integrator, st, film);
    ref.mean = film.mean_image();
    ref.variance = film.variance_image();
    write_atomically(exr, [&](const fs::path& tmp) { write_exr(tmp, ref.mean, w, h); });
    write_atomically(var, [&](const fs::path& tmp) { write_exr(tmp, ref.variance, w, h); });
    write_raw_reference(raw, w, h, ref.mean, ref.variance);
    const json m = {{"scene_hash", scene_hash},
                    {"width", w},
                    {"height", h},
                    {"algorithm", config.reference.algorithm},
                    {"params", config.reference.effective},
                    {"spp", config.reference.spp},
                    {"seed", reference_seed(config.reference.seed)},
                    {"stats", stats.to_json()},
                    {"provenance", provenance()}};
    write_text_atomically(meta, m.dump(2) + "\n");
  }
  for (float v : ref.variance) ref.mean_variance += v;
  ref.mean_variance /= static_cast<double>(n);
  return ref;
}

}  // namespace pathlab::experiments
