#include "sim/render/image.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <string>

#include "sim/render/font.h"

namespace kinema::sim {
namespace {

std::string TempPath(const std::string& name) {
  return "/tmp/kinema_image_test_" + std::to_string(getpid()) + "_" + name;
}

TEST(ImageTest, RejectsImpossibleSizes) {
  EXPECT_THROW(Image(0, 10), ImageError);
  EXPECT_THROW(Image(10, -1), ImageError);
  EXPECT_THROW(Image(20000, 10), ImageError);
}

TEST(ImageTest, DrawingIsClippedAndExact) {
  Image image(10, 8, {255, 255, 255});
  image.FillRect(-5, -5, 7, 7, {255, 0, 0});  // covers x, y in [0, 2)
  EXPECT_EQ(image.At(0, 0), (Rgb{255, 0, 0}));
  EXPECT_EQ(image.At(1, 1), (Rgb{255, 0, 0}));
  EXPECT_EQ(image.At(2, 2), (Rgb{255, 255, 255}));
  image.DrawLine(0, 7, 9, 7, {0, 0, 255});  // the bottom row
  for (int x = 0; x < 10; ++x) EXPECT_EQ(image.At(x, 7), (Rgb{0, 0, 255})) << x;
  image.DrawLine(-100, -100, 1e12, 1e12, {0, 255, 0});  // far outside: clipped, no hang
  EXPECT_EQ(image.At(5, 5), (Rgb{0, 255, 0}));
  image.Blend(9, 0, {0, 0, 0}, 0.5);
  EXPECT_EQ(image.At(9, 0), (Rgb{128, 128, 128}));
}

TEST(ImageTest, TextHasInkWhereTheGlyphsAre) {
  EXPECT_EQ(TextWidth("abc", 2), 3 * kGlyphWidth * 2);
  Image image(40, 12, {0, 0, 0});
  DrawText(image, 1, 1, "I", {255, 255, 255}, 1);
  // 'I' is ".###." on its top row and "..#.." below.
  EXPECT_EQ(image.At(1 + 1, 1), (Rgb{255, 255, 255}));
  EXPECT_EQ(image.At(1 + 0, 1), (Rgb{0, 0, 0}));
  EXPECT_EQ(image.At(1 + 2, 3), (Rgb{255, 255, 255}));
  EXPECT_EQ(image.At(1 + 1, 3), (Rgb{0, 0, 0}));
  // A space draws nothing; an unknown byte draws '?'.
  Image blank(12, 12, {0, 0, 0});
  DrawText(blank, 0, 0, " ", {255, 255, 255});
  int ink = 0;
  for (int y = 0; y < 12; ++y) {
    for (int x = 0; x < 12; ++x) ink += blank.At(x, y).r > 0;
  }
  EXPECT_EQ(ink, 0);
  DrawText(blank, 0, 0, "\x01", {255, 255, 255});
  EXPECT_EQ(blank.At(1, 0), (Rgb{255, 255, 255}));  // '?' starts ".###."
}

TEST(ImageTest, ResizeAveragesBoxes) {
  Image image(4, 2, {0, 0, 0});
  image.FillRect(0, 0, 2, 2, {200, 100, 0});
  const Image half = Resize(image, 2, 1);
  EXPECT_EQ(half.At(0, 0), (Rgb{200, 100, 0}));
  EXPECT_EQ(half.At(1, 0), (Rgb{0, 0, 0}));
  const Image double_size = Resize(image, 8, 4);
  EXPECT_EQ(double_size.At(3, 3), (Rgb{200, 100, 0}));
  EXPECT_EQ(double_size.At(4, 0), (Rgb{0, 0, 0}));
}

TEST(ImageTest, PngRoundTripKeepsEveryPixel) {
  Image image(17, 9);
  for (int y = 0; y < 9; ++y) {
    for (int x = 0; x < 17; ++x) {
      image.Set(x, y, {static_cast<uint8_t>(x * 15), static_cast<uint8_t>(y * 28), 77});
    }
  }
  const std::string path = TempPath("round_trip.png");
  WritePng(image, path);
  const Image back = ReadPng(path);
  std::remove(path.c_str());
  ASSERT_EQ(back.width(), 17);
  ASSERT_EQ(back.height(), 9);
  for (int y = 0; y < 9; ++y) {
    for (int x = 0; x < 17; ++x) EXPECT_EQ(back.At(x, y), image.At(x, y));
  }
}

TEST(ImageTest, PngErrorsNameThePath) {
  try {
    WritePng(Image(2, 2), "/nonexistent-dir/x.png");
    FAIL();
  } catch (const ImageError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent-dir/x.png"), std::string::npos);
  }
  const std::string path = TempPath("not.png");
  FILE* f = std::fopen(path.c_str(), "wb");
  std::fputs("not a png", f);
  std::fclose(f);
  EXPECT_THROW(ReadPng(path), ImageError);
  std::remove(path.c_str());
}

}  // namespace
}  // namespace kinema::sim
