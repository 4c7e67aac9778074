#include "model/dataset/stick_figure.h"

#include <png.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <memory>
#include <stdexcept>

namespace kinema::model {
namespace {

using Color = std::array<uint8_t, 3>;

constexpr Color kBackground = {255, 255, 255};
constexpr Color kFloor = {170, 170, 170};
constexpr Color kCentre = {40, 40, 40};
constexpr Color kLeft = {40, 90, 220};
constexpr Color kRight = {220, 50, 40};
constexpr Color kContact = {30, 170, 60};
constexpr Color kSeparator = {225, 225, 225};

// Which colour a bone (child joint) gets.
Color BoneColor(int child) {
  switch (child) {
    case 1:
    case 4:
    case 7:
    case 10:
    case 13:
    case 16:
    case 18:
    case 20:
      return kLeft;
    case 2:
    case 5:
    case 8:
    case 11:
    case 14:
    case 17:
    case 19:
    case 21:
      return kRight;
    default:
      return kCentre;
  }
}

class Canvas {
 public:
  explicit Canvas(RgbImage* image) : image_(image) {}

  void Dot(double x, double y, double radius, const Color& c, int clip_x0, int clip_x1) {
    const int r = static_cast<int>(std::ceil(radius));
    const int cx = static_cast<int>(std::lround(x)), cy = static_cast<int>(std::lround(y));
    for (int dy = -r; dy <= r; ++dy) {
      for (int dx = -r; dx <= r; ++dx) {
        if (dx * dx + dy * dy > radius * radius + 0.25) continue;
        Set(cx + dx, cy + dy, c, clip_x0, clip_x1);
      }
    }
  }

  void Line(double x0, double y0, double x1, double y1, double width, const Color& c, int clip_x0,
            int clip_x1) {
    const double length = std::hypot(x1 - x0, y1 - y0);
    const int steps = std::max(1, static_cast<int>(std::ceil(length)));
    for (int k = 0; k <= steps; ++k) {
      const double t = static_cast<double>(k) / steps;
      Dot(x0 + (x1 - x0) * t, y0 + (y1 - y0) * t, 0.5 * width, c, clip_x0, clip_x1);
    }
  }

  void Set(int x, int y, const Color& c, int clip_x0, int clip_x1) {
    if (x < clip_x0 || x >= clip_x1 || y < 0 || y >= image_->height) return;
    uint8_t* p = &image_->pixels[(static_cast<size_t>(y) * image_->width + x) * 3];
    p[0] = c[0];
    p[1] = c[1];
    p[2] = c[2];
  }

