#include "sim/render/video_writer.h"

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <vector>

extern char** environ;

namespace kinema::sim {
namespace {

// ---- GIF ----------------------------------------------------------------------------------

constexpr int kRedLevels = 6, kGreenLevels = 7, kBlueLevels = 6;  // 252 colours
constexpr int kCubeSize = kRedLevels * kGreenLevels * kBlueLevels;

uint8_t Level(int index, int levels) {
  return static_cast<uint8_t>(std::lround(index * 255.0 / (levels - 1)));
}

class GifWriter final : public VideoWriter {
 public:
  GifWriter(const std::string& path, int width, int height, double fps)
      : path_(path), width_(width), height_(height) {
    if (width <= 0 || height <= 0 || width > 16384 || height > 16384) {
      throw VideoError(path + ": GIF size " + std::to_string(width) + "x" + std::to_string(height) +
                       " is outside 1..16384");
    }
    delay_ = static_cast<int>(std::lround(100.0 / (fps > 0 ? fps : 10.0)));
    delay_ = std::max(delay_, 2);  // browsers treat shorter delays as 10
    file_.open(path, std::ios::binary | std::ios::trunc);
    if (!file_) throw VideoError(path + ": cannot create the GIF file");
    std::string header = "GIF89a";
    Put16(header, width);
    Put16(header, height);
    header += static_cast<char>(0xF7);  // global colour table, 8 bits/colour, 256 entries
    header += '\0';                     // background colour index
    header += '\0';                     // pixel aspect ratio: unspecified
    for (int i = 0; i < 256; ++i) {
      const Rgb c = GifPaletteColor(i);
      header += static_cast<char>(c.r);
      header += static_cast<char>(c.g);
      header += static_cast<char>(c.b);
    }
    // NETSCAPE2.0 application extension: loop forever.
    header += "\x21\xFF\x0BNETSCAPE2.0\x03\x01";
    header += std::string("\x00\x00\x00", 3);
    Write(header);
    indices_.resize(static_cast<size_t>(width) * height);
    next_.assign(4096 * 256, 0);
  }

  void AddFrame(const Image& frame) override {
    if (frame.width() != width_ || frame.height() != height_) {
      throw VideoError(path_ + ": frame of " + std::to_string(frame.width()) + "x" +
                       std::to_string(frame.height()) + ", expected " + std::to_string(width_) +
                       "x" + std::to_string(height_));
    }
    for (int y = 0; y < height_; ++y) {
      for (int x = 0; x < width_; ++x) {
        indices_[static_cast<size_t>(y) * width_ + x] =
            static_cast<uint8_t>(GifPaletteIndex(frame.At(x, y)));
      }
    }
    std::string block;
    block += "\x21\xF9\x04";  // graphic control extension
    block += '\0';            // no transparency, no disposal
    Put16(block, delay_);
    block += '\0';
    block += '\0';
    block += '\x2C';  // image descriptor
    Put16(block, 0);
    Put16(block, 0);
    Put16(block, width_);
    Put16(block, height_);
    block += '\0';    // no local colour table, not interlaced
    block += '\x08';  // LZW minimum code size
    Compress(block);
    block += '\0';  // end of image data
    Write(block);
    ++frames_;
  }

  void Finish() override {
    if (finished_) return;
    Write(";");
    file_.close();
    if (!file_) throw VideoError(path_ + ": cannot complete the GIF file");
    finished_ = true;
  }
  int frames() const override { return frames_; }

 private:
  static void Put16(std::string& s, int v) {
    s += static_cast<char>(v & 0xFF);
    s += static_cast<char>((v >> 8) & 0xFF);
  }
  void Write(const std::string& bytes) {
    file_.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    if (!file_) throw VideoError(path_ + ": write failed");
  }

  // Variable-length-code LZW as GIF specifies it: codes of 9 to 12 bits, least significant bit
  // first, packed into sub-blocks of at most 255 bytes.
  void Compress(std::string& out) {
    constexpr int kMinCodeSize = 8;
    constexpr int kClear = 1 << kMinCodeSize;
    std::string packed;
    uint32_t bits = 0;
    int nbits = 0;
    const auto emit = [&](int code, int size) {
      bits |= static_cast<uint32_t>(code) << nbits;
      nbits += size;
      while (nbits >= 8) {
        packed += static_cast<char>(bits & 0xFF);
        bits >>= 8;
        nbits -= 8;
      }
    };
    std::fill(next_.begin(), next_.end(), 0);
    int code_size = kMinCodeSize + 1;
    int max_code = kClear + 1;
    emit(kClear, code_size);
    int current = -1;
    for (uint8_t value : indices_) {
      if (current < 0) {
        current = value;
      } else if (next_[static_cast<size_t>(current) * 256 + value] != 0) {
        current = next_[static_cast<size_t>(current) * 256 + value];
      } else {
        emit(current, code_size);
        next_[static_cast<size_t>(current) * 256 + value] = static_cast<uint16_t>(++max_code);
        if (max_code >= (1 << code_size)) ++code_size;
        if (max_code == 4095) {
          emit(kClear, code_size);
          std::fill(next_.begin(), next_.end(), 0);
          code_size = kMinCodeSize + 1;
          max_code = kClear + 1;
        }
        current = value;
      }
    }
    emit(current, code_size);
    emit(kClear, code_size);
    emit(kClear + 1, kMinCodeSize + 1);
    if (nbits > 0) packed += static_cast<char>(bits & 0xFF);
    for (size_t i = 0; i < packed.size(); i += 255) {
      const size_t n = std::min<size_t>(255, packed.size() - i);
      out += static_cast<char>(n);
      out.append(packed, i, n);
    }
  }

