// A report folder: report.json, report.md, plots of the key metrics over time (PNG), and
// pictures of the robot: a contact sheet (PNG) of evenly spaced frames and a video (MP4 via
// ffmpeg, or GIF), both showing the reference motion in grey and the free-physics robot in
// orange at the same instants (beside it, render.physics_offset_m to the camera's right, or
// overlaid as a translucent ghost when that is 0).
#pragma once

#include <string>

#include "sim/render/image.h"
#include "sim/render/renderer.h"
#include "sim/report/report.h"
#include "sim/sim_robot.h"
#include "sim/validation.h"

namespace kinema::sim {

// Writes everything into `dir` (created if needed) and returns what was written. Plots, JSON
// and Markdown never need OpenGL. Pictures are made when settings.render.enabled, with
// `renderer` (created here when null; it must belong to this thread). If the pictures fail
// (RenderError, VideoError), the JSON and Markdown are still written, with a note saying why,
// and the error is then rethrown. A non-empty `no_pictures_reason` skips the pictures with that
// note (e.g. a renderer that could not be created earlier). Throws std::runtime_error naming a
// file it cannot write.
ReportFiles WriteReport(const ValidationResult& result, const Verdict& verdict,
                        const SimRobot& robot, const std::string& dir, Renderer* renderer,
                        const std::string& no_pictures_reason = "");

// The pieces, for tests and tools.
Image DrawKinematicsPlot(const ValidationResult& result, const SimSettings& settings);
Image DrawPhysicsPlot(const ValidationResult& result, const SimSettings& settings);
Image DrawDynamicsPlot(const ValidationResult& result, const SimSettings& settings);
// Up to columns x rows tiles at evenly spaced stored frames, each labelled with its time.
Image DrawContactSheet(Renderer& renderer, const SimRobot& robot, const ValidationResult& result);
// Renders every stored frame into `path` (.mp4 through ffmpeg, otherwise .gif); returns the
// number of frames written.
int WriteVideo(Renderer& renderer, const SimRobot& robot, const ValidationResult& result,
               const std::string& path);

}  // namespace kinema::sim
