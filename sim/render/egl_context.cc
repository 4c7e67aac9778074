#include "sim/render/egl_context.h"

#include <EGL/egl.h>
#include <EGL/eglext.h>
#include <GL/gl.h>

#include <cstdlib>
#include <string>
#include <vector>

namespace kinema::sim {
namespace {

std::string EglErrorName(EGLint error) {
  switch (error) {
    case EGL_SUCCESS:
      return "EGL_SUCCESS";
    case EGL_NOT_INITIALIZED:
      return "EGL_NOT_INITIALIZED";
    case EGL_BAD_ACCESS:
      return "EGL_BAD_ACCESS";
    case EGL_BAD_ALLOC:
      return "EGL_BAD_ALLOC";
    case EGL_BAD_ATTRIBUTE:
      return "EGL_BAD_ATTRIBUTE";
    case EGL_BAD_CONFIG:
      return "EGL_BAD_CONFIG";
    case EGL_BAD_CONTEXT:
      return "EGL_BAD_CONTEXT";
    case EGL_BAD_DISPLAY:
      return "EGL_BAD_DISPLAY";
    case EGL_BAD_MATCH:
      return "EGL_BAD_MATCH";
    case EGL_BAD_PARAMETER:
      return "EGL_BAD_PARAMETER";
    default:
      return "EGL error 0x" + [](EGLint e) {
        char text[16];
        std::snprintf(text, sizeof(text), "%04x", static_cast<unsigned>(e));
        return std::string(text);
      }(error);
  }
}

constexpr char kHint[] =
    " (needs libEGL with the EGL_EXT_platform_device extension and a driver: Debian's "
    "libegl1, libegl-mesa0 and libgl1-mesa-dri give Mesa's software renderer; or set "
    "render.enabled: false)";

constexpr EGLint kMaxDevices = 16;

// The device platform's entry points, looked up at run time (they are EGL extensions).
struct DeviceApi {
  PFNEGLQUERYDEVICESEXTPROC query_devices = nullptr;
  PFNEGLGETPLATFORMDISPLAYEXTPROC platform_display = nullptr;
  PFNEGLQUERYDEVICESTRINGEXTPROC device_string = nullptr;  // optional: for the description
};

DeviceApi LoadDeviceApi() {
  DeviceApi api;
  api.query_devices =
      reinterpret_cast<PFNEGLQUERYDEVICESEXTPROC>(eglGetProcAddress("eglQueryDevicesEXT"));
  api.platform_display = reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(
      eglGetProcAddress("eglGetPlatformDisplayEXT"));
  api.device_string = reinterpret_cast<PFNEGLQUERYDEVICESTRINGEXTPROC>(
      eglGetProcAddress("eglQueryDeviceStringEXT"));
  if (api.query_devices == nullptr || api.platform_display == nullptr) {
    throw RenderError(std::string("EGL: eglQueryDevicesEXT/eglGetPlatformDisplayEXT missing") +
                      kHint);
  }
  return api;
}

// Fills `devices` ([kMaxDevices]) and returns how many there are; throws RenderError if none.
EGLint QueryDevices(const DeviceApi& api, EGLDeviceEXT* devices) {
  EGLint count = 0;
  if (!api.query_devices(kMaxDevices, devices, &count) || count <= 0) {
    const EGLint error = eglGetError();
    throw RenderError(std::string("EGL: no device found") +
                      (error == EGL_SUCCESS ? "" : " (" + EglErrorName(error) + ")") + kHint);
  }
  return count;
}

// An OpenGL context on the initialised `display` (of device `device`), current on this thread
// without a surface; EGL_NO_CONTEXT, with what failed appended to `tried`, if there is none.
EGLContext MakeCurrentContext(EGLDisplay display, EGLint device, std::string* tried) {
  const EGLint attributes[] = {EGL_RED_SIZE,
                               8,
                               EGL_GREEN_SIZE,
                               8,
                               EGL_BLUE_SIZE,
                               8,
                               EGL_ALPHA_SIZE,
                               8,
                               EGL_DEPTH_SIZE,
                               24,
                               EGL_STENCIL_SIZE,
                               8,
                               EGL_COLOR_BUFFER_TYPE,
                               EGL_RGB_BUFFER,
                               EGL_SURFACE_TYPE,
                               EGL_PBUFFER_BIT,
                               EGL_RENDERABLE_TYPE,
                               EGL_OPENGL_BIT,
                               EGL_NONE};
  const std::string name = " device " + std::to_string(device);
  EGLConfig config;
  EGLint configs = 0;
  EGLContext context = EGL_NO_CONTEXT;
  if (!eglChooseConfig(display, attributes, &config, 1, &configs) || configs < 1) {
    *tried += name + ": no RGBA8/depth24/stencil8 OpenGL config;";
  } else if (!eglBindAPI(EGL_OPENGL_API)) {
    *tried += name + ": no desktop OpenGL API;";
  } else if ((context = eglCreateContext(display, config, EGL_NO_CONTEXT, nullptr)) ==
             EGL_NO_CONTEXT) {
    *tried += name + ": eglCreateContext " + EglErrorName(eglGetError()) + ";";
  } else if (!eglMakeCurrent(display, EGL_NO_SURFACE, EGL_NO_SURFACE, context)) {
    *tried += name + ": eglMakeCurrent without a surface " + EglErrorName(eglGetError()) + ";";
    eglDestroyContext(display, context);
    context = EGL_NO_CONTEXT;
  }
  return context;
}

// "EGL <major>.<minor> (<vendor>), device <i> of <count> [<device extensions>]".
std::string DescribeDevice(const DeviceApi& api, EGLDisplay display, EGLDeviceEXT device,
                           EGLint index, EGLint count, EGLint major, EGLint minor) {
  const char* vendor = eglQueryString(display, EGL_VENDOR);
  std::string description = "EGL " + std::to_string(major) + "." + std::to_string(minor) + " (" +
                            (vendor ? vendor : "?") + "), device " + std::to_string(index) +
                            " of " + std::to_string(count);
  if (api.device_string != nullptr) {
    const char* extensions = api.device_string(device, EGL_EXTENSIONS);
    if (extensions != nullptr && *extensions != '\0') {
      description += std::string(" [") + extensions + "]";
    }
  }
  return description;
}

// ", OpenGL <version>, <renderer>" of the current context.
std::string DescribeOpenGl() {
  const char* version = reinterpret_cast<const char*>(glGetString(GL_VERSION));
  const char* renderer = reinterpret_cast<const char*>(glGetString(GL_RENDERER));
  return std::string(", OpenGL ") + (version ? version : "?") + ", " + (renderer ? renderer : "?");
}

}  // namespace

EglContext::EglContext() {
  const DeviceApi api = LoadDeviceApi();
  EGLDeviceEXT devices[kMaxDevices];
  const EGLint count = QueryDevices(api, devices);
  std::string tried;
  for (EGLint i = 0; i < count && display_ == nullptr; ++i) {
    EGLDisplay display = api.platform_display(EGL_PLATFORM_DEVICE_EXT, devices[i], nullptr);
    EGLint major = 0, minor = 0;
    if (display == EGL_NO_DISPLAY || !eglInitialize(display, &major, &minor)) {
      tried +=
          " device " + std::to_string(i) + ": eglInitialize " + EglErrorName(eglGetError()) + ";";
      continue;
    }
    const EGLContext context = MakeCurrentContext(display, i, &tried);
    if (context == EGL_NO_CONTEXT) {
      eglTerminate(display);
      continue;
    }
    display_ = display;
    context_ = context;
    description_ = DescribeDevice(api, display, devices[i], i, count, major, minor);
  }
  if (display_ == nullptr) {
    throw RenderError("EGL: no device gives an OpenGL context:" + tried + kHint);
  }
  description_ += DescribeOpenGl();
}

EglContext::~EglContext() {
  if (display_ != nullptr) {
    eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
    if (context_ != nullptr) eglDestroyContext(display_, context_);
    eglReleaseThread();
    // No eglTerminate: a device's EGLDisplay is one handle for the whole process, shared by
    // every EglContext (the node's report thread has its own), and terminating it would pull
    // it from under the others. It stays initialised until exit, with Mesa's driver loaded
    // (unloading it also made LeakSanitizer report the driver's own allocations as leaks).
  }
}

}  // namespace kinema::sim
