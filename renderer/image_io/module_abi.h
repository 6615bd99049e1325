// The C interface between the renderer and its image module (oiio_module.cpp), loaded with dlopen.
// Functions return 0 on success, else 1 with a NUL-terminated message in err. Bump the version when
// a signature changes: the loader refuses a module of another version.
#pragma once

#include <cstddef>

#define PATHLAB_IMAGE_ABI_VERSION 2

extern "C" {
using pathlab_image_abi_version_fn = int();
// Images of `channels` channels (3: RGB, 4: RGBA), row-major from the top-left: linear float (EXR, zip, no
// DateTime) or uint8 (PNG).
using pathlab_image_write_fn = int(const char* path, const void* pixels, int width, int height, int channels, int uint8,
                                   char* err, std::size_t errlen);
// The first three channels as float RGB (missing ones 0), malloc'ed: release with pathlab_image_free.
using pathlab_image_read_rgb_fn = int(const char* path, float** pixels, int* width, int* height, char* err,
                                      std::size_t errlen);
using pathlab_image_free_fn = void(float* pixels);
}
