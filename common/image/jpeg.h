#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "common/image/image.h"

namespace aurora::image {

// JPEG (libjpeg-turbo, 4:2:0, fast DCT). @throws ImageError.
std::vector<uint8_t> EncodeJpeg(const Rgb8& img, int quality);
// @throws ImageError naming `what` for corrupt data or a size other than the expected one
// (expected_width/height <= 0: any size). `fast_dct`: libjpeg-turbo's fast, less exact IDCT.
Rgb8 DecodeJpeg(const uint8_t* data, size_t size, const std::string& what, int expected_width = 0,
                int expected_height = 0, bool fast_dct = true);
// A JPEG file. @throws ImageError naming the file.
Rgb8 ReadJpegRgb(const std::string& path);

}  // namespace aurora::image
