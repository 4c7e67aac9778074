// Text for the report's pictures, drawn into an Image with a built-in bitmap font (no font
// files, no FreeType).
#pragma once

#include <string_view>

#include "sim/render/image.h"

namespace kinema::sim {

// Text in the built-in 5x7 font (printable ASCII; other bytes draw as '?'). Each glyph cell is
// 6 x 8 font pixels (one column and one row of spacing) times `scale`.
inline constexpr int kGlyphWidth = 6;             // font pixels per character, spacing included
inline constexpr int kGlyphHeight = 8;            // font pixels per line, spacing included
int TextWidth(std::string_view text, int scale);  // pixels
// Draws `text` with its top-left corner at (x, y).
void DrawText(Image& image, int x, int y, std::string_view text, Rgb c, int scale = 1);
// The same rotated 90 degrees counter-clockwise (reads bottom to top), for y-axis labels;
// (x, y) is the top-left corner of the rotated text's bounding box.
void DrawTextVertical(Image& image, int x, int y, std::string_view text, Rgb c, int scale = 1);

}  // namespace kinema::sim
