#include "sim/render/image.h"

#include <png.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>

namespace kinema::sim {
namespace {

constexpr int kMaxSide = 16384;

struct PngImageFree {
  void operator()(png_image* image) const { png_image_free(image); }
};

}  // namespace

Image::Image(int width, int height, Rgb fill) : width_(width), height_(height) {
  if (width <= 0 || height <= 0 || width > kMaxSide || height > kMaxSide) {
    throw ImageError("image size " + std::to_string(width) + "x" + std::to_string(height) +
                     " is outside 1.." + std::to_string(kMaxSide));
  }
  pixels_.resize(static_cast<size_t>(width) * height * 3);
  for (size_t i = 0; i < pixels_.size(); i += 3) {
    pixels_[i] = fill.r;
    pixels_[i + 1] = fill.g;
    pixels_[i + 2] = fill.b;
  }
}

Rgb Image::At(int x, int y) const {
  const uint8_t* p = &pixels_[(static_cast<size_t>(y) * width_ + x) * 3];
  return {p[0], p[1], p[2]};
}

void Image::Set(int x, int y, Rgb c) {
  if (x < 0 || y < 0 || x >= width_ || y >= height_) return;
  uint8_t* p = &pixels_[(static_cast<size_t>(y) * width_ + x) * 3];
  p[0] = c.r;
  p[1] = c.g;
  p[2] = c.b;
}

void Image::Blend(int x, int y, Rgb c, double alpha) {
  if (x < 0 || y < 0 || x >= width_ || y >= height_) return;
  alpha = std::clamp(alpha, 0.0, 1.0);
  uint8_t* p = &pixels_[(static_cast<size_t>(y) * width_ + x) * 3];
  const uint8_t src[3] = {c.r, c.g, c.b};
  for (int k = 0; k < 3; ++k) {
    p[k] = static_cast<uint8_t>(std::lround(p[k] * (1.0 - alpha) + src[k] * alpha));
  }
}

void Image::FillRect(int x, int y, int w, int h, Rgb c) {
  const int x0 = std::max(x, 0), y0 = std::max(y, 0);
  const int x1 = std::min(x + w, width_), y1 = std::min(y + h, height_);
  for (int yy = y0; yy < y1; ++yy) {
    for (int xx = x0; xx < x1; ++xx) Set(xx, yy, c);
  }
}

void Image::DrawRect(int x, int y, int w, int h, Rgb c) {
  FillRect(x, y, w, 1, c);
  FillRect(x, y + h - 1, w, 1, c);
  FillRect(x, y, 1, h, c);
  FillRect(x + w - 1, y, 1, h, c);
}

void Image::DrawLine(double x0, double y0, double x1, double y1, Rgb c, int thickness) {
  if (!std::isfinite(x0) || !std::isfinite(y0) || !std::isfinite(x1) || !std::isfinite(y1)) return;
  // Clamp far-away endpoints so the step count stays bounded.
  const double limit = 4.0 * kMaxSide;
  x0 = std::clamp(x0, -limit, limit);
  x1 = std::clamp(x1, -limit, limit);
  y0 = std::clamp(y0, -limit, limit);
  y1 = std::clamp(y1, -limit, limit);
  const int steps = static_cast<int>(std::ceil(std::max(std::abs(x1 - x0), std::abs(y1 - y0))));
  const int half = (thickness - 1) / 2;
  for (int i = 0; i <= steps; ++i) {
    const double t = steps == 0 ? 0.0 : static_cast<double>(i) / steps;
    const int x = static_cast<int>(std::lround(x0 + (x1 - x0) * t));
    const int y = static_cast<int>(std::lround(y0 + (y1 - y0) * t));
    FillRect(x - half, y - half, thickness, thickness, c);
  }
}

void Image::DrawDashedLine(double x0, double y0, double x1, double y1, Rgb c, int dash) {
  const double length = std::hypot(x1 - x0, y1 - y0);
  if (!(length > 0.0) || dash <= 0) return;
  for (double s = 0.0; s < length; s += 2.0 * dash) {
    const double e = std::min(s + dash, length);
    DrawLine(x0 + (x1 - x0) * s / length, y0 + (y1 - y0) * s / length, x0 + (x1 - x0) * e / length,
             y0 + (y1 - y0) * e / length, c);
  }
}

void Image::Paste(const Image& src, int x, int y) {
  for (int yy = 0; yy < src.height(); ++yy) {
    for (int xx = 0; xx < src.width(); ++xx) Set(x + xx, y + yy, src.At(xx, yy));
  }
}

Image Resize(const Image& image, int width, int height) {
  Image out(width, height);
  const double sx = static_cast<double>(image.width()) / width;
  const double sy = static_cast<double>(image.height()) / height;
  for (int y = 0; y < height; ++y) {
    const int ya = static_cast<int>(y * sy);
    const int yb = std::max(ya + 1, std::min(image.height(), static_cast<int>((y + 1) * sy)));
    for (int x = 0; x < width; ++x) {
      const int xa = static_cast<int>(x * sx);
      const int xb = std::max(xa + 1, std::min(image.width(), static_cast<int>((x + 1) * sx)));
      int sum[3] = {0, 0, 0};
      for (int yy = ya; yy < yb; ++yy) {
        for (int xx = xa; xx < xb; ++xx) {
          const Rgb c = image.At(xx, yy);
          sum[0] += c.r;
          sum[1] += c.g;
          sum[2] += c.b;
        }
      }
      const int n = (yb - ya) * (xb - xa);
      out.Set(x, y,
              {static_cast<uint8_t>(sum[0] / n), static_cast<uint8_t>(sum[1] / n),
               static_cast<uint8_t>(sum[2] / n)});
    }
  }
  return out;
}

std::vector<uint8_t> EncodePng(const Image& image) {
  if (image.empty()) throw ImageError("cannot encode an empty image as PNG");
  png_image header{};
  header.version = PNG_IMAGE_VERSION;
  header.width = static_cast<png_uint_32>(image.width());
  header.height = static_cast<png_uint_32>(image.height());
  header.format = PNG_FORMAT_RGB;
  std::unique_ptr<png_image, PngImageFree> guard(&header);
  png_alloc_size_t size = 0;
  if (!png_image_write_to_memory(&header, nullptr, &size, 0, image.data(), 0, nullptr)) {
    throw ImageError(std::string("PNG encoding failed: ") + header.message);
  }
  std::vector<uint8_t> bytes(size);
  if (!png_image_write_to_memory(&header, bytes.data(), &size, 0, image.data(), 0, nullptr)) {
    throw ImageError(std::string("PNG encoding failed: ") + header.message);
  }
  bytes.resize(size);
  return bytes;
}

void WritePng(const Image& image, const std::string& path) {
  const std::vector<uint8_t> bytes = EncodePng(image);
  std::unique_ptr<FILE, int (*)(FILE*)> file(std::fopen(path.c_str(), "wb"), &std::fclose);
  if (!file || std::fwrite(bytes.data(), 1, bytes.size(), file.get()) != bytes.size()) {
    throw ImageError(path + ": cannot write the PNG file");
  }
  if (std::fclose(file.release()) != 0) throw ImageError(path + ": cannot write the PNG file");
}

Image ReadPng(const std::string& path) {
  png_image header{};
  header.version = PNG_IMAGE_VERSION;
  std::unique_ptr<png_image, PngImageFree> guard(&header);
  if (!png_image_begin_read_from_file(&header, path.c_str())) {
    throw ImageError(path + ": not a readable PNG file: " + header.message);
  }
  header.format = PNG_FORMAT_RGB;
  Image image(static_cast<int>(header.width), static_cast<int>(header.height));
  if (!png_image_finish_read(&header, nullptr, image.data(), 0, nullptr)) {
    throw ImageError(path + ": PNG decoding failed: " + header.message);
  }
  return image;
}

}  // namespace kinema::sim
