#pragma once

#include <cstdint>
#include <string>

#include "common/image/image.h"

namespace aurora::eval {

// An 8-bit sRGB colour.
struct Rgb {
  uint8_t r = 0, g = 0, b = 0;
  bool operator==(const Rgb& o) const { return r == o.r && g == o.g && b == o.b; }
  bool operator!=(const Rgb& o) const { return !(*this == o); }
};

// An RGB raster for the report figures. Pixel (x, y) has its centre at (x, y): column x from
// the left, row y from the top. Writes outside the image are ignored, so callers can draw
// without clipping.
class Canvas {
 public:
  Canvas(int width_px, int height_px, Rgb background);

  int width() const { return image_.width; }
  int height() const { return image_.height; }
  bool Inside(int x, int y) const { return x >= 0 && y >= 0 && x < width() && y < height(); }

  Rgb Get(int x, int y) const;
  void Set(int x, int y, Rgb c);
  // Mixes `c` over the pixel with opacity `alpha` in [0, 1] (clamped).
  void Blend(int x, int y, Rgb c, double alpha);
  // The rectangle [x0, x1) x [y0, y1).
  void FillRect(int x0, int y0, int x1, int y1, Rgb c);

  const image::Rgb8& image() const { return image_; }

 private:
  image::Rgb8 image_;
};

// Text in the built-in 5x7 bitmap font (plus a descender row): a glyph cell is 6 x 8 font
// pixels with the spacing, each font pixel `scale` x `scale` image pixels. Printable ASCII;
// anything else is drawn as a box.
int TextWidthPx(const std::string& text, int scale);
int TextHeightPx(int scale);

// Left to right, the cell's top-left corner at (x, y).
void DrawText(Canvas* canvas, int x, int y, const std::string& text, Rgb c, int scale);

// Rotated a quarter turn counter-clockwise (reading upwards, as a y-axis label): the text
// starts at row `y_bottom` and goes up; the glyphs' tops face column `x_left`.
void DrawTextUp(Canvas* canvas, int x_left, int y_bottom, const std::string& text, Rgb c,
                int scale);

}  // namespace aurora::eval