  std::string path_;
  int width_, height_;
  int delay_ = 10;  // 1/100 s
  int frames_ = 0;
  bool finished_ = false;
  std::ofstream file_;
  std::vector<uint8_t> indices_;  // [height * width] palette indices of the current frame
  std::vector<uint16_t> next_;    // [4096][256] LZW dictionary: code of prefix + byte, 0 = none
};

// ---- ffmpeg -------------------------------------------------------------------------------

// Blocks SIGPIPE in this thread while writing to the pipe, so a dead ffmpeg makes write()
// fail with EPIPE instead of killing the process; a SIGPIPE raised meanwhile is consumed.
class ScopedSigpipeBlock {
 public:
  ScopedSigpipeBlock() {
    sigset_t pipe_only;
    sigemptyset(&pipe_only);
    sigaddset(&pipe_only, SIGPIPE);
    pthread_sigmask(SIG_BLOCK, &pipe_only, &previous_);
  }
  ~ScopedSigpipeBlock() {
    sigset_t pipe_only;
    sigemptyset(&pipe_only);
    sigaddset(&pipe_only, SIGPIPE);
    const timespec zero{0, 0};
    while (sigtimedwait(&pipe_only, nullptr, &zero) == SIGPIPE) {
    }
    pthread_sigmask(SIG_SETMASK, &previous_, nullptr);
  }
  ScopedSigpipeBlock(const ScopedSigpipeBlock&) = delete;
  ScopedSigpipeBlock& operator=(const ScopedSigpipeBlock&) = delete;

 private:
  sigset_t previous_;
};

std::string Tail(const std::string& path, size_t max_bytes) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  std::string s = text.str();
  if (s.size() > max_bytes) s = "..." + s.substr(s.size() - max_bytes);
  while (!s.empty() && (s.back() == '\n' || s.back() == '\r')) s.pop_back();
  return s;
}

// Starts `argv` with stdin from `stdin_fd` (or /dev/null), stdout to /dev/null and stderr to
// `stderr_path` (or /dev/null). Returns the pid, or -1 with errno set.
pid_t Spawn(const std::vector<std::string>& argv, int stdin_fd, const std::string& stderr_path,
            int close_fd) {
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  if (stdin_fd >= 0) {
    posix_spawn_file_actions_adddup2(&actions, stdin_fd, STDIN_FILENO);
  } else {
    posix_spawn_file_actions_addopen(&actions, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
  }
  if (close_fd >= 0) posix_spawn_file_actions_addclose(&actions, close_fd);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&actions, STDERR_FILENO,
                                   stderr_path.empty() ? "/dev/null" : stderr_path.c_str(),
                                   O_WRONLY | O_CREAT | O_TRUNC, 0644);
  // The child starts with no blocked signals (a node blocks SIGINT/SIGTERM for its signalfd).
  posix_spawnattr_t attr;
  posix_spawnattr_init(&attr);
  sigset_t none;
  sigemptyset(&none);
  posix_spawnattr_setsigmask(&attr, &none);
  posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETSIGMASK);
  std::vector<char*> args;
  for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  pid_t pid = -1;
  const int rc = posix_spawnp(&pid, args[0], &actions, &attr, args.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  posix_spawnattr_destroy(&attr);
  if (rc != 0) {
    errno = rc;
    return -1;
  }
  return pid;
}

int WaitExit(pid_t pid) {
  int status = 0;
  while (waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) return -1;
  }
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

class Mp4Writer final : public VideoWriter {
 public:
  Mp4Writer(const std::string& path, int width, int height, double fps, const std::string& ffmpeg)
      : path_(path), log_path_(path + ".ffmpeg.log"), width_(width), height_(height) {
    if (width <= 0 || height <= 0 || width > 16384 || height > 16384) {
      throw VideoError(path + ": video size " + std::to_string(width) + "x" +
                       std::to_string(height) + " is outside 1..16384");
    }
    int fds[2];
    if (pipe2(fds, O_CLOEXEC) != 0) throw VideoError("cannot create a pipe for ffmpeg");
    char rate[32];
    std::snprintf(rate, sizeof(rate), "%.6g", fps > 0 ? fps : 10.0);
    const std::vector<std::string> argv = {
        ffmpeg,     "-hide_banner", "-loglevel",
        "error",    "-nostdin",     "-y",
        "-f",       "rawvideo",     "-pix_fmt",
        "rgb24",    "-s",           std::to_string(width) + "x" + std::to_string(height),
        "-r",       rate,           "-i",
        "pipe:0",   "-vf",          "pad=ceil(iw/2)*2:ceil(ih/2)*2",
        "-c:v",     "libx264",      "-preset",
        "veryfast", "-crf",         "28",
        "-pix_fmt", "yuv420p",      "-threads",
        "1",        "-movflags",    "+faststart",
        path};
    // "-nostdin" only stops ffmpeg reading commands from the terminal; frames come on pipe:0.
    pid_ = Spawn(argv, fds[0], log_path_, fds[1]);
    const int spawn_errno = errno;
    close(fds[0]);
    if (pid_ < 0) {
      close(fds[1]);
      throw VideoError("cannot start \"" + ffmpeg + "\" for " + path + ": " +
                       std::strerror(spawn_errno) +
                       " (install Debian's ffmpeg, or set render.video: gif)");
    }
    fd_ = fds[1];
  }
  ~Mp4Writer() override {
    if (fd_ >= 0) close(fd_);
    if (pid_ > 0) {
      kill(pid_, SIGTERM);
      WaitExit(pid_);
    }
    std::remove(log_path_.c_str());
  }

