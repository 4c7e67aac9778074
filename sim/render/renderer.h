// Headless pictures of the robot with MuJoCo's own renderer (mjv_* scene, mjr_* OpenGL) in an
// offscreen EGL context on the device platform (EGL_PLATFORM_DEVICE_EXT): no X server, no
// window; on a machine without a GPU, Mesa's software rasteriser (llvmpipe) does the work.
//
// Every C handle is owned: the EGL display and context (EglContext), MuJoCo's mjvScene and
// mjrContext, the model copy and data. A Renderer makes its context current on the thread that
// creates it and must be used and destroyed on that thread only.
#pragma once

#include <memory>
#include <stdexcept>
#include <string>

#include "retarget/mujoco_model.h"
#include "sim/render/egl_context.h"
#include "sim/render/image.h"
#include "sim/sim_settings.h"

namespace kinema::sim {

// A free camera: looks at `lookat` from `distance` at the given azimuth and elevation.
struct CameraView {
  double lookat[3] = {0, 0, 0.75};  // m, world
  double distance_m = 3.0;
  double azimuth_deg = 140.0;
  double elevation_deg = -15.0;
};
// The settings' camera looking at the root's x, y (from qpos, [nq]) at camera_height_m, moved
// `shift_right_m` to the camera's right.
CameraView FollowCamera(const RenderSettings& settings, const double* qpos, int root_qpos,
                        double shift_right_m = 0.0);
// The horizontal unit vector to the right of a free camera at that azimuth (x, y).
void CameraRight(double azimuth_deg, double right[2]);

class Renderer {
 public:
  // Creates the EGL context and MuJoCo's rendering context for `model` (copied; the copy's
  // offscreen buffer is max_width x max_height with settings.msaa_samples). Throws RenderError.
  Renderer(const mjModel& model, const RenderSettings& settings, int max_width, int max_height);
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  // Renders qpos ([nq]) at width x height (<= the maximum), and, if ghost_qpos is given, a
  // second, orange copy of the robot in that state with opacity ghost_alpha. Throws
  // std::invalid_argument for a size above the maximum.
  Image Render(const double* qpos, const CameraView& camera, int width, int height,
               const double* ghost_qpos = nullptr, float ghost_alpha = 0.3f);

  // Where a world point (m) appears in the last rendered image: pixel x (right), y (down).
  // Returns false if it is behind the camera.
  bool Project(const double world[3], double* x, double* y) const;

  const std::string& description() const { return egl_->description(); }
  int max_width() const { return max_width_; }
  int max_height() const { return max_height_; }

 private:
  struct Gl;                         // mjvScene, mjrContext, options: defined in the .cc
  std::unique_ptr<EglContext> egl_;  // first member: destroyed last
  retarget::UniqueMjModel model_;
  retarget::UniqueMjData data_;
  retarget::UniqueMjData ghost_;
  std::unique_ptr<Gl> gl_;
  int max_width_ = 0, max_height_ = 0;
  int last_width_ = 0, last_height_ = 0;
};

}  // namespace kinema::sim