 private:
  RgbImage* image_;
};

struct FileCloser {
  void operator()(FILE* f) const {
    if (f != nullptr) std::fclose(f);
  }
};

}  // namespace

std::vector<int> EvenlySpacedFrames(int frame_count, int count) {
  std::vector<int> frames;
  if (frame_count <= 0 || count <= 0) return frames;
  for (int k = 0; k < count; ++k) {
    frames.push_back(count == 1 ? 0
                                : static_cast<int>(std::lround(static_cast<double>(k) *
                                                               (frame_count - 1) / (count - 1))));
  }
  return frames;
}

RgbImage RenderStickFigures(const std::vector<SmplPose>& poses,
                            const std::vector<FrameContacts>& contacts,
                            const std::vector<int>& frames, const StickFigureOptions& options) {
  if (frames.empty()) throw std::invalid_argument("RenderStickFigures: no frames to draw");
  for (int f : frames) {
    if (f < 0 || f >= static_cast<int>(poses.size())) {
      throw std::invalid_argument("RenderStickFigures: frame " + std::to_string(f) +
                                  " is outside [0, " + std::to_string(poses.size()) + ")");
    }
  }
  const int rows = (options.front_view ? 1 : 0) + (options.side_view ? 1 : 0);
  RgbImage image;
  image.width = options.panel_width * static_cast<int>(frames.size());
  image.height = options.panel_height * std::max(rows, 1);
  image.pixels.assign(static_cast<size_t>(image.width) * image.height * 3, 255);
  for (size_t k = 0; k < image.pixels.size(); k += 3) {
    image.pixels[k] = kBackground[0];
    image.pixels[k + 1] = kBackground[1];
    image.pixels[k + 2] = kBackground[2];
  }
  Canvas canvas(&image);
  const double scale = options.panel_height / options.view_height;  // px per m
  int row = 0;
  for (int view = 0; view < 2; ++view) {
    if ((view == 0 && !options.front_view) || (view == 1 && !options.side_view)) continue;
    const int top = row * options.panel_height;
    for (size_t k = 0; k < frames.size(); ++k) {
      const SmplPose& pose = poses[static_cast<size_t>(frames[k])];
      const int x0 = static_cast<int>(k) * options.panel_width;
      const int x1 = x0 + options.panel_width;
      const double centre = view == 0 ? pose.positions[0].x() : pose.positions[0].z();
      const auto project = [&](const Eigen::Vector3d& p, double* u, double* v) {
        const double horizontal = view == 0 ? p.x() : p.z();
        *u = x0 + 0.5 * options.panel_width + (horizontal - centre) * scale;
        *v = top + options.panel_height - (p.y() + 0.1) * scale;
      };
      double fu, fv;
      project(Eigen::Vector3d(0, 0, 0), &fu, &fv);
      canvas.Line(x0, fv, x1 - 1, fv, 1.0, kFloor, x0, x1);
      canvas.Line(x1 - 1, top, x1 - 1, top + options.panel_height - 1, 1.0, kSeparator, x0, x1);
      // Bones far from the viewer first, so the near side is drawn on top.
      std::array<int, kJointCount - 1> order;
      for (int j = 1; j < kJointCount; ++j) order[j - 1] = j;
      const auto depth = [&](int j) {
        const Eigen::Vector3d& p = pose.positions[j];
        return view == 0 ? p.z() : -p.x();
      };
      std::sort(order.begin(), order.end(), [&](int a, int b) {
        if (depth(a) != depth(b)) return depth(a) < depth(b);
        return a < b;
      });
      for (int j : order) {
        const int parent = msgs::kSmplParents[j];
        double u0, v0, u1, v1;
        project(pose.positions[parent], &u0, &v0);
        project(pose.positions[j], &u1, &v1);
        canvas.Line(u0, v0, u1, v1, options.line_width, BoneColor(j), x0, x1);
      }
      double hu, hv;
      project(pose.positions[15], &hu, &hv);
      canvas.Dot(hu, hv - 0.06 * scale, 0.09 * scale, kCentre, x0, x1);
      if (static_cast<size_t>(frames[k]) < contacts.size()) {
        for (int side = 0; side < 2; ++side) {
          if (contacts[static_cast<size_t>(frames[k])][side] == FootContact::kNone) continue;
          double cu, cv;
          project(pose.positions[10 + side], &cu, &cv);
          canvas.Dot(cu, cv, options.line_width + 1.0, kContact, x0, x1);
        }
      }
    }
    ++row;
  }
  return image;
}

std::vector<std::string> RenderFamilyPictures(const std::string& directory, uint64_t seed,
                                              const std::vector<std::string>& families, int panels,
                                              const StickFigureOptions& options) {
  std::vector<std::string> names = families;
  if (names.empty()) {
    for (const MotionFamily& family : MotionFamilies()) names.emplace_back(family.name);
  }
  std::vector<std::string> written;
  for (size_t k = 0; k < names.size(); ++k) {
    ClipSamplerConfig config;
    config.families = {names[k]};
    config.two_segment_fraction = 0.0;
    Rng rng = Rng::ForStream(seed, k);
    const SynthesizedClip clip = SynthesizeClip(SampleClipSpec(rng, config));
    const std::string path = directory + "/" + names[k] + ".png";
    WritePng(path, RenderStickFigures(
                       clip.poses, clip.contacts,
                       EvenlySpacedFrames(static_cast<int>(clip.poses.size()), panels), options));
    written.push_back(path);
  }
  return written;
}

void WritePng(const std::string& path, const RgbImage& image) {
  if (image.width <= 0 || image.height <= 0 ||
      image.pixels.size() != static_cast<size_t>(image.width) * image.height * 3) {
    throw std::runtime_error(path + ": not a valid RGB image (" + std::to_string(image.width) +
                             " x " + std::to_string(image.height) + ")");
  }
  std::unique_ptr<FILE, FileCloser> file(std::fopen(path.c_str(), "wb"));
  if (!file) throw std::runtime_error(path + ": cannot open for writing");
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  if (png == nullptr) throw std::runtime_error(path + ": png_create_write_struct failed");
  png_infop info = png_create_info_struct(png);
  struct Guard {
    png_structp* png;
    png_infop* info;
    ~Guard() { png_destroy_write_struct(png, info); }
  } guard{&png, &info};
  if (info == nullptr) throw std::runtime_error(path + ": png_create_info_struct failed");
  if (setjmp(png_jmpbuf(png))) throw std::runtime_error(path + ": libpng failed while writing");
  png_init_io(png, file.get());
  png_set_IHDR(png, info, static_cast<png_uint_32>(image.width),
               static_cast<png_uint_32>(image.height), 8, PNG_COLOR_TYPE_RGB, PNG_INTERLACE_NONE,
               PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_set_compression_level(png, 9);
  png_write_info(png, info);
  for (int y = 0; y < image.height; ++y) {
    png_write_row(png,
                  const_cast<png_bytep>(&image.pixels[static_cast<size_t>(y) * image.width * 3]));
  }
  png_write_end(png, nullptr);
  if (std::fflush(file.get()) != 0) throw std::runtime_error(path + ": write failed");
}

}  // namespace kinema::model
