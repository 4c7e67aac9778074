// An offscreen OpenGL context through EGL on the device platform (EGL_PLATFORM_DEVICE_EXT): no X
// server, no window; on a machine without a GPU, Mesa's software rasteriser (llvmpipe).
#pragma once

#include <stdexcept>
#include <string>

namespace kinema::sim {

// No usable EGL/OpenGL (no device, no driver, too old a GL): what() says what was tried and
// what to install or configure (render.enabled: false turns pictures off).
class RenderError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// An EGL display on the first device that initialises, with an OpenGL (compatibility) context
// current on the calling thread and no surface (MuJoCo renders into its own framebuffer).
// Destruction frees the context; the display, shared by the process, stays initialised.
class EglContext {
 public:
  EglContext();  // throws RenderError
  ~EglContext();
  EglContext(const EglContext&) = delete;
  EglContext& operator=(const EglContext&) = delete;

  // e.g. "EGL 1.5 (Mesa Project), device 0 of 1 [EGL_MESA_device_software], OpenGL 4.5 ...
  // llvmpipe (LLVM 15.0.6, 256 bits)".
  const std::string& description() const { return description_; }

 private:
  void* display_ = nullptr;  // EGLDisplay
  void* context_ = nullptr;  // EGLContext
  std::string description_;
};

}  // namespace kinema::sim
