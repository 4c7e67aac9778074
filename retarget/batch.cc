#include "retarget/batch.h"

#include <chrono>
#include <cstdio>
#include <fstream>
#include <memory>
#include <stdexcept>

#include "retarget/ik/stream_retargeter.h"

namespace kinema::retarget {

BatchResult RetargetMotion(const RetargetModel& model, const std::vector<msgs::SmplFrame>& frames,
                           double fps, bool with_metrics) {
  BatchResult result;
  StreamRetargeter retargeter(model);
  std::unique_ptr<MetricsRecorder> recorder;
  if (with_metrics) recorder = std::make_unique<MetricsRecorder>(model, fps);
  result.frames.reserve(frames.size());
  const StreamRetargeter::Sink keep = [&](const RetargetedFrame& ready) {
    if (recorder) recorder->Add(ready.result, retargeter.data(), ready.frame);
    result.frames.push_back(ready.frame);
    result.frames.back().seq = result.frames.size() - 1;
  };
  for (size_t i = 0; i < frames.size(); ++i) {
    const auto start = std::chrono::steady_clock::now();
    const RetargetResult r = retargeter.Push(frames[i], keep);
    result.solve_seconds +=
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (r.status == RetargetStatus::kInvalidInput) {
      ++result.rejected;
      if (recorder) recorder->Add(r, retargeter.data(), msgs::RobotFrame{});
    }
  }
  retargeter.Flush(keep);
  if (recorder) result.metrics = recorder->Result();
  return result;
}

void WriteRobotCsv(const std::string& path, const RobotModel& robot,
                   const std::vector<msgs::RobotFrame>& frames, double fps) {
  WriteRobotCsv(path, robot.Describe(), frames, fps);
}

void WriteRobotCsv(const std::string& path, const msgs::RobotDescription& description,
                   const std::vector<msgs::RobotFrame>& frames, double fps) {
  std::ofstream file(path);
  if (!file) throw std::runtime_error(path + ": cannot open for writing");
  file << "# robot=" << description.robot << " model_hash=" << description.model_hash
       << " fps=" << fps << "\n";
  file << "time,root_x,root_y,root_z,root_qw,root_qx,root_qy,root_qz";
  for (const std::string& name : description.joint_names) file << "," << name;
  file << "\n";
  char number[32];
  const auto put = [&](double v) {
    std::snprintf(number, sizeof(number), ",%.9g", v);
    file << number;
  };
  for (const msgs::RobotFrame& f : frames) {
    std::snprintf(number, sizeof(number), "%.9g", static_cast<double>(f.frame) / fps);
    file << number;
    for (float v : f.root_position) put(v);
    for (float v : f.root_orientation) put(v);
    for (float v : f.joint_positions) put(v);
    file << "\n";
  }
  if (!file) throw std::runtime_error(path + ": write failed");
}

}  // namespace kinema::retarget
