#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "common/image/image.h"

namespace aurora::image {

// PNG in memory (libpng). bit_depth 8 or 16; channels 1 or 3; 16-bit samples in host order.
// `level` is zlib's 0..9; `huffman_only` (with level <= 1): no LZ77 search, for noisy data
// such as depth. @throws ImageError.
std::vector<uint8_t> EncodePng(const void* pixels, int width, int height, int channels,
                               int bit_depth, int level, bool huffman_only = false);

struct DecodedPng {
  int width = 0, height = 0, channels = 0, bit_depth = 0;
  std::vector<uint8_t> pixels;  // 16-bit samples in host order
};

// Decodes any PNG into 8-bit gray / RGB or 16-bit gray (palette and alpha stripped).
// @throws ImageError naming `what`.
DecodedPng DecodePng(const uint8_t* data, size_t size, const std::string& what);

// PNG files (8-bit gray, 8-bit RGB, 16-bit gray). @throws ImageError naming the file.
void WritePngRgb(const std::string& path, const Rgb8& img);
void WritePngDepth(const std::string& path, const Depth16& img);
void WritePngMask(const std::string& path, const Mask8& img);
Rgb8 ReadPngRgb(const std::string& path);       // gray / RGBA are converted
Depth16 ReadPngDepth(const std::string& path);  // must be 16-bit single channel
Mask8 ReadPngMask(const std::string& path);     // any 8-bit; non-zero = object

// Whole files as bytes. @throws ImageError naming the file.
std::vector<uint8_t> ReadFileBytes(const std::string& path);
void WriteFileBytes(const std::string& path, const std::vector<uint8_t>& bytes);

}  // namespace aurora::image
