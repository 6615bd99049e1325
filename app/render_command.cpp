// `pathlab render`: one scene, one algorithm, one sampler; writes the EXR, a PNG preview and a JSON record.
#include <iostream>

#include "commands.h"
#include "fileio.h"
#include "image_io/image_io.h"
#include "metadata.h"
#include "progress.h"
#include "render_job.h"
#include "scene_loader.h"

namespace pathlab {

namespace fs = std::filesystem;

namespace {

struct RenderOptions {
  std::string scene, algorithm, out, sampler = "independent", pixel_filter = "box", adaptive_mode = "off";
  std::vector<std::string> set, sampler_set;
  std::vector<double> crop;  // empty: the scene's
  std::int64_t spp = 16, seed = 0, threads = 0, width = 0, height = 0;
  bool variance = false;
  double adaptive_threshold = 0.01;
  std::int64_t adaptive_min_spp = 0, adaptive_step = 16;
};

// The adaptive flags, validated (each message names its flag).
AdaptiveSettings adaptive_of(const RenderOptions& o) {
  AdaptiveSettings a;
  const auto mode = adaptive_mode_of(o.adaptive_mode);
  if (!mode) throw ConfigError("--adaptive-mode: expected off, cycles or two_stage, got \"" + o.adaptive_mode + "\"");
  a.mode = *mode;
  require_in_range("--adaptive-min-spp", o.adaptive_min_spp, 0, 1 << 24);
  require_in_range("--adaptive-step", o.adaptive_step, 4, 4096);
  a.threshold = o.adaptive_threshold;
  a.min_spp = static_cast<std::uint32_t>(o.adaptive_min_spp);
  a.step = static_cast<std::uint32_t>(o.adaptive_step);
  if (a.enabled())
    validate_adaptive(a, static_cast<std::uint32_t>(o.spp), [](const std::string& key) {
      return key == "min_spp" ? std::string("--adaptive-min-spp") : "--adaptive-" + key;
    });
  return a;
}

// The options as a render job, validated: every problem raises ConfigError naming the flag.
RenderJob job_of(const RenderOptions& o) {
  require_in_range("--spp", o.spp, 1, 1 << 24);
  require_in_range("--threads", o.threads, 0, 1024);
  if (o.pixel_filter != "box" && o.pixel_filter != "point")
    throw ConfigError("--pixel-filter: expected box or point, got \"" + o.pixel_filter + "\"");
  if (o.seed < 0) throw ConfigError("--seed: expected an integer >= 0, got " + std::to_string(o.seed));
  if (o.width < 0 || o.width > 16384 || o.height < 0 || o.height > 16384)
    throw ConfigError("--width/--height: expected integers in [1, 16384]");
  RenderJob job;
  job.scene = load_scene_desc(o.scene);
  set_resolution(job.scene, static_cast<int>(o.width), static_cast<int>(o.height));
  if (!o.crop.empty()) job.scene.crop = read_crop(json(o.crop), "pathlab render", "--crop");
  job.algorithm = o.algorithm;
  job.params = parse_overrides(o.set);
  job.sampler = SamplerSpec{o.sampler, parse_overrides(o.sampler_set, "--sampler-set")};
  job.spp = static_cast<std::uint32_t>(o.spp);
  job.seed = static_cast<std::uint64_t>(o.seed);
  job.threads = static_cast<int>(o.threads);
  job.filter = o.pixel_filter == "point" ? RenderSettings::PixelFilter::Point : RenderSettings::PixelFilter::Box;
  job.variance = o.variance;
  job.adaptive = adaptive_of(o);
  return job;
}

// FILE.exr, FILE.png, FILE.variance.exr (with --variance) and FILE.<layer>.exr for each of the algorithm's
// layers (bdpt's strategy images); returns the layer files' names.
json write_images(const fs::path& out, const RenderedImage& r, bool variance) {
  const auto mean = r.film.mean_image();
  const int w = r.film.width(), h = r.film.height();
  write_atomically(out, [&](const fs::path& tmp) { write_exr(tmp, mean, w, h); });
  write_atomically(fs::path(out).replace_extension(".png"), [&](const fs::path& tmp) { write_png(tmp, mean, w, h); });
  if (variance)
    write_atomically(fs::path(out).replace_extension(".variance.exr"),
                     [&](const fs::path& tmp) { write_exr(tmp, r.film.variance_image(), w, h); });
  json layer_files = json::array();
  for (std::size_t i = 0; i < r.layers.size(); ++i) {
    const fs::path lf = fs::path(out).replace_extension("." + r.layer_names[i] + ".exr");
    write_atomically(lf, [&](const fs::path& tmp) { write_exr(tmp, r.layers[i].mean_image(), w, h); });
    layer_files.push_back(lf.filename().string());
  }
  return layer_files;
}

// FILE.spp.exr: each pixel's valid samples (the same value in the three channels); its name.
std::string write_spp_map(const fs::path& out, const Film& film) {
  const fs::path file = fs::path(out).replace_extension(".spp.exr");
  write_atomically(file, [&](const fs::path& tmp) { write_exr(tmp, film.count_image(), film.width(), film.height()); });
  return file.filename().string();
}

void run_render(const RenderOptions& o) {
  const fs::path out(o.out);
  if (out.extension() != ".exr") throw ConfigError(o.out + ": --out: expected a file name ending in .exr");
  const RenderJob job = job_of(o);
  const auto algorithm = prepare_render(job, RenderJobNames{});
  ensure_writable_directory(out.parent_path());

  ProgressBar bar("render " + o.algorithm, ProgressBar::stderr_is_terminal());
  const RenderedImage rendered = render_job(job, *algorithm, [&](double f) { bar.update(f); });
  bar.finish();
  const RenderStats& stats = rendered.stats;
  const double peak_rendering = peak_resident_mib();  // before the image module is loaded
  const json layer_files = write_images(out, rendered, o.variance);
  const std::string spp_map = job.adaptive.enabled() ? write_spp_map(out, rendered.film) : "";

  const json meta = {
      {"scene", o.scene},
      {"algorithm", o.algorithm},
      {"params", algorithm->describe()},
      {"sampler", job.sampler.describe()},
      {"pixel_filter", o.pixel_filter},
      {"spp", o.spp},
      {"seed", o.seed},
      {"threads", o.threads},
      {"width", rendered.film.width()},
      {"height", rendered.film.height()},
      {"mean_value", rendered.film.mean_luminance()},
      {"layers", layer_files},
      {"stats", stats.to_json()},
      {"memory", {{"peak_resident_mib_rendering", peak_rendering}, {"peak_resident_mib", peak_resident_mib()}}},
      {"provenance", provenance()}};
  json record = meta;
  if (!spp_map.empty()) record["spp_map"] = spp_map;
  const fs::path meta_file = fs::path(out).replace_extension(".json");
  write_text_atomically(meta_file, record.dump(2) + "\n");
  std::cout << "wrote " << out.string() << ", " << fs::path(out).replace_extension(".png").string()
            << (o.variance ? ", " + fs::path(out).replace_extension(".variance.exr").string() : "") << ", "
            << meta_file.string() << " (" << stats.samples << " samples, " << stats.total_rays() << " rays, "
            << stats.wall_seconds << " s";
  if (!rendered.layers.empty()) std::cout << ", " << rendered.layers.size() << " layer images";
  if (stats.invalid_samples()) std::cout << ", " << stats.invalid_samples() << " invalid samples excluded";
  std::cout << ")\n";
}

}  // namespace

void add_render_command(CLI::App& app) {
  auto o = std::make_shared<RenderOptions>();
  auto* render_cmd =
      app.add_subcommand("render", "Render a scene with one algorithm; writes EXR, PNG preview and JSON");
  render_cmd->add_option("--scene", o->scene, "Scene file (JSON)")->required();
  render_cmd->add_option("--algorithm", o->algorithm, "Algorithm name (see `pathlab algorithms`)")->required();
  render_cmd->add_option("--set", o->set, "Algorithm parameter key=value (repeatable)");
  render_cmd->add_option("--spp", o->spp, "Samples per pixel (with --adaptive-mode, each pixel's maximum)")->required();
  render_cmd->add_option("--sampler", o->sampler, "Sampler name (see `pathlab samplers`; default independent)");
  render_cmd->add_option("--sampler-set", o->sampler_set, "Sampler parameter key=value (repeatable)");
  render_cmd->add_option("--seed", o->seed, "Seed of the random streams (default 0)");
  render_cmd->add_option("--threads", o->threads, "Worker threads (default: all)");
  render_cmd->add_option("--pixel-filter", o->pixel_filter,
                         "box (default: jittered over the pixel) or point (pixel centres)");
  render_cmd->add_option("--width", o->width, "Image width (default: the scene's)");
  render_cmd->add_option(
      "--height", o->height,
      "Image height (default: the scene's, or with --width alone the width at the scene's aspect ratio)");
  render_cmd
      ->add_option("--crop", o->crop,
                   "Render only this window: x0,x1,y0,y1 as fractions of the image (default: the scene's)")
      ->expected(4)
      ->delimiter(',');
  render_cmd->add_option("--out", o->out, "Output EXR file")->required();
  render_cmd->add_flag("--variance", o->variance, "Also write the per-pixel variance of the mean (FILE.variance.exr)");
  render_cmd->add_option("--adaptive-mode", o->adaptive_mode,
                         "Adaptive sampling: off (default), cycles (Cycles' criterion, biased) or two_stage (a "
                         "discarded pilot sets each pixel's count: unbiased); writes FILE.spp.exr");
  render_cmd->add_option("--adaptive-threshold", o->adaptive_threshold, "Adaptive sampling's noise threshold (0.01)");
  render_cmd->add_option("--adaptive-min-spp", o->adaptive_min_spp,
                         "Adaptive sampling's minimum spp (default 0: ceil(16 / threshold^0.3), at least 4)");
  render_cmd->add_option("--adaptive-step", o->adaptive_step,
                         "Adaptive sampling's check interval in samples, a multiple of 4 (16)");
  render_cmd->callback([o] { run_render(*o); });
}

}  // namespace pathlab
