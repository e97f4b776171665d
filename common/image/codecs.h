#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "aurora/image_t.hpp"

namespace aurora::image {

// Plain decoded images.
struct Rgb8 {
  int width = 0, height = 0;
  std::vector<uint8_t> data;  // width*height*3
};
struct Depth16 {
  int width = 0, height = 0;
  std::vector<uint16_t> data;  // width*height, millimetres, 0 = invalid
};
struct Mask8 {
  int width = 0, height = 0;
  std::vector<uint8_t> data;  // width*height, 0 = background
};

class ImageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Wire images (aurora::image_t) with their explicit pixel format and compression.
// Colour: raw RGB8 or JPEG (quality 1..100); depth: raw uint16 or 16-bit PNG; mask: raw or
// PNG. `png_level` is zlib's 0..9 (1 is fast and already ~3x smaller for depth).
aurora::image_t EncodeRgb(const Rgb8& img, int8_t compression, int64_t utime, int jpeg_quality = 90);
aurora::image_t EncodeDepth(const Depth16& img, int8_t compression, int64_t utime, int png_level = 1);
aurora::image_t EncodeMask(const Mask8& img, int8_t compression, int64_t utime, int png_level = 1);

// @throws ImageError naming what is wrong (format, size, corrupt data).
Rgb8 DecodeRgb(const aurora::image_t& msg);
Depth16 DecodeDepth(const aurora::image_t& msg);
Mask8 DecodeMask(const aurora::image_t& msg);

// PNG files (8-bit gray, 8-bit RGB, 16-bit gray). @throws ImageError naming the file.
void WritePngRgb(const std::string& path, const Rgb8& img);
void WritePngDepth(const std::string& path, const Depth16& img);
void WritePngMask(const std::string& path, const Mask8& img);
Rgb8 ReadPngRgb(const std::string& path);        // gray / RGBA are converted
Depth16 ReadPngDepth(const std::string& path);   // must be 16-bit single channel
Mask8 ReadPngMask(const std::string& path);      // any 8-bit; non-zero = object
Rgb8 ReadJpegRgb(const std::string& path);

}  // namespace aurora::image
