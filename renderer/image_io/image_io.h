// Image files: linear EXR and sRGB PNG out, RGB(A) in. The work is done by the image module
// (oiio_module.cpp, the only code that links OpenImageIO), loaded on first use.
#pragma once

#include <filesystem>
#include <vector>

namespace pathlab {

// Writes linear float RGB (3 channels) as OpenEXR; raises std::runtime_error on failure.
void write_exr(const std::filesystem::path& file, const std::vector<float>& rgb, int width, int height);
// The same with 3 (RGB) or 4 (RGBA) interleaved channels.
void write_exr(const std::filesystem::path& file, const std::vector<float>& pixels, int width, int height,
               int channels);
// Writes an 8-bit sRGB preview (clamped, no tone mapping beyond exposure 1).
void write_png(const std::filesystem::path& file, const std::vector<float>& rgb, int width, int height);
// Reads an RGB(A) float image; returns the first three channels.
std::vector<float> read_image(const std::filesystem::path& file, int& width, int& height);
// Loads the image module (OpenImageIO and the libraries it links) now rather than at the first image
// read or write; raises std::runtime_error as they would. `pathlab bench` uses it to measure its cost.
void load_image_module();

}  // namespace pathlab
