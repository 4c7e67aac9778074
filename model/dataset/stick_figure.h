// A minimal stick-figure renderer for documentation and eyeballing generated motion: bones of the
// 22 SMPL joints drawn as thick lines into an RGB image, one panel per chosen frame, a front view
// row and a side view row, written as PNG (libpng).
//
// Views (world Y up): front = looking at a body that faces +Z, so its left (+X) is on the
// image's right; side = +Z to the right (a body walking forward moves to the right). Each panel
// is centred horizontally on that frame's pelvis; the floor (y = 0) is a grey line, and a foot
// labelled in contact gets a green dot. Left limbs are blue, right limbs red.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "model/dataset/clip.h"
#include "model/motion/smpl_body.h"

namespace kinema::model {

struct RgbImage {
  int width = 0;
  int height = 0;
  std::vector<uint8_t> pixels;  // [height][width][3], row-major, top row first
};

struct StickFigureOptions {
  int panel_width = 120;     // px
  int panel_height = 170;    // px
  double view_height = 2.1;  // m of world shown vertically in a panel (from y = -0.1)
  bool front_view = true;
  bool side_view = true;
  int line_width = 3;  // px
};

// Renders poses[frames[k]] into panel k of each enabled view row. `contacts` may be empty.
// Throws std::invalid_argument for an out-of-range frame index or an empty frame list.
RgbImage RenderStickFigures(const std::vector<SmplPose>& poses,
                            const std::vector<FrameContacts>& contacts,
                            const std::vector<int>& frames, const StickFigureOptions& options = {});

// `count` frame indices spread evenly over [0, frame_count).
std::vector<int> EvenlySpacedFrames(int frame_count, int count);

// Documentation pictures: for each family name (all registered families when empty), one clip
// drawn from Rng::ForStream(seed, k) as the data set draws single-segment clips, rendered with
// `panels` evenly spaced frames into <directory>/<family>.png. Returns the paths written. Throws
// std::invalid_argument for an unknown family, std::runtime_error when a file cannot be written.
std::vector<std::string> RenderFamilyPictures(const std::string& directory, uint64_t seed,
                                              const std::vector<std::string>& families,
                                              int panels = 8,
                                              const StickFigureOptions& options = {});

// Writes an 8-bit RGB PNG. Throws std::runtime_error naming the path when it cannot.
void WritePng(const std::string& path, const RgbImage& image);

}  // namespace kinema::model
