// The embedded bitmap font (internal to trajcast_host's charts): printable ASCII 32..126, 5x9 glyphs drawn
// in a 6x10 cell (one blank column and row for spacing).
#ifndef TRAJCAST_HOST_PLOT_FONT_H_
#define TRAJCAST_HOST_PLOT_FONT_H_

#include <cstdint>

namespace trajcast::plot::font {

inline constexpr int kFirstChar = 32;
inline constexpr int kGlyphCount = 95;
inline constexpr int kGlyphWidth = 5;
inline constexpr int kGlyphRows = 9;
inline constexpr int kCellWidth = 6;
inline constexpr int kCellHeight = 10;

// kGlyphs[c - kFirstChar][row]: bit (kGlyphWidth - 1 - column) set means ink.
extern const uint8_t kGlyphs[kGlyphCount][kGlyphRows];

// The glyph for c ('?' for anything outside 32..126).
inline const uint8_t* Glyph(char c) {
  const int code = static_cast<unsigned char>(c);
  const int index =
      (code >= kFirstChar && code < kFirstChar + kGlyphCount) ? code - kFirstChar : '?' - kFirstChar;
  return kGlyphs[index];
}

}  // namespace trajcast::plot::font

#endif  // TRAJCAST_HOST_PLOT_FONT_H_
