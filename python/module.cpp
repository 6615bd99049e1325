// pathlab._pathlab: the renderer and the experiment driver for Python (pathlab/__init__.py is the public face).
// Renders go through render_job.h like `pathlab render`, so the same arguments give the same pixels; registry
// facts come from experiments/catalog.h like `pathlab catalog --json`. Bad arguments raise pathlab.ConfigError
// (a ValueError) with the CLI's one-line message. The GIL is released while rendering; a pending signal
// (Ctrl-C) is checked every 20 ms and cancels the render.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <chrono>
#include <exception>
#include <future>
#include <limits>
#include <thread>

#include "catalog.h"
#include "driver.h"
#include "experiment_config.h"
#include "fileio.h"
#include "image_io/image_io.h"
#include "progress.h"
#include "render_job.h"
#include "scene_loader.h"
#include "version.h"

namespace py = pybind11;

namespace pathlab {

namespace fs = std::filesystem;

namespace {

// JSON across the boundary through Python's json module: the documents are small (parameters, registries,
// stats), and both sides keep their own number semantics.
py::object to_python(const json& j) { return py::module_::import("json").attr("loads")(j.dump()); }

json from_python(const py::handle& value, const std::string& source, const std::string& what) {
  std::string text;
  try {
    text = py::module_::import("json").attr("dumps")(value, py::arg("allow_nan") = false).cast<std::string>();
  } catch (const py::error_already_set&) {
    throw ConfigError(source + ": " + what + ": expected JSON values (dict, list, str, int, float, bool, None)");
  }
  return json::parse(text);
}

// An integer argument in [lo, hi]; a bool, a float or a string is refused (Python's bool is an int).
std::int64_t integer_arg(const py::handle& value, const std::string& source, const std::string& name, std::int64_t lo,
                         std::int64_t hi) {
  const std::string expected = "expected an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
  if (!py::isinstance<py::int_>(value) || py::isinstance<py::bool_>(value))
    throw ConfigError(source + ": " + name + ": " + expected + ", got " + py::repr(value).cast<std::string>());
  long long v = 0;
  try {
    v = value.cast<long long>();
  } catch (const py::cast_error&) {
    throw ConfigError(source + ": " + name + ": " + expected + ", got " + py::repr(value).cast<std::string>());
  }
  if (v < lo || v > hi) throw ConfigError(source + ": " + name + ": " + expected + ", got " + std::to_string(v));
  return v;
}

std::string string_arg(const py::handle& value, const std::string& source, const std::string& name) {
  if (!py::isinstance<py::str>(value))
    throw ConfigError(source + ": " + name + ": expected a string, got " + py::repr(value).cast<std::string>());
  return value.cast<std::string>();
}

// A float image as an H x W x 3 array that owns the vector's memory (no copy).
py::array_t<float> image_array(std::vector<float>&& rgb, int width, int height) {
  auto* owned = new std::vector<float>(std::move(rgb));
  py::capsule owner(owned, [](void* p) { delete static_cast<std::vector<float>*>(p); });
  return py::array_t<float>({static_cast<py::ssize_t>(height), static_cast<py::ssize_t>(width), py::ssize_t{3}},
                            owned->data(), owner);
}

// Per-pixel counts as an H x W array that owns the vector's memory.
py::array_t<std::uint32_t> count_array(std::vector<std::uint32_t>&& counts, int width, int height) {
  auto* owned = new std::vector<std::uint32_t>(std::move(counts));
  py::capsule owner(owned, [](void* p) { delete static_cast<std::vector<std::uint32_t>*>(p); });
  return py::array_t<std::uint32_t>({static_cast<py::ssize_t>(height), static_cast<py::ssize_t>(width)}, owned->data(),
                                    owner);
}

// A scene as Python holds it: the resolved JSON (what describe() returns) and the parsed description.
struct PyScene {
  json document;
  SceneDesc desc;
  std::string source;

