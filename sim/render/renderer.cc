#include "sim/render/renderer.h"

#include <GL/gl.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <stdexcept>

#ifndef GL_MAX_RENDERBUFFER_SIZE
#define GL_MAX_RENDERBUFFER_SIZE 0x84E8
#endif

namespace kinema::sim {
namespace {

constexpr float kGhostRgb[3] = {1.0f, 0.55f, 0.1f};

// mjr_makeContext calls mju_error (which exits) when OpenGL is too old or lacks framebuffer
// objects: check those first and report them as RenderError.
void CheckOpenGl(int width, int height) {
  const char* version = reinterpret_cast<const char*>(glGetString(GL_VERSION));
  if (version == nullptr) throw RenderError("OpenGL: glGetString(GL_VERSION) failed");
  int major = 0, minor = 0;
  std::sscanf(version, "%d.%d", &major, &minor);
  if (major * 10 + minor < 15) {
    throw RenderError(std::string("OpenGL ") + version + ": MuJoCo needs 1.5 or newer");
  }
  const char* extensions = reinterpret_cast<const char*>(glGetString(GL_EXTENSIONS));
  if (major < 3 &&
      (extensions == nullptr || std::strstr(extensions, "GL_ARB_framebuffer_object") == nullptr)) {
    throw RenderError(std::string("OpenGL ") + version +
                      ": MuJoCo's offscreen rendering needs GL_ARB_framebuffer_object");
  }
  GLint max_size = 0;
  glGetIntegerv(GL_MAX_RENDERBUFFER_SIZE, &max_size);
  if (max_size > 0 && (width > max_size || height > max_size)) {
    throw RenderError("OpenGL: offscreen size " + std::to_string(width) + "x" +
                      std::to_string(height) + " exceeds GL_MAX_RENDERBUFFER_SIZE " +
                      std::to_string(max_size));
  }
}

}  // namespace

struct Renderer::Gl {
  mjvScene scene;
  mjrContext context;
  mjvOption option;
  mjvCamera camera;
  mjvPerturb perturb;
  mjvGLCamera last_camera;
  bool scene_made = false;
  bool context_made = false;
  bool shadows = false;
  bool reflections = false;
  Gl() {
    mjv_defaultScene(&scene);
    mjr_defaultContext(&context);
    mjv_defaultOption(&option);
    mjv_defaultCamera(&camera);
    mjv_defaultPerturb(&perturb);
    std::memset(&last_camera, 0, sizeof(last_camera));
  }
  ~Gl() {
    if (context_made) mjr_freeContext(&context);
    if (scene_made) mjv_freeScene(&scene);
  }
  Gl(const Gl&) = delete;
  Gl& operator=(const Gl&) = delete;
};

void CameraRight(double azimuth_deg, double right[2]) {
  // MuJoCo's free camera looks along (cos az, sin az) horizontally; its right is that turned
  // by -90 degrees.
  const double az = azimuth_deg * M_PI / 180.0;
  right[0] = std::sin(az);
  right[1] = -std::cos(az);
}

CameraView FollowCamera(const RenderSettings& settings, const double* qpos, int root_qpos,
                        double shift_right_m) {
  CameraView view;
  double right[2];
  CameraRight(settings.camera_azimuth_deg, right);
  view.lookat[0] = qpos[root_qpos] + shift_right_m * right[0];
  view.lookat[1] = qpos[root_qpos + 1] + shift_right_m * right[1];
  view.lookat[2] = settings.camera_height_m;
  view.distance_m = settings.camera_distance_m;
  view.azimuth_deg = settings.camera_azimuth_deg;
  view.elevation_deg = settings.camera_elevation_deg;
  return view;
}

Renderer::Renderer(const mjModel& model, const RenderSettings& settings, int max_width,
                   int max_height)
    : max_width_(max_width), max_height_(max_height) {
  if (max_width < 1 || max_height < 1) {
    throw std::invalid_argument("Renderer: size " + std::to_string(max_width) + "x" +
                                std::to_string(max_height));
  }
  egl_ = std::make_unique<EglContext>();
  CheckOpenGl(max_width, max_height);
  mjModel* copy = mj_copyModel(nullptr, &model);
  if (copy == nullptr) throw RenderError("mj_copyModel failed (out of memory?)");
  model_.reset(copy);
  model_->vis.global.offwidth = max_width;
  model_->vis.global.offheight = max_height;
  model_->vis.quality.offsamples = settings.msaa_samples;
  data_ = retarget::MakeData(*model_);
  ghost_ = retarget::MakeData(*model_);
  gl_ = std::make_unique<Gl>();
  gl_->shadows = settings.shadows;
  gl_->reflections = settings.reflections;
  mjv_makeScene(model_.get(), &gl_->scene, 2 * model_->ngeom + 200);
  gl_->scene_made = true;
  mjr_makeContext(model_.get(), &gl_->context, mjFONTSCALE_100);
  gl_->context_made = true;
  mjr_setBuffer(mjFB_OFFSCREEN, &gl_->context);
  if (gl_->context.currentBuffer != mjFB_OFFSCREEN) {
    throw RenderError("MuJoCo could not select its offscreen framebuffer");
  }
}

Renderer::~Renderer() = default;

Image Renderer::Render(const double* qpos, const CameraView& view, int width, int height,
                       const double* ghost_qpos, float ghost_alpha) {
  if (width < 1 || height < 1 || width > max_width_ || height > max_height_) {
    throw std::invalid_argument("Renderer::Render: " + std::to_string(width) + "x" +
                                std::to_string(height) + " is outside 1x1.." +
                                std::to_string(max_width_) + "x" + std::to_string(max_height_));
  }
  const mjModel* m = model_.get();
  std::memcpy(data_->qpos, qpos, sizeof(mjtNum) * m->nq);
  mj_forward(m, data_.get());
  mjvCamera& camera = gl_->camera;
  camera.type = mjCAMERA_FREE;
  for (int k = 0; k < 3; ++k) camera.lookat[k] = view.lookat[k];
  camera.distance = view.distance_m;
  camera.azimuth = view.azimuth_deg;
  camera.elevation = view.elevation_deg;
  mjvScene& scene = gl_->scene;
  mjv_updateScene(m, data_.get(), &gl_->option, &gl_->perturb, &camera, mjCAT_ALL, &scene);
  if (ghost_qpos != nullptr) {
    std::memcpy(ghost_->qpos, ghost_qpos, sizeof(mjtNum) * m->nq);
    mj_forward(m, ghost_.get());
    const int first = scene.ngeom;
    mjv_addGeoms(m, ghost_.get(), &gl_->option, &gl_->perturb, mjCAT_DYNAMIC, &scene);
    for (int i = first; i < scene.ngeom; ++i) {
      for (int k = 0; k < 3; ++k) scene.geoms[i].rgba[k] = kGhostRgb[k];
      scene.geoms[i].rgba[3] = ghost_alpha;
      scene.geoms[i].transparent = ghost_alpha < 1.0f;
    }
  }
  scene.flags[mjRND_SHADOW] = gl_->shadows ? 1 : 0;
  scene.flags[mjRND_REFLECTION] = gl_->reflections ? 1 : 0;
  const mjrRect viewport = {0, 0, width, height};
  mjr_render(viewport, &scene, &gl_->context);
  gl_->last_camera = mjv_averageCamera(&scene.camera[0], &scene.camera[1]);
  last_width_ = width;
  last_height_ = height;

  Image image(width, height);
  std::vector<unsigned char> rgb(static_cast<size_t>(width) * height * 3);
  mjr_readPixels(rgb.data(), nullptr, viewport, &gl_->context);
  const size_t row = static_cast<size_t>(width) * 3;
  for (int y = 0; y < height; ++y) {  // OpenGL's first row is the bottom one
    std::memcpy(image.data() + y * row, rgb.data() + (height - 1 - y) * row, row);
  }
  return image;
}

bool Renderer::Project(const double world[3], double* x, double* y) const {
  const mjvGLCamera& c = gl_->last_camera;
  if (last_width_ == 0) return false;
  const double f[3] = {c.forward[0], c.forward[1], c.forward[2]};
  const double u[3] = {c.up[0], c.up[1], c.up[2]};
  const double r[3] = {f[1] * u[2] - f[2] * u[1], f[2] * u[0] - f[0] * u[2],
                       f[0] * u[1] - f[1] * u[0]};
  const double d[3] = {world[0] - c.pos[0], world[1] - c.pos[1], world[2] - c.pos[2]};
  const double xc = d[0] * r[0] + d[1] * r[1] + d[2] * r[2];
  const double yc = d[0] * u[0] + d[1] * u[1] + d[2] * u[2];
  const double zc = d[0] * f[0] + d[1] * f[1] + d[2] * f[2];
  if (zc <= c.frustum_near) return false;
  const double height = c.frustum_top - c.frustum_bottom;
  const double half_width = 0.5 * last_width_ / last_height_ * height;
  const double xn = (c.frustum_near * xc / zc - c.frustum_center) / half_width;
  const double yn = (2.0 * c.frustum_near * yc / zc - (c.frustum_top + c.frustum_bottom)) / height;
  *x = 0.5 * (xn + 1.0) * last_width_;
  *y = (1.0 - 0.5 * (yn + 1.0)) * last_height_;
  return true;
}

}  // namespace kinema::sim
