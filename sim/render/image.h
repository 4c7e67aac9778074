// RGB images for the report: PNG files, simple drawing (lines, rectangles, text in a built-in
// 5x7 bitmap font), scaling and tiling. Enough for plots and contact sheets; nothing here
// needs OpenGL.
//
// Pixels are 8-bit RGB, row-major, top row first (MuJoCo's mjr_readPixels returns the bottom
// row first: Renderer flips it). Coordinates are pixels, x to the right, y down; drawing
// outside the image is clipped, never an error.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace kinema::sim {

class ImageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct Rgb {
  uint8_t r = 0, g = 0, b = 0;
  bool operator==(const Rgb& o) const { return r == o.r && g == o.g && b == o.b; }
  bool operator!=(const Rgb& o) const { return !(*this == o); }
};

inline constexpr Rgb kBlack{0, 0, 0};
inline constexpr Rgb kWhite{255, 255, 255};

class Image {
 public:
  Image() = default;
  // A width x height image filled with `fill`. Throws ImageError for a non-positive size or
  // one above 16384 in either direction.
  Image(int width, int height, Rgb fill = kWhite);

  int width() const { return width_; }
  int height() const { return height_; }
  bool empty() const { return pixels_.empty(); }
  // [height][width][3] bytes, top row first.
  uint8_t* data() { return pixels_.data(); }
  const uint8_t* data() const { return pixels_.data(); }
  size_t size_bytes() const { return pixels_.size(); }

  Rgb At(int x, int y) const;     // unchecked in release builds; x in [0, width), y in [0, height)
  void Set(int x, int y, Rgb c);  // clipped
  // Blends `c` over the pixel with opacity alpha in [0, 1] (clipped).
  void Blend(int x, int y, Rgb c, double alpha);

  void FillRect(int x, int y, int w, int h, Rgb c);
  void DrawRect(int x, int y, int w, int h, Rgb c);  // 1-pixel outline
  // A line from (x0, y0) to (x1, y1), `thickness` pixels wide (square pen). Coordinates are
  // doubles so plots can place points between pixels; the line is drawn with Bresenham steps.
  void DrawLine(double x0, double y0, double x1, double y1, Rgb c, int thickness = 1);
  // Every `dash`-th segment of `dash` pixels along the line is drawn (a dashed line).
  void DrawDashedLine(double x0, double y0, double x1, double y1, Rgb c, int dash = 4);
  // Copies `src` with its top-left corner at (x, y), clipped.
  void Paste(const Image& src, int x, int y);

 private:
  int width_ = 0;
  int height_ = 0;
  std::vector<uint8_t> pixels_;
};

// Box-filter downscale (or nearest-neighbour upscale) to width x height.
Image Resize(const Image& image, int width, int height);

// PNG files (libpng). WritePng throws ImageError naming the path on failure; ReadPng returns
// the image as RGB (any PNG colour type is converted) or throws ImageError.
void WritePng(const Image& image, const std::string& path);
std::vector<uint8_t> EncodePng(const Image& image);
Image ReadPng(const std::string& path);

}  // namespace kinema::sim