  static PyScene load(const std::string& path) {
    PyScene s;
    s.document = load_scene_json(path);
    s.desc = parse_scene_desc(s.document, path);
    s.source = path;
    return s;
  }
  static PyScene from_dict(const py::object& d, const std::string& base_dir) {
    if (!py::isinstance<py::dict>(d))
      throw ConfigError("pathlab.Scene.from_dict: d: expected a dict (a scene document)");
    // Relative paths (OBJ files, "extends") are resolved as if the document were a file in base_dir.
    const fs::path file = fs::path(base_dir) / "<dict>.json";
    PyScene s;
    s.document = resolve_scene_json(from_python(d, "pathlab.Scene.from_dict", "d"), file);
    s.desc = parse_scene_desc(s.document, file);
    s.source = file.string();
    return s;
  }
};

// Runs `work` on its own thread with the GIL released; every 20 ms the calling thread takes the GIL to run
// Python's signal handlers, and on an exception (KeyboardInterrupt) sets `cancel`, waits for the work to
// stop and re-raises it.
template <typename Result>
Result run_interruptibly(std::atomic<bool>& cancel, std::function<Result()> work) {
  std::packaged_task<Result()> task(std::move(work));
  std::future<Result> done = task.get_future();
  bool interrupted = false;
  {
    py::gil_scoped_release release;
    std::thread worker(std::move(task));
    while (done.wait_for(std::chrono::milliseconds(20)) != std::future_status::ready) {
      py::gil_scoped_acquire acquire;
      if (PyErr_CheckSignals() != 0) {
        interrupted = true;
        cancel = true;
        break;
      }
    }
    worker.join();
  }
  if (interrupted) {
    try {
      (void)done.get();  // the cancelled work's own exception (RenderCancelled) is superseded
    } catch (...) {
    }
    throw py::error_already_set();
  }
  return done.get();
}

// pathlab.render's dict: image, variance (None unless asked for), layers, spp_map (None unless adaptive),
// stats, params (the algorithm's, defaults filled in) and sampler.
py::dict render_result(const RenderedImage& out, const RenderJob& job, const Algorithm& made, bool variance) {
  const int w = out.film.width(), h = out.film.height();
  py::dict result;
  result["image"] = image_array(out.film.mean_image(), w, h);
  result["variance"] = variance ? py::object(image_array(out.film.variance_image(), w, h)) : py::none();
  py::dict layers;
  for (std::size_t i = 0; i < out.layers.size(); ++i)
    layers[py::str(out.layer_names[i])] = image_array(out.layers[i].mean_image(), w, h);
  result["layers"] = layers;
  if (job.adaptive.enabled()) {
    std::vector<std::uint32_t> spp(out.film.pixel_count());
    for (std::size_t p = 0; p < spp.size(); ++p) spp[p] = static_cast<std::uint32_t>(out.film.count(p));
    result["spp_map"] = count_array(std::move(spp), w, h);
  } else {
    result["spp_map"] = py::none();
  }
  result["stats"] = to_python(out.stats.to_json());
  result["params"] = to_python(made.describe());
  result["sampler"] = to_python(job.sampler.describe());
  return result;
}

py::object py_render(const PyScene& scene, const py::object& algorithm, const py::object& spp, const py::object& params,
                     const py::object& sampler, const py::object& sampler_params, const py::object& seed,
                     const py::object& threads, const py::object& width, const py::object& height,
                     const py::object& crop, const py::object& pixel_filter, bool variance, const py::object& progress,
                     const py::object& adaptive) {
  const std::string src = "pathlab.render";
  RenderJob job;
  job.scene = scene.desc;
  job.algorithm = string_arg(algorithm, src, "algorithm");
  job.spp = static_cast<std::uint32_t>(integer_arg(spp, src, "spp", 1, 1 << 24));
  if (!params.is_none()) job.params = from_python(params, src, "params");
  job.sampler.name = string_arg(sampler, src, "sampler");
  if (!sampler_params.is_none()) job.sampler.params = from_python(sampler_params, src, "sampler_params");
  job.seed = static_cast<std::uint64_t>(integer_arg(seed, src, "seed", 0, std::numeric_limits<std::int64_t>::max()));
  job.threads = static_cast<int>(integer_arg(threads, src, "threads", 0, 1024));
  set_resolution(job.scene, width.is_none() ? 0 : static_cast<int>(integer_arg(width, src, "width", 1, 16384)),
                 height.is_none() ? 0 : static_cast<int>(integer_arg(height, src, "height", 1, 16384)));
  if (!crop.is_none()) job.scene.crop = read_crop(from_python(crop, src, "crop"), src, "crop");
  const std::string filter = string_arg(pixel_filter, src, "pixel_filter");
  if (filter != "box" && filter != "point")
    throw ConfigError(src + ": pixel_filter: expected \"box\" or \"point\", got \"" + filter + "\"");
  job.filter = filter == "point" ? RenderSettings::PixelFilter::Point : RenderSettings::PixelFilter::Box;
  job.variance = variance;
  if (!adaptive.is_none()) {
    const json a = from_python(adaptive, src, "adaptive");
    if (!a.is_object()) throw ConfigError(src + ": adaptive: expected a dict, got " + describe_value(a));
    JsonReader reader(a, src, "/adaptive");
    job.adaptive = read_adaptive(reader, job.spp);
    reader.finish();
  }
  // The registry's messages: "pathlab.render: /algorithm: unknown algorithm ...", ".../params/KEY: ...".
  const auto made = prepare_render(job, {src, src + ": sampler", src + ": variance", "seed", src + ": adaptive"});

  std::atomic<bool> cancel{false};
  // progress: True, False, or None for a bar only when stderr is a terminal.
  ProgressBar bar("render " + job.algorithm,
                  progress.is_none() ? ProgressBar::stderr_is_terminal() : progress.cast<bool>());
  RenderedImage out = run_interruptibly<RenderedImage>(cancel, [&] {
    return render_job(
        job, *made, [&](double f) { bar.update(f); }, &cancel);
  });
  bar.finish();

  return render_result(out, job, *made, variance);
}

py::object py_run_experiment(const py::object& config, const std::string& config_file, const std::string& out,
                             const std::string& cache, bool fresh, const py::object& threads, bool progress) {
  const std::string src = "pathlab.run_experiment";
  experiments::ExperimentConfig c;
  if (py::isinstance<py::dict>(config))
    c = experiments::parse_experiment(from_python(config, src, "config"), config_file);
  else
    c = experiments::load_experiment(string_arg(config, src, "config"));
  if (!threads.is_none()) c.threads = static_cast<int>(integer_arg(threads, src, "threads", 0, 1024));
  experiments::DriverOptions o;
  if (!out.empty()) o.out_dir = out;
  if (!cache.empty()) o.cache_dir = cache;
  o.fresh = fresh;
  o.progress_bars = progress;  // and no log lines: a notebook's stderr is not a terminal
  // A cancelled run or reference is abandoned before anything of it is written; the finished runs stay.
  std::atomic<bool> cancel{false};
  o.cancel = &cancel;
  const auto r =
      run_interruptibly<experiments::DriverResult>(cancel, [&] { return experiments::run_experiment(c, o); });
  py::dict result;
  result["out"] = r.out_dir.string();
  result["complete"] = r.complete;
  result["runs_total"] = r.runs_total;
  result["runs_done_now"] = r.runs_done_now;
  result["runs_reused"] = r.runs_reused;
  return result;
}

void write_exr_array(const std::string& path, const py::array_t<float, py::array::c_style | py::array::forcecast>& a) {
  if (a.ndim() != 3 || (a.shape(2) != 3 && a.shape(2) != 4)) {
    std::string got = std::to_string(a.ndim()) + " dimensions";
    if (a.ndim() == 3) got = "H x W x " + std::to_string(a.shape(2));
    throw ConfigError("pathlab.write_exr: array: expected an H x W x 3 (RGB) or H x W x 4 (RGBA) array, got " + got);
  }
  if (fs::path(path).extension() != ".exr")
    throw ConfigError("pathlab.write_exr: " + path + ": expected a file name ending in .exr");
  const int h = static_cast<int>(a.shape(0)), w = static_cast<int>(a.shape(1));
  const int channels = static_cast<int>(a.shape(2));
  std::vector<float> pixels(a.data(), a.data() + a.size());
  ensure_writable_directory(fs::path(path).parent_path());
  write_atomically(path, [&](const fs::path& tmp) { write_exr(tmp, pixels, w, h, channels); });
}

py::array_t<float> read_exr_array(const std::string& path) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) throw ConfigError("pathlab.read_exr: " + path + ": expected an image file");
  int w = 0, h = 0;
  std::vector<float> rgb = read_image(path, w, h);
  return image_array(std::move(rgb), w, h);
}

}  // namespace

}  // namespace pathlab