  void AddFrame(const Image& frame) override {
    if (frame.width() != width_ || frame.height() != height_) {
      throw VideoError(path_ + ": frame of " + std::to_string(frame.width()) + "x" +
                       std::to_string(frame.height()) + ", expected " + std::to_string(width_) +
                       "x" + std::to_string(height_));
    }
    if (fd_ < 0) throw VideoError(path_ + ": the video is already finished");
    ScopedSigpipeBlock no_sigpipe;
    const uint8_t* p = frame.data();
    size_t left = frame.size_bytes();
    while (left > 0) {
      const ssize_t n = write(fd_, p, left);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) {
        const int e = errno;
        close(fd_);
        fd_ = -1;
        const int status = WaitExit(pid_);
        pid_ = -1;
        throw VideoError(path_ + ": ffmpeg stopped reading frames (" + std::strerror(e) +
                         ", exit status " + std::to_string(status) + "): " + Tail(log_path_, 400));
      }
      p += n;
      left -= static_cast<size_t>(n);
    }
    ++frames_;
  }

  void Finish() override {
    if (pid_ < 0) return;
    close(fd_);
    fd_ = -1;
    const int status = WaitExit(pid_);
    pid_ = -1;
    if (status != 0) {
      throw VideoError(path_ + ": ffmpeg exited with status " + std::to_string(status) + ": " +
                       Tail(log_path_, 400));
    }
  }
  int frames() const override { return frames_; }

 private:
  std::string path_;
  std::string log_path_;
  int width_, height_;
  int fd_ = -1;
  pid_t pid_ = -1;
  int frames_ = 0;
};

}  // namespace

int GifPaletteIndex(Rgb c) {
  const int r = (c.r * (kRedLevels - 1) + 127) / 255;
  const int g = (c.g * (kGreenLevels - 1) + 127) / 255;
  const int b = (c.b * (kBlueLevels - 1) + 127) / 255;
  return (r * kGreenLevels + g) * kBlueLevels + b;
}

Rgb GifPaletteColor(int index) {
  if (index < 0 || index >= 256) return {};
  if (index >= kCubeSize) {  // the four extra entries: greys between the cube's levels
    const uint8_t v = static_cast<uint8_t>(32 + (index - kCubeSize) * 64);
    return {v, v, v};
  }
  const int b = index % kBlueLevels;
  const int g = (index / kBlueLevels) % kGreenLevels;
  const int r = index / (kBlueLevels * kGreenLevels);
  return {Level(r, kRedLevels), Level(g, kGreenLevels), Level(b, kBlueLevels)};
}

std::unique_ptr<VideoWriter> OpenGifWriter(const std::string& path, int width, int height,
                                           double fps) {
  return std::make_unique<GifWriter>(path, width, height, fps);
}

std::unique_ptr<VideoWriter> OpenMp4Writer(const std::string& path, int width, int height,
                                           double fps, const std::string& ffmpeg_program) {
  return std::make_unique<Mp4Writer>(path, width, height, fps, ffmpeg_program);
}

bool FfmpegAvailable(const std::string& ffmpeg_program) {
  const pid_t pid = Spawn({ffmpeg_program, "-version"}, -1, "", -1);
  return pid > 0 && WaitExit(pid) == 0;
}

}  // namespace kinema::sim
