// Animations of rendered frames: an animated GIF written by our own encoder (no dependency),
// or an H.264 MP4 written by piping raw frames to an `ffmpeg` process.
#pragma once

#include <memory>
#include <stdexcept>
#include <string>

#include "sim/render/image.h"

namespace kinema::sim {

class VideoError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Frames are added one at a time; every frame has the size given when opening. Not copyable.
// Finish() completes the file; a writer destroyed without Finish() leaves an incomplete file.
class VideoWriter {
 public:
  virtual ~VideoWriter() = default;
  // Throws VideoError for a frame of another size or a write failure.
  virtual void AddFrame(const Image& frame) = 0;
  // Throws VideoError when the file cannot be completed (for MP4: ffmpeg's exit status and
  // the last lines it printed).
  virtual void Finish() = 0;
  virtual int frames() const = 0;
};

// GIF89a, looping, `fps` frames per second (rounded to GIF's 1/100 s delays), one fixed
// 256-colour palette (a 6x7x6 colour cube plus greys), no dithering. Throws VideoError when the
// file cannot be created or the size is not 1..16384.
std::unique_ptr<VideoWriter> OpenGifWriter(const std::string& path, int width, int height,
                                           double fps);

// MP4 (H.264, yuv420p) through `ffmpeg_program` (looked up in PATH), which must be able to
// encode with libx264 (Debian's ffmpeg can). Throws VideoError when it cannot be started.
// Odd sizes are padded by one pixel.
std::unique_ptr<VideoWriter> OpenMp4Writer(const std::string& path, int width, int height,
                                           double fps, const std::string& ffmpeg_program);

// Whether `ffmpeg_program -version` runs and exits with 0.
bool FfmpegAvailable(const std::string& ffmpeg_program);

// The palette index GIF frames use for a colour, and the colour of an index (exposed for tests).
int GifPaletteIndex(Rgb c);
Rgb GifPaletteColor(int index);

}  // namespace kinema::sim