PYBIND11_MODULE(_pathlab, m) {
  using namespace pathlab;
  m.doc() = "pathlab's renderer and experiment driver (use the pathlab package, not this module)";
  auto config_error = py::register_exception<ConfigError>(m, "ConfigError", PyExc_ValueError);
  config_error.attr("__doc__") =
      "Bad input (a malformed scene or experiment, an unknown name, a missing file, a nonsensical number): the "
      "command line's one-line message, naming the file or argument, the key and what was expected. A ValueError.";
  m.attr("renderer_version") = kRendererVersion;
  m.def("catalog", [] { return to_python(experiments::catalog_json()); });
  m.def(
      "scenes", [](const std::string& dir) { return to_python(experiments::scenes_json(dir, "pathlab.scenes: dir")); },
      py::arg("dir"));
  py::class_<PyScene>(m, "Scene",
                      "A scene, loaded and validated (its `extends` resolved): what pathlab.render renders.")
      .def_static("load", &PyScene::load, py::arg("path"), "The scene file at `path` (JSON, docs/scenes.md).")
      .def_static("from_dict", &PyScene::from_dict, py::arg("d"), py::arg("base_dir") = ".",
                  "A scene from a dict in a scene file's format, its relative paths resolved as if it were a file "
                  "in base_dir.")
      .def_property_readonly(
          "width", [](const PyScene& s) { return s.desc.width; }, "The film's width in pixels.")
      .def_property_readonly(
          "height", [](const PyScene& s) { return s.desc.height; }, "The film's height in pixels.")
      .def_property_readonly(
          "source", [](const PyScene& s) { return s.source; }, "The file it was loaded from.")
      .def(
          "describe", [](const PyScene& s) { return to_python(s.document); }, "The resolved scene document, as a dict.")
      .def("__repr__", [](const PyScene& s) {
        return "<pathlab.Scene " + s.source + " " + std::to_string(s.desc.width) + "x" + std::to_string(s.desc.height) +
               ">";
      });
  m.def("render", &py_render, py::arg("scene"), py::arg("algorithm"), py::arg("spp"), py::arg("params"),
        py::arg("sampler"), py::arg("sampler_params"), py::arg("seed"), py::arg("threads"), py::arg("width"),
        py::arg("height"), py::arg("crop"), py::arg("pixel_filter"), py::arg("variance"), py::arg("progress"),
        py::arg("adaptive"));
  m.def("run_experiment", &py_run_experiment, py::arg("config"), py::arg("config_file"), py::arg("out"),
        py::arg("cache"), py::arg("fresh"), py::arg("threads"), py::arg("progress"));
  m.def("write_exr", &write_exr_array, py::arg("path"), py::arg("array"));
  m.def("read_exr", &read_exr_array, py::arg("path"));
}
