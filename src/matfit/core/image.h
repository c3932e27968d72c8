// RGB float images and their files. Pixels are linear Rgb unless a function says otherwise;
// row 0 is the top of the image.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "matfit/core/color.h"

namespace matfit {

struct Image {
    int width = 0, height = 0;
    std::vector<float> pixels;  // interleaved RGB, row-major, row 0 at the top

    Image() = default;
    Image(int w, int h) : width(w), height(h), pixels(static_cast<std::size_t>(w) * h * 3, 0.0f) {}

    std::size_t size() const { return static_cast<std::size_t>(width) * height; }
    Rgb at(std::size_t i) const { return {pixels[3 * i], pixels[3 * i + 1], pixels[3 * i + 2]}; }
    Rgb at(int x, int y) const { return at(static_cast<std::size_t>(y) * width + x); }
    void set(std::size_t i, const Rgb& c) {
        pixels[3 * i] = static_cast<float>(c.r);
        pixels[3 * i + 1] = static_cast<float>(c.g);
        pixels[3 * i + 2] = static_cast<float>(c.b);
    }
    void set(int x, int y, const Rgb& c) { set(static_cast<std::size_t>(y) * width + x, c); }
};

enum class ImageFormat { exr, pfm, png, jpeg, hdr };

// From the file extension (case-insensitive); throws InputError naming the file otherwise.
ImageFormat image_format_from_path(const std::string& path);

// True for formats that hold linear, unbounded radiance (EXR, PFM, HDR).
bool is_linear_format(ImageFormat f);

// Reads an image. EXR/PFM/HDR give linear values; PNG/JPEG give the file's stored values scaled
// to [0, 1] (still display-encoded: decoding is the caller's choice). 16-bit PNGs keep full precision.
Image read_image(const std::string& path);

// Writes linear radiance. PNG: sRGB-encoded and clamped, 8 or 16 bits per channel.
// EXR: 32-bit float RGB. PFM: little-endian float RGB, rows bottom to top as the format says.
// The file is written to a temporary name first and renamed, so a failed write never leaves half a file.
void write_image(const std::string& path, const Image& img, int png_bits = 8);

// A single-channel mask: true where the pixel's value is above half of the maximum.
std::vector<std::uint8_t> read_mask(const std::string& path, int expected_width, int expected_height);

}  // namespace matfit
