#include "sim/report/report_writer.h"

#include <sys/stat.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <exception>
#include <fstream>
#include <memory>
#include <optional>
#include <utility>
#include <vector>

#include "sim/render/font.h"
#include "sim/render/plot.h"
#include "sim/render/video_writer.h"

namespace kinema::sim {
namespace {

void MakeDirectories(const std::string& path) {
  std::string partial;
  size_t start = 0;
  while (start <= path.size()) {
    const size_t slash = path.find('/', start);
    partial = path.substr(0, slash);
    if (!partial.empty() && mkdir(partial.c_str(), 0755) != 0 && errno != EEXIST) {
      throw std::runtime_error(partial +
                               ": cannot create the report folder: " + std::strerror(errno));
    }
    if (slash == std::string::npos) break;
    start = slash + 1;
  }
}

// Written beside and renamed into place, so that whoever watches the folder (a test, a dashboard)
// sees either no file or the whole of it.
void WriteText(const std::string& path, const std::string& text) {
  const std::string partial = path + ".partial";
  std::ofstream out(partial, std::ios::binary | std::ios::trunc);
  out << text;
  out.close();
  if (!out) throw std::runtime_error(partial + ": cannot write the file");
  if (std::rename(partial.c_str(), path.c_str()) != 0) {
    throw std::runtime_error(path + ": cannot write the file: " + std::strerror(errno));
  }
}

PlotSeries Series(const std::optional<MetricSeries>& series, const char* channel,
                  const std::string& label, Rgb color, double scale = 1.0) {
  PlotSeries s;
  s.label = label;
  s.color = color;
  if (!series) return s;
  const int c = series->Find(channel);
  if (c < 0) return s;
  s.x = series->Times();
  s.y = series->Values(static_cast<size_t>(c));
  for (double& v : s.y) v *= scale;
  return s;
}

// A threshold that is judged on the stream's mean, not on each frame.
constexpr char kLimitOnMean[] = "limit (on the mean)";

PlotPanel Panel(const std::string& title, std::vector<PlotSeries> series, double threshold,
                const std::string& threshold_label = "limit") {
  PlotPanel panel;
  panel.title = title;
  panel.series = std::move(series);
  panel.threshold = threshold;
  panel.threshold_label = threshold_label;
  return panel;
}

void Label(Image& image, int x, int y, const std::string& text, int scale) {
  image.FillRect(x, y, TextWidth(text, scale) + 6 * scale, kGlyphHeight * scale + 4, kBlack);
  DrawText(image, x + 3 * scale, y + 3, text, kWhite, scale);
}

std::string TimeLabel(double t) {
  char text[32];
  std::snprintf(text, sizeof(text), "t = %.2f s", t);
  return text;
}

// One picture of stored frame i: the reference, and the simulated robot stored with the same
// frame (if any) beside it or overlaid.
Image RenderStored(Renderer& renderer, const SimRobot& robot, const ValidationResult& r, size_t i,
                   int width, int height) {
  const RenderSettings& s = robot.settings().render;
  const FrameStore& ref = *r.reference_frames;
  const double* ghost = nullptr;
  if (s.show_physics && r.simulated_frames && i < r.simulated_frames->size() &&
      r.simulated_frames->sequence(i) == ref.sequence(i)) {
    ghost = r.simulated_frames->qpos(i);
  }
  if (ghost == nullptr || s.physics_offset_m == 0.0) {
    const CameraView view = FollowCamera(s, ref.qpos(i), robot.root_qpos());
    return renderer.Render(ref.qpos(i), view, width, height, ghost, 0.3f);
  }
  std::vector<double> beside(ghost, ghost + robot.nq());
  double right[2];
  CameraRight(s.camera_azimuth_deg, right);
  beside[robot.root_qpos()] += s.physics_offset_m * right[0];
  beside[robot.root_qpos() + 1] += s.physics_offset_m * right[1];
  const CameraView view = FollowCamera(s, ref.qpos(i), robot.root_qpos(), 0.5 * s.physics_offset_m);
  return renderer.Render(ref.qpos(i), view, width, height, beside.data(), 1.0f);
}

std::string Legend(const SimSettings& settings, const ValidationResult& r) {
  const RenderSettings& s = settings.render;
  if (!s.show_physics || !r.simulated_frames) return "grey: reference motion";
  return s.physics_offset_m > 0 ? "grey: reference, orange (right): free physics"
                                : "grey: reference, orange ghost: free physics";
}

}  // namespace

Image DrawKinematicsPlot(const ValidationResult& r, const SimSettings& settings) {
  const CheckThresholds& t = settings.checks;
  const std::optional<MetricSeries>& k = r.kinematic_series;
  const std::vector<PlotPanel> panels = {
      Panel("ground penetration, deepest body (m)", {Series(k, "max_penetration_m", "", kPlotBlue)},
            t.max_penetration_m),
      Panel("foot sliding, fastest foot in contact (m/s)",
            {Series(k, "foot_slide_speed_mps", "", kPlotBlue)}, t.max_foot_slide_mps, kLimitOnMean),
      Panel("joint-limit margin, tightest joint (rad; < 0 outside)",
            {Series(k, "min_limit_margin_rad", "", kPlotBlue)}, -t.joint_limit_tolerance_rad),
      Panel("joint speed / its limit, fastest joint",
            {Series(k, "max_joint_speed_ratio", "", kPlotBlue)}, 1.0),
      Panel("self-collision, deepest contact (m)",
            {Series(k, "max_self_penetration_m", "", kPlotBlue)}, t.max_self_penetration_m)};
  PlotOptions options;
  options.title = "Kinematic replay: " + r.robot;
  return DrawPlot(panels, options);
}

Image DrawPhysicsPlot(const ValidationResult& r, const SimSettings& settings) {
  const PhysicsSettings& p = settings.physics;
  const std::optional<MetricSeries>& free = r.free_series;
  const std::optional<MetricSeries>& assisted = r.assisted_series;
  const std::vector<PlotPanel> panels = {
      Panel("root height (m)",
            {Series(free, "reference_root_height_m", "reference", kPlotGrey),
             Series(free, "root_height_m", "free", kPlotBlue),
             Series(assisted, "root_height_m", "assisted", kPlotGreen)},
            p.fall_min_root_height_m, "fall height"),
      Panel("joint tracking error, RMS over joints (rad)",
            {Series(free, "joint_rms_error_rad", "free", kPlotBlue),
             Series(assisted, "joint_rms_error_rad", "assisted", kPlotGreen)},
            settings.checks.max_tracking_rms_rad, kLimitOnMean),
      Panel("torque / limit, most loaded joint",
            {Series(free, "torque_ratio_max", "free", kPlotBlue),
             Series(assisted, "torque_ratio_max", "assisted", kPlotGreen)},
            p.saturation_ratio, "saturated"),
      Panel("assistance force / robot weight",
            {Series(assisted, "assist_force_ratio", "assisted", kPlotPurple)},
            settings.checks.max_assist_force_ratio, kLimitOnMean)};
  PlotOptions options;
  options.title = "Physics tracking: " + r.robot;
  if (r.free) options.markers = r.free->fall_times_s;
  options.marker_label = "fall";
  return DrawPlot(panels, options);
}

Image DrawDynamicsPlot(const ValidationResult& r, const SimSettings& settings) {
  const std::optional<MetricSeries>& d = r.dynamics_series;
  const std::vector<PlotPanel> panels = {
      Panel("required ground force / robot weight",
            {Series(d, "required_force_ratio", "", kPlotBlue)}, 1.0, "weight"),
      Panel("unsupported force / robot weight (outside the friction cone, or in flight)",
            {Series(d, "unsupported_force_ratio", "", kPlotBlue)},
            settings.checks.max_unsupported_force_ratio, kLimitOnMean),
      Panel("zero-moment point outside the support polygon (m)",
            {Series(d, "zmp_outside_m", "", kPlotBlue)}, settings.dynamics.zmp_margin_m, "margin")};
  PlotOptions options;
  options.title = "Dynamic feasibility: " + r.robot;
  return DrawPlot(panels, options);
}

Image DrawContactSheet(Renderer& renderer, const SimRobot& robot, const ValidationResult& r) {
  const RenderSettings& s = robot.settings().render;
  if (!r.reference_frames || r.reference_frames->size() == 0) {
    throw std::invalid_argument("DrawContactSheet: no stored frames");
  }
  const FrameStore& ref = *r.reference_frames;
  const size_t tiles = std::min(ref.size(), static_cast<size_t>(s.sheet_columns * s.sheet_rows));
  const int columns = std::min<int>(s.sheet_columns, static_cast<int>(tiles));
  const int rows = static_cast<int>((tiles + columns - 1) / columns);
  const int gap = 4, header = 24;
  Image sheet(columns * s.tile_width + (columns + 1) * gap,
              header + rows * s.tile_height + (rows + 1) * gap, {40, 40, 40});
  DrawText(sheet, gap + 2, 6, r.robot + "  " + r.stream + "   " + Legend(robot.settings(), r),
           kWhite, 2);
  for (size_t k = 0; k < tiles; ++k) {
    const size_t i = tiles == 1 ? 0
                                : static_cast<size_t>(std::lround(static_cast<double>(k) *
                                                                  (ref.size() - 1) / (tiles - 1)));
    Image tile = RenderStored(renderer, robot, r, i, s.tile_width, s.tile_height);
    Label(tile, 4, 4, TimeLabel(ref.time(i)), 1);
    const int column = static_cast<int>(k) % columns, row = static_cast<int>(k) / columns;
    sheet.Paste(tile, gap + column * (s.tile_width + gap),
                header + gap + row * (s.tile_height + gap));
  }
  return sheet;
}

int WriteVideo(Renderer& renderer, const SimRobot& robot, const ValidationResult& r,
               const std::string& path) {
  const RenderSettings& s = robot.settings().render;
  if (!r.reference_frames || r.reference_frames->size() == 0) return 0;
  const FrameStore& ref = *r.reference_frames;
  const double fps = r.fps / static_cast<double>(ref.stride());
  const bool mp4 = path.size() > 4 && path.compare(path.size() - 4, 4, ".mp4") == 0;
  std::unique_ptr<VideoWriter> writer = mp4 ? OpenMp4Writer(path, s.width, s.height, fps, s.ffmpeg)
                                            : OpenGifWriter(path, s.width, s.height, fps);
  for (size_t i = 0; i < ref.size(); ++i) {
    Image frame = RenderStored(renderer, robot, r, i, s.width, s.height);
    Label(frame, 6, 6, TimeLabel(ref.time(i)), 2);
    writer->AddFrame(frame);
  }
  writer->Finish();
  return writer->frames();
}

ReportFiles WriteReport(const ValidationResult& result, const Verdict& verdict,
                        const SimRobot& robot, const std::string& dir, Renderer* renderer,
                        const std::string& no_pictures_reason) {
  const SimSettings& settings = robot.settings();
  MakeDirectories(dir);
  const std::string base = dir.empty() || dir.back() == '/' ? dir : dir + "/";
  ReportFiles files;
  if (result.input.accepted > 0) {
    WritePng(DrawKinematicsPlot(result, settings), base + "plot_kinematics.png");
    files.plots.push_back("plot_kinematics.png");
    if (result.dynamics) {
      WritePng(DrawDynamicsPlot(result, settings), base + "plot_dynamics.png");
      files.plots.push_back("plot_dynamics.png");
    }
    if (result.free || result.assisted) {
      WritePng(DrawPhysicsPlot(result, settings), base + "plot_physics.png");
      files.plots.push_back("plot_physics.png");
    }
  }

  std::exception_ptr picture_error;
  if (!settings.render.enabled) {
    files.notes.push_back("pictures are off (render.enabled: false)");
  } else if (!no_pictures_reason.empty()) {
    files.notes.push_back("pictures not rendered: " + no_pictures_reason);
  } else if (!result.reference_frames || result.reference_frames->size() == 0) {
    files.notes.push_back("no frames to draw");
  } else {
    try {
      std::unique_ptr<Renderer> own;
      if (renderer == nullptr) {
        const int w = std::max(settings.render.width, settings.render.tile_width);
        const int h = std::max(settings.render.height, settings.render.tile_height);
        own = std::make_unique<Renderer>(robot.model(), settings.render, w, h);
        renderer = own.get();
      }
      WritePng(DrawContactSheet(*renderer, robot, result), base + "contact_sheet.png");
      files.contact_sheet = "contact_sheet.png";
      std::string video = settings.render.video;
      if (video == "mp4" && !FfmpegAvailable(settings.render.ffmpeg)) {
        files.notes.push_back("\"" + settings.render.ffmpeg +
                              "\" is not available: the video is a GIF instead of an MP4");
        video = "gif";
      }
      if (video != "none") {
        const std::string name = "motion." + video;
        WriteVideo(*renderer, robot, result, base + name);
        files.video = name;
      }
    } catch (const RenderError& e) {
      files.notes.push_back(std::string("pictures not rendered: ") + e.what());
      picture_error = std::current_exception();
    } catch (const VideoError& e) {
      files.notes.push_back(std::string("video not written: ") + e.what());
      picture_error = std::current_exception();
    }
  }
  WriteText(base + "report.json", ReportJson(result, verdict, settings, files));
  WriteText(base + "report.md", ReportMarkdown(result, verdict, settings, files));
  if (picture_error) std::rethrow_exception(picture_error);
  return files;
}

}  // namespace kinema::sim
