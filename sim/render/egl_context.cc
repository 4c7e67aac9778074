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

}  // namespace

EglContext::EglContext() {
  const auto query_devices =
      reinterpret_cast<PFNEGLQUERYDEVICESEXTPROC>(eglGetProcAddress("eglQueryDevicesEXT"));
  const auto platform_display = reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(
      eglGetProcAddress("eglGetPlatformDisplayEXT"));
  const auto device_string = reinterpret_cast<PFNEGLQUERYDEVICESTRINGEXTPROC>(
      eglGetProcAddress("eglQueryDeviceStringEXT"));
  if (query_devices == nullptr || platform_display == nullptr) {
    throw RenderError(std::string("EGL: eglQueryDevicesEXT/eglGetPlatformDisplayEXT missing") +
                      kHint);
  }
  EGLDeviceEXT devices[16];
  EGLint count = 0;
  if (!query_devices(16, devices, &count) || count <= 0) {
    const EGLint error = eglGetError();
    throw RenderError(std::string("EGL: no device found") +
                      (error == EGL_SUCCESS ? "" : " (" + EglErrorName(error) + ")") + kHint);
  }
  std::string tried;
  for (EGLint i = 0; i < count && display_ == nullptr; ++i) {
    EGLDisplay display = platform_display(EGL_PLATFORM_DEVICE_EXT, devices[i], nullptr);
    EGLint major = 0, minor = 0;
    if (display == EGL_NO_DISPLAY || !eglInitialize(display, &major, &minor)) {
      tried +=
          " device " + std::to_string(i) + ": eglInitialize " + EglErrorName(eglGetError()) + ";";
      continue;
    }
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
    EGLConfig config;
    EGLint configs = 0;
    EGLContext context = EGL_NO_CONTEXT;
    if (!eglChooseConfig(display, attributes, &config, 1, &configs) || configs < 1) {
      tried += " device " + std::to_string(i) + ": no RGBA8/depth24/stencil8 OpenGL config;";
    } else if (!eglBindAPI(EGL_OPENGL_API)) {
      tried += " device " + std::to_string(i) + ": no desktop OpenGL API;";
    } else if ((context = eglCreateContext(display, config, EGL_NO_CONTEXT, nullptr)) ==
               EGL_NO_CONTEXT) {
      tried += " device " + std::to_string(i) + ": eglCreateContext " +
               EglErrorName(eglGetError()) + ";";
    } else if (!eglMakeCurrent(display, EGL_NO_SURFACE, EGL_NO_SURFACE, context)) {
      tried += " device " + std::to_string(i) + ": eglMakeCurrent without a surface " +
               EglErrorName(eglGetError()) + ";";
      eglDestroyContext(display, context);
      context = EGL_NO_CONTEXT;
    }
    if (context == EGL_NO_CONTEXT) {
      eglTerminate(display);
      continue;
    }
    display_ = display;
    context_ = context;
    const char* vendor = eglQueryString(display, EGL_VENDOR);
    description_ = "EGL " + std::to_string(major) + "." + std::to_string(minor) + " (" +
                   (vendor ? vendor : "?") + "), device " + std::to_string(i) + " of " +
                   std::to_string(count);
    if (device_string != nullptr) {
      const char* extensions = device_string(devices[i], EGL_EXTENSIONS);
      if (extensions != nullptr && *extensions != '\0') {
        description_ += std::string(" [") + extensions + "]";
      }
    }
  }
  if (display_ == nullptr) {
    throw RenderError("EGL: no device gives an OpenGL context:" + tried + kHint);
  }
  const char* version = reinterpret_cast<const char*>(glGetString(GL_VERSION));
  const char* renderer = reinterpret_cast<const char*>(glGetString(GL_RENDERER));
  description_ +=
      std::string(", OpenGL ") + (version ? version : "?") + ", " + (renderer ? renderer : "?");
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
