// The image module: the only code that uses OpenImageIO, built as a shared module that image_io.cpp loads
// with dlopen on the first image read or write. Debian's OpenImageIO links about 260 libraries (GDAL,
// OpenVDB, DCMTK, codecs) whose loading and static initialisation cost about 0.4 s and 130 MiB of
// resident memory per process; commands that touch no image (listing, planning, merging, the Slurm
// scripts, rendering until the final write) do not pay for them. The interface is plain C so the
// loader needs no OpenImageIO header; see image_io.h for the contract.
#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "image_io/module_abi.h"

namespace {

int fail(char* err, std::size_t errlen, const std::string& message) {
  if (err && errlen) {
    std::strncpy(err, message.c_str(), errlen - 1);
    err[errlen - 1] = '\0';
  }
  return 1;
}

}  // namespace

extern "C" {

int pathlab_image_abi_version() { return PATHLAB_IMAGE_ABI_VERSION; }

int pathlab_image_write(const char* path, const void* pixels, int width, int height, int channels, int uint8, char* err,
                        std::size_t errlen) {
  try {
    auto out = OIIO::ImageOutput::create(path);
    if (!out) return fail(err, errlen, std::string("cannot create image writer: ") + OIIO::geterror());
    const OIIO::TypeDesc type = uint8 ? OIIO::TypeDesc::UINT8 : OIIO::TypeDesc::FLOAT;
    OIIO::ImageSpec spec(width, height, channels, type);
    if (!uint8) {
      spec.attribute("compression", "zip");
      // OIIO stamps the write time unless told otherwise; the time lives in the JSON metadata instead,
      // so that equal renders are byte-identical files.
      spec.attribute("DateTime", "");
    }
    if (!out->open(path, spec)) return fail(err, errlen, out->geterror());
    if (!out->write_image(type, pixels)) return fail(err, errlen, out->geterror());
    if (!out->close()) return fail(err, errlen, out->geterror());
    return 0;
  } catch (const std::exception& e) {
    return fail(err, errlen, e.what());
  }
}

int pathlab_image_read_rgb(const char* path, float** pixels, int* width, int* height, char* err, std::size_t errlen) {
  try {
    auto in = OIIO::ImageInput::open(path);
    if (!in) return fail(err, errlen, std::string("cannot open image: ") + OIIO::geterror());
    const OIIO::ImageSpec& spec = in->spec();
    const int nc = spec.nchannels;
    const std::size_t n = static_cast<std::size_t>(spec.width) * spec.height;
    std::vector<float> all(n * nc);
    if (!in->read_image(0, 0, 0, nc, OIIO::TypeDesc::FLOAT, all.data())) return fail(err, errlen, in->geterror());
    auto* rgb = static_cast<float*>(std::calloc(std::max<std::size_t>(3 * n, 1), sizeof(float)));
    if (!rgb) return fail(err, errlen, "out of memory");
    for (std::size_t p = 0; p < n; ++p)
      for (int c = 0; c < std::min(nc, 3); ++c) rgb[3 * p + c] = all[p * nc + c];
    *pixels = rgb;
    *width = spec.width;
    *height = spec.height;
    return 0;
  } catch (const std::exception& e) {
    return fail(err, errlen, e.what());
  }
}

void pathlab_image_free(float* pixels) { std::free(pixels); }

}  // extern "C"
