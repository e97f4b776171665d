#include "eval/canvas.h"

#include <algorithm>
#include <cmath>

#include "eval/bitmap_font.h"

namespace aurora::eval {

Canvas::Canvas(int width_px, int height_px, Rgb background) {
  image_.width = width_px;
  image_.height = height_px;
  image_.data.resize(static_cast<size_t>(width_px) * height_px * 3);
  for (size_t i = 0; i < image_.data.size(); i += 3) {
    image_.data[i] = background.r;
    image_.data[i + 1] = background.g;
    image_.data[i + 2] = background.b;
  }
}

Rgb Canvas::Get(int x, int y) const {
  if (!Inside(x, y)) return {};
  const uint8_t* p = &image_.data[(static_cast<size_t>(y) * width() + x) * 3];
  return {p[0], p[1], p[2]};
}

void Canvas::Set(int x, int y, Rgb c) {
  if (!Inside(x, y)) return;
  uint8_t* p = &image_.data[(static_cast<size_t>(y) * width() + x) * 3];
  p[0] = c.r;
  p[1] = c.g;
  p[2] = c.b;
}

void Canvas::Blend(int x, int y, Rgb c, double alpha) {
  if (!Inside(x, y) || !(alpha > 0)) return;
  alpha = std::min(alpha, 1.0);
  uint8_t* p = &image_.data[(static_cast<size_t>(y) * width() + x) * 3];
  const uint8_t src[3] = {c.r, c.g, c.b};
  for (int k = 0; k < 3; ++k) {
    p[k] = static_cast<uint8_t>(std::lround(p[k] + alpha * (src[k] - p[k])));
  }
}

void Canvas::FillRect(int x0, int y0, int x1, int y1, Rgb c) {
  for (int y = std::max(y0, 0); y < std::min(y1, height()); ++y) {
    for (int x = std::max(x0, 0); x < std::min(x1, width()); ++x) Set(x, y, c);
  }
}

int TextWidthPx(const std::string& text, int scale) {
  if (text.empty()) return 0;
  // No spacing column after the last glyph.
  return (static_cast<int>(text.size()) * kGlyphAdvance - 1) * scale;
}

int TextHeightPx(int scale) { return kGlyphLineHeight * scale; }

namespace {

// Calls put(u, v) for each lit font pixel of `text`, u along the text, v down the glyphs.
template <class Put>
void ForEachLitPixel(const std::string& text, int scale, Put put) {
  for (size_t i = 0; i < text.size(); ++i) {
    const GlyphRows& g = Glyph(text[i]);
    for (int row = 0; row < kGlyphHeight; ++row) {
      for (int col = 0; col < kGlyphWidth; ++col) {
        if (!(g[row] & (0x10 >> col))) continue;
        const int u0 = (static_cast<int>(i) * kGlyphAdvance + col) * scale;
        for (int dv = 0; dv < scale; ++dv) {
          for (int du = 0; du < scale; ++du) put(u0 + du, row * scale + dv);
        }
      }
    }
  }
}

}  // namespace

void DrawText(Canvas* canvas, int x, int y, const std::string& text, Rgb c, int scale) {
  ForEachLitPixel(text, scale, [&](int u, int v) { canvas->Set(x + u, y + v, c); });
}

void DrawTextUp(Canvas* canvas, int x_left, int y_bottom, const std::string& text, Rgb c,
                int scale) {
  ForEachLitPixel(text, scale, [&](int u, int v) { canvas->Set(x_left + v, y_bottom - u, c); });
}

}  // namespace aurora::eval
