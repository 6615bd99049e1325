#include "image_io.h"

#include <dlfcn.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <stdexcept>
#include <string>

#include "module_abi.h"

namespace pathlab {

namespace {

// The image module (image_io/oiio_module.cpp), loaded on first use from, in this order: the path in the
// environment variable PATHLAB_IMAGE_MODULE; lib/ beside the executable's bin/ (the build tree's layout,
// kept by a copied or installed bin/ + lib/ pair, say on a cluster's shared file system); the build-time
// path.
struct ImageModule {
  pathlab_image_write_fn* write = nullptr;
  pathlab_image_read_rgb_fn* read_rgb = nullptr;
  pathlab_image_free_fn* free = nullptr;

  static const ImageModule& get() {
    static const ImageModule module = load();
    return module;
  }

 private:
  static ImageModule load() {
    std::string path = PATHLAB_IMAGE_MODULE;
    if (const char* env = std::getenv("PATHLAB_IMAGE_MODULE"); env && *env) {
      path = env;
    } else {
      std::error_code ec;
      const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
      const std::filesystem::path beside =
          exe.parent_path().parent_path() / "lib" / std::filesystem::path(path).filename();
      if (!ec && std::filesystem::exists(beside, ec)) path = beside.string();
    }
    void* h = ::dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (!h) throw std::runtime_error("cannot load the image module " + path + ": " + ::dlerror());
    auto sym = [&](const char* name) {
      void* f = ::dlsym(h, name);
      if (!f) throw std::runtime_error("image module " + path + ": no symbol " + name);
      return f;
    };
    const auto version = reinterpret_cast<pathlab_image_abi_version_fn*>(sym("pathlab_image_abi_version"));
    if (version() != PATHLAB_IMAGE_ABI_VERSION)
      throw std::runtime_error("image module " + path + ": interface version " + std::to_string(version()) +
                               ", expected " + std::to_string(PATHLAB_IMAGE_ABI_VERSION) + " (rebuild)");
    ImageModule m;
    m.write = reinterpret_cast<pathlab_image_write_fn*>(sym("pathlab_image_write"));
    m.read_rgb = reinterpret_cast<pathlab_image_read_rgb_fn*>(sym("pathlab_image_read_rgb"));
    m.free = reinterpret_cast<pathlab_image_free_fn*>(sym("pathlab_image_free"));
    return m;  // the module stays loaded for the life of the process
  }
};

void write_image(const std::filesystem::path& file, const void* pixels, int width, int height, bool uint8,
                 int channels = 3) {
  char err[512] = {};
  if (ImageModule::get().write(file.c_str(), pixels, width, height, channels, uint8 ? 1 : 0, err, sizeof err) != 0)
    throw std::runtime_error(file.string() + ": " + err);
}

}  // namespace

void load_image_module() { ImageModule::get(); }

void write_exr(const std::filesystem::path& file, const std::vector<float>& rgb, int width, int height) {
  write_exr(file, rgb, width, height, 3);
}

void write_exr(const std::filesystem::path& file, const std::vector<float>& pixels, int width, int height,
               int channels) {
  if (channels != 3 && channels != 4) throw std::invalid_argument(file.string() + ": expected 3 or 4 channels");
  if (pixels.size() != static_cast<std::size_t>(channels) * width * height)
    throw std::invalid_argument(file.string() + ": image size mismatch");
  write_image(file, pixels.data(), width, height, false, channels);
}

void write_png(const std::filesystem::path& file, const std::vector<float>& rgb, int width, int height) {
  if (rgb.size() != 3ull * width * height) throw std::invalid_argument(file.string() + ": image size mismatch");
  std::vector<unsigned char> px(rgb.size());
  for (std::size_t i = 0; i < rgb.size(); ++i) {
    const float x = std::clamp(std::isfinite(rgb[i]) ? rgb[i] : 0.0f, 0.0f, 1.0f);
    const float s = x <= 0.0031308f ? 12.92f * x : 1.055f * std::pow(x, 1.0f / 2.4f) - 0.055f;  // sRGB OETF
    px[i] = static_cast<unsigned char>(std::lround(255.0f * s));
  }
  write_image(file, px.data(), width, height, true);
}

std::vector<float> read_image(const std::filesystem::path& file, int& width, int& height) {
  const ImageModule& m = ImageModule::get();
  char err[512] = {};
  float* pixels = nullptr;
  if (m.read_rgb(file.c_str(), &pixels, &width, &height, err, sizeof err) != 0)
    throw std::runtime_error(file.string() + ": " + err);
  std::vector<float> rgb(pixels, pixels + 3ull * width * height);
  m.free(pixels);
  return rgb;
}

}  // namespace pathlab
