#include "host/plot/font.h"

#include <doctest/doctest.h>

#include <cstring>

namespace trajcast::plot::font {
namespace {

TEST_SUITE("plot.font") {
  TEST_CASE("every printable character has its own glyph within the 5-pixel width") {
    for (int c = kFirstChar; c < kFirstChar + kGlyphCount; ++c) {
      CAPTURE(static_cast<char>(c));
      const uint8_t* g = Glyph(static_cast<char>(c));
      int ink = 0;
      for (int row = 0; row < kGlyphRows; ++row) {
        CHECK((g[row] >> kGlyphWidth) == 0);
        ink += g[row] != 0;
      }
      CHECK((c == ' ') == (ink == 0));
      for (int d = kFirstChar; d < c; ++d)
        CHECK(std::memcmp(g, Glyph(static_cast<char>(d)), kGlyphRows) != 0);
    }
  }

  TEST_CASE("characters outside printable ASCII are drawn as a question mark") {
    CHECK(Glyph('\n') == Glyph('?'));
    CHECK(Glyph(static_cast<char>(0xC3)) == Glyph('?'));
    CHECK(Glyph('A') != Glyph('?'));
  }
}

}  // namespace
}  // namespace trajcast::plot::font
