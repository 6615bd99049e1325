// `pathlab render`: one scene, one version, one sampler; writes the EXR, a PNG preview and a JSON record.
#include <iostream>

#include "commands.h"
#include "fileio.h"
#include "image_io/image_io.h"
#include "metadata.h"
#include "progress.h"
#include "render.h"
#include "scene_loader.h"

namespace pathlab {

namespace fs = std::filesystem;

namespace {

struct RenderOptions {
  std::string scene, algorithm, out, sampler = "independent", pixel_filter = "box";
  std::vector<std::string> set, sampler_set;
  std::vector<double> crop;  // empty: the scene's
  std::int64_t spp = 16, seed = 0, threads = 0, width = 0, height = 0;
  bool variance = false;
};

void run_render(const RenderOptions& o) {
  const fs::path out(o.out);
  if (out.extension() != ".exr") throw ConfigError(o.out + ": --out: expected a file name ending in .exr");
  require_in_range("--spp", o.spp, 1, 1 << 24);
  require_in_range("--threads", o.threads, 0, 1024);
  if (o.pixel_filter != "box" && o.pixel_filter != "point")
    throw ConfigError("--pixel-filter: expected box or point, got \"" + o.pixel_filter + "\"");
  if (o.seed < 0) throw ConfigError("--seed: expected an integer >= 0, got " + std::to_string(o.seed));
  if (o.width < 0 || o.width > 16384 || o.height < 0 || o.height > 16384)
    throw ConfigError("--width/--height: expected integers in [1, 16384]");

  SceneDesc desc = load_scene_desc(o.scene);
  if (o.width > 0) desc.width = static_cast<int>(o.width);
  if (o.height > 0)
    desc.height = static_cast<int>(o.height);
  else if (o.width > 0)
    desc.height = static_cast<int>(o.width);
  if (!o.crop.empty()) desc.crop = read_crop(json(o.crop), "pathlab render", "--crop");
  const json params = parse_overrides(o.set);
  auto algorithm = Algorithms::make(o.algorithm, params, "--set", "");
  const SamplerSpec sampler{o.sampler, parse_overrides(o.sampler_set, "--sampler-set")};
  validate_sampler(sampler, "--sampler");
  // The per-pixel sample variance / N is the variance of the mean only for independent samples.
  if (o.variance && !algorithm->independent_samples())
    throw ConfigError("--variance: the per-pixel variance of the mean needs independent samples; these parameters of " +
                      o.algorithm + " share per-render state between samples (render several --seed values instead)");
  if (o.variance && !Samplers::info(o.sampler).independence.within_pixel)
    throw ConfigError(
        "--variance: the per-pixel variance of the mean needs independent samples; sampler \"" + o.sampler +
        "\" correlates a pixel's samples (render several --seed values and take the variance across them)");
  ensure_writable_directory(out.parent_path());

  const Scene scene(std::move(desc));
  Film film = make_film(scene);
  ProgressBar bar("render " + o.algorithm, ProgressBar::stderr_is_terminal());
  RenderSettings st;
  st.spp = static_cast<std::uint32_t>(o.spp);
  st.seed = static_cast<std::uint64_t>(o.seed);
  st.threads = static_cast<int>(o.threads);
  st.sampler = sampler;
  st.filter = o.pixel_filter == "point" ? RenderSettings::PixelFilter::Point : RenderSettings::PixelFilter::Box;
  st.progress = [&](double f) { bar.update(f); };
  std::vector<Film> layers;
  const std::vector<std::string> layer_names = algorithm->layers();
  if (!layer_names.empty()) st.layers = &layers;
  const RenderStats stats = render(scene, *algorithm, st, film);
  bar.finish();

  const auto mean = film.mean_image();
  const double peak_rendering = peak_resident_mib();  // before the image module is loaded
  const int w = film.width(), h = film.height();
  write_atomically(out, [&](const fs::path& tmp) { write_exr(tmp, mean, w, h); });
  fs::path png = out;
  png.replace_extension(".png");
  write_atomically(png, [&](const fs::path& tmp) { write_png(tmp, mean, w, h); });
  fs::path var = out;
  var.replace_extension(".variance.exr");
  if (o.variance) write_atomically(var, [&](const fs::path& tmp) { write_exr(tmp, film.variance_image(), w, h); });
  // The version's auxiliary layers (bdpt's strategy images): FILE.<layer>.exr each.
  json layer_files = json::array();
  for (std::size_t i = 0; i < layers.size(); ++i) {
    fs::path lf = out;
    lf.replace_extension("." + layer_names[i] + ".exr");
    write_atomically(lf, [&](const fs::path& tmp) { write_exr(tmp, layers[i].mean_image(), w, h); });
    layer_files.push_back(lf.filename().string());
  }

  json meta = {
      {"scene", o.scene},
      {"algorithm", o.algorithm},
      {"params", algorithm->describe()},
      {"sampler", sampler.describe()},
      {"pixel_filter", o.pixel_filter},
      {"spp", o.spp},
      {"seed", o.seed},
      {"threads", o.threads},
      {"width", w},
      {"height", h},
      {"mean_value", film.mean_luminance()},
      {"layers", layer_files},
      {"stats", stats.to_json()},
      {"memory", {{"peak_resident_mib_rendering", peak_rendering}, {"peak_resident_mib", peak_resident_mib()}}},
      {"provenance", provenance()}};
  fs::path meta_file = out;
  meta_file.replace_extension(".json");
  write_text_atomically(meta_file, meta.dump(2) + "\n");
  std::cout << "wrote " << out.string() << ", " << png.string() << (o.variance ? ", " + var.string() : "") << ", "
            << meta_file.string() << " (" << stats.samples << " samples, " << stats.total_rays() << " rays, "
            << stats.wall_seconds << " s";
  if (!layers.empty()) std::cout << ", " << layers.size() << " layer images";
  if (stats.invalid_samples()) std::cout << ", " << stats.invalid_samples() << " invalid samples excluded";
  std::cout << ")\n";
}

}  // namespace

void add_render_command(CLI::App& app) {
  auto o = std::make_shared<RenderOptions>();
  auto* render_cmd = app.add_subcommand("render", "Render a scene with one version; writes EXR, PNG preview and JSON");
  render_cmd->add_option("--scene", o->scene, "Scene file (JSON)")->required();
  render_cmd->add_option("--algorithm", o->algorithm, "Version name (see `pathlab algorithms`)")->required();
  render_cmd->add_option("--set", o->set, "Algorithm parameter key=value (repeatable)");
  render_cmd->add_option("--spp", o->spp, "Samples per pixel")->required();
  render_cmd->add_option("--sampler", o->sampler, "Sampler name (see `pathlab samplers`; default independent)");
  render_cmd->add_option("--sampler-set", o->sampler_set, "Sampler parameter key=value (repeatable)");
  render_cmd->add_option("--seed", o->seed, "Seed of the random streams (default 0)");
  render_cmd->add_option("--threads", o->threads, "Worker threads (default: all)");
  render_cmd->add_option("--pixel-filter", o->pixel_filter,
                         "box (default: jittered over the pixel) or point (pixel centres)");
  render_cmd->add_option("--width", o->width, "Image width (default: the scene's)");
  render_cmd->add_option("--height", o->height, "Image height (default: the width, or the scene's)");
  render_cmd
      ->add_option("--crop", o->crop,
                   "Render only this window: x0,x1,y0,y1 as fractions of the image (default: the scene's)")
      ->expected(4)
      ->delimiter(',');
  render_cmd->add_option("--out", o->out, "Output EXR file")->required();
  render_cmd->add_flag("--variance", o->variance, "Also write the per-pixel variance of the mean (FILE.variance.exr)");
  render_cmd->callback([o] { run_render(*o); });
}

}  // namespace pathlab
