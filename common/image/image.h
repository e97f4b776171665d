#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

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

}  // namespace aurora::image
