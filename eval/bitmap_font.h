#pragma once

#include <array>
#include <cstdint>

namespace aurora::eval {

// The report figures' bitmap font: 5 columns by 7 rows per glyph, plus an eighth row for the
// descenders of g, j, p, q, y and the comma. Row 0 is the top; in each row, bit 4 (0x10) is
// the leftmost column.
constexpr int kGlyphWidth = 5;
constexpr int kGlyphHeight = 8;
constexpr int kGlyphAdvance = kGlyphWidth + 1;  // one column of spacing
constexpr int kGlyphLineHeight = kGlyphHeight;  // descenders touch the next line's cell

using GlyphRows = std::array<uint8_t, kGlyphHeight>;

// The glyph of a printable ASCII character (' ' to '~'); a box for anything else.
const GlyphRows& Glyph(char c);

}  // namespace aurora::eval
