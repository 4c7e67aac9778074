#include "sim/render/video_writer.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace kinema::sim {
namespace {

std::string TempPath(const std::string& name) {
  return "/tmp/kinema_video_test_" + std::to_string(getpid()) + "_" + name;
}

std::string ReadAll(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// An independent GIF reader for the oracle: the frames' palette indices, decoded from the LZW
// data with the textbook decoder.
std::vector<std::vector<uint8_t>> DecodeGif(const std::string& bytes, int* width, int* height) {
  std::vector<std::vector<uint8_t>> frames;
  if (bytes.compare(0, 6, "GIF89a") != 0) return frames;
  const auto u8 = [&](size_t i) { return static_cast<uint8_t>(bytes[i]); };
  *width = u8(6) | (u8(7) << 8);
  *height = u8(8) | (u8(9) << 8);
  size_t p = 13 + 3 * 256;
  while (p < bytes.size()) {
    const uint8_t block = u8(p++);
    if (block == 0x3B) break;
    if (block == 0x21) {  // extension: label, then sub-blocks
      ++p;
      while (u8(p) != 0) p += u8(p) + 1;
      ++p;
      continue;
    }
    if (block != 0x2C) return {};
    p += 9;  // descriptor
    const int min_code = u8(p++);
    std::string data;
    while (u8(p) != 0) {
      data.append(bytes, p + 1, u8(p));
      p += u8(p) + 1;
    }
    ++p;
    const int clear = 1 << min_code, eoi = clear + 1;
    std::vector<std::vector<uint8_t>> table;
    const auto reset = [&] {
      table.clear();
      for (int i = 0; i < clear + 2; ++i) table.push_back({static_cast<uint8_t>(i)});
    };
    reset();
    int size = min_code + 1;
    size_t bit = 0;
    std::vector<uint8_t> out, previous;
    const auto read = [&]() {
      int code = 0;
      for (int i = 0; i < size; ++i, ++bit) {
        if (bit / 8 >= data.size()) return -1;
        code |= ((static_cast<uint8_t>(data[bit / 8]) >> (bit % 8)) & 1) << i;
      }
      return code;
    };
    while (true) {
      const int code = read();
      if (code < 0 || code == eoi) break;
      if (code == clear) {
        reset();
        size = min_code + 1;
        previous.clear();
        continue;
      }
      std::vector<uint8_t> entry;
      if (code < static_cast<int>(table.size())) {
        entry = table[code];
      } else if (!previous.empty()) {
        entry = previous;
        entry.push_back(previous[0]);
      } else {
        return {};
      }
      out.insert(out.end(), entry.begin(), entry.end());
      if (!previous.empty() && table.size() < 4096) {
        std::vector<uint8_t> added = previous;
        added.push_back(entry[0]);
        table.push_back(added);
        if (table.size() == (1u << size) && size < 12) ++size;
      }
      previous = entry;
    }
    frames.push_back(out);
  }
  return frames;
}

Image Pattern(int width, int height, int seed) {
  Image image(width, height);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      image.Set(x, y, GifPaletteColor((x * 7 + y * 13 + seed * 31 + (x * y) % 5) % 256));
    }
  }
  return image;
}

TEST(VideoWriterTest, PaletteMapsItsOwnColoursToThemselves) {
  for (int i = 0; i < 252; ++i) EXPECT_EQ(GifPaletteIndex(GifPaletteColor(i)), i) << i;
  EXPECT_EQ(GifPaletteColor(GifPaletteIndex({255, 255, 255})), (Rgb{255, 255, 255}));
  EXPECT_EQ(GifPaletteColor(GifPaletteIndex({0, 0, 0})), (Rgb{0, 0, 0}));
}

TEST(VideoWriterTest, GifFramesDecodeBackToTheSameIndices) {
  const std::string path = TempPath("frames.gif");
  const int w = 97, h = 61;  // enough pixels to pass 4096 codes and clear the dictionary
  std::vector<Image> frames = {Pattern(w, h, 0), Pattern(w, h, 1), Image(w, h, {0, 0, 0})};
  {
    std::unique_ptr<VideoWriter> writer = OpenGifWriter(path, w, h, 10.0);
    for (const Image& f : frames) writer->AddFrame(f);
    EXPECT_THROW(writer->AddFrame(Image(w + 1, h)), VideoError);
    writer->Finish();
    EXPECT_EQ(writer->frames(), 3);
  }
  int dw = 0, dh = 0;
  const std::vector<std::vector<uint8_t>> decoded = DecodeGif(ReadAll(path), &dw, &dh);
  std::remove(path.c_str());
  ASSERT_EQ(decoded.size(), 3u);
  EXPECT_EQ(dw, w);
  EXPECT_EQ(dh, h);
  for (size_t f = 0; f < frames.size(); ++f) {
    ASSERT_EQ(decoded[f].size(), static_cast<size_t>(w * h)) << f;
    for (int y = 0; y < h; ++y) {
      for (int x = 0; x < w; ++x) {
        ASSERT_EQ(decoded[f][y * w + x], GifPaletteIndex(frames[f].At(x, y)))
            << "frame " << f << " x " << x << " y " << y;
      }
    }
  }
}

TEST(VideoWriterTest, Mp4ThroughFfmpegHasEveryFrame) {
  // ffmpeg is installed by launch/setup.sh: its absence is a failure here, not a skip.
  ASSERT_TRUE(FfmpegAvailable("ffmpeg")) << "ffmpeg is missing (launch/setup.sh installs it)";
  const std::string path = TempPath("frames.mp4");
  {
    std::unique_ptr<VideoWriter> writer = OpenMp4Writer(path, 65, 48, 12.0, "ffmpeg");
    for (int i = 0; i < 7; ++i) writer->AddFrame(Pattern(65, 48, i));  // odd width: padded
    writer->Finish();
  }
  const std::string probe_out = TempPath("probe.txt");
  const std::string command =
      "ffprobe -v error -count_frames -select_streams v:0 -show_entries "
      "stream=nb_read_frames,width,height -of csv=p=0 " +
      path + " > " + probe_out;
  ASSERT_EQ(std::system(command.c_str()), 0);
  std::string probe = ReadAll(probe_out);
  std::remove(probe_out.c_str());
  std::remove(path.c_str());
  EXPECT_EQ(probe, "66,48,7\n");
}

TEST(VideoWriterTest, MissingFfmpegIsAClearError) {
  EXPECT_FALSE(FfmpegAvailable("/nonexistent/ffmpeg"));
  try {
    OpenMp4Writer(TempPath("x.mp4"), 16, 16, 10, "/nonexistent/ffmpeg");
    FAIL();
  } catch (const VideoError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/ffmpeg"), std::string::npos);
  }
}

TEST(VideoWriterTest, AFailingFfmpegIsReportedNotASignal) {
  // ffmpeg refuses an output it cannot create; writing frames then fails with EPIPE (SIGPIPE is
  // blocked while writing), or Finish reports its exit status.
  bool reported = false;
  try {
    std::unique_ptr<VideoWriter> writer =
        OpenMp4Writer("/nonexistent-dir/x.mp4", 64, 48, 10, "ffmpeg");
    for (int i = 0; i < 200; ++i) writer->AddFrame(Pattern(64, 48, i));
    writer->Finish();
  } catch (const VideoError& e) {
    reported = true;
  }
  EXPECT_TRUE(reported);
}

}  // namespace
}  // namespace kinema::sim
