// The stick-figure renderer and PNG writer.
#include "model/dataset/stick_figure.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

namespace kinema::model {
namespace {

namespace fs = std::filesystem;

SynthesizedClip AClip() {
  ClipSpec spec;
  spec.segments.push_back({"wave", WaveParams{}});
  return SynthesizeClip(spec);
}

TEST(StickFigureTest, DrawsPanelsForBothViews) {
  const SynthesizedClip clip = AClip();
  StickFigureOptions options;
  const RgbImage image = RenderStickFigures(clip.poses, clip.contacts, {0, 10, 20}, options);
  EXPECT_EQ(image.width, 3 * options.panel_width);
  EXPECT_EQ(image.height, 2 * options.panel_height);
  ASSERT_EQ(image.pixels.size(), static_cast<size_t>(image.width * image.height * 3));
  int inked = 0, blue = 0, red = 0;
  for (size_t k = 0; k < image.pixels.size(); k += 3) {
    const uint8_t r = image.pixels[k], g = image.pixels[k + 1], b = image.pixels[k + 2];
    inked += r < 200 || g < 200 || b < 200;
    blue += b > 180 && r < 100;
    red += r > 180 && b < 100;
  }
  EXPECT_GT(inked, 1000);
  EXPECT_GT(blue, 100) << "left limbs";
  EXPECT_GT(red, 100) << "right limbs";
  options.side_view = false;
  EXPECT_EQ(RenderStickFigures(clip.poses, {}, {0}, options).height, options.panel_height);
  EXPECT_THROW(RenderStickFigures(clip.poses, {}, {-1}, options), std::invalid_argument);
  EXPECT_THROW(RenderStickFigures(clip.poses, {}, {}, options), std::invalid_argument);
  EXPECT_EQ(EvenlySpacedFrames(100, 5), (std::vector<int>{0, 25, 50, 74, 99}));
}

TEST(StickFigureTest, WritesAPng) {
  const fs::path dir = fs::path(::testing::TempDir()) / ("kinema_png_" + std::to_string(getpid()));
  fs::create_directories(dir);
  const SynthesizedClip clip = AClip();
  const std::string path = (dir / "wave.png").string();
  WritePng(path,
           RenderStickFigures(clip.poses, clip.contacts, EvenlySpacedFrames(clip.poses.size(), 4)));
  std::ifstream in(path, std::ios::binary);
  char signature[8] = {};
  in.read(signature, 8);
  EXPECT_EQ(std::string(signature, 8), std::string("\x89PNG\r\n\x1a\n", 8));
  const std::vector<std::string> written =
      RenderFamilyPictures(dir.string(), 1, {"squat", "run"}, 3);
  ASSERT_EQ(written.size(), 2u);
  EXPECT_TRUE(fs::exists(written[1]));
  EXPECT_THROW(WritePng((dir / "missing" / "x.png").string(), RgbImage{1, 1, {0, 0, 0}}),
               std::runtime_error);
  EXPECT_THROW(RenderFamilyPictures(dir.string(), 1, {"levitate"}), std::invalid_argument);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace kinema::model
