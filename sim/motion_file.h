// Batch inputs of `kinema_sim validate`: recordings of robot frames and CSV files.
//
// CSV layout (one header row, then one row per frame; '#' starts a comment line):
//   time,root_x,root_y,root_z,root_qw,root_qx,root_qy,root_qz,<joint name>,<joint name>,...
// time in seconds (strictly increasing), the floating base position (m, world, Z up) and
// orientation (unit quaternion w x y z), then every robot joint (rad, or m for slide joints)
// under its MJCF name, in any order. Every robot joint must have a column; a column that is
// not a robot joint is an error naming the valid ones. A row with the wrong field count or an
// unparsable number is counted as undecodable; NaN/Inf values and bad quaternions are counted
// as rejected frames (frames are never silently repaired).
//
// (NPZ is not read: the project's .npy reader lives in `model`, which sim must not depend on;
// export NPZ motions to this CSV layout instead.)
#pragma once

#include <array>
#include <stdexcept>
#include <string>
#include <vector>

#include "sim/sim_robot.h"
#include "sim/validation.h"

namespace kinema::sim {

// The file cannot be used at all (missing, not a recording, a CSV header for another robot).
class MotionFileError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

enum class MotionFormat { kRecording, kCsv };
// By content: a recording starts with "KINEMABAG\n"; anything else is read as CSV.
// Throws MotionFileError if the file cannot be opened.
MotionFormat DetectMotionFormat(const std::string& path);

struct FeedSummary {
  std::string stream;                      // the stream validated
  uint64_t records = 0;                    // recording records read (all topics)
  std::vector<std::string> other_streams;  // recording: streams seen but not validated
  uint64_t descriptions = 0;               // recording: robot_description records
  std::vector<std::string> warnings;       // e.g. damage skipped, a mismatching description
};

// The stream ids of a recording's robot frames, in order of first appearance (undecodable
// frames are skipped). Throws MotionFileError.
std::vector<std::string> RecordingStreams(const std::string& path);

// Feeds the robot/frame records of `stream` into `validation`; undecodable frame records are
// counted in its input().decode_errors. Throws MotionFileError for an unreadable recording.
FeedSummary FeedRecording(const std::string& path, const std::string& stream, const SimRobot& robot,
                          Validation* validation);

// Feeds a CSV file (layout above). Throws MotionFileError for an unreadable file or a header
// that does not fit the robot.
FeedSummary FeedCsv(const std::string& path, const SimRobot& robot, Validation* validation);

// One frame for WriteMotionCsv.
struct MotionFrame {
  double time_s = 0.0;
  std::array<double, 3> root_position{};
  std::array<double, 4> root_quaternion{1, 0, 0, 0};
  std::vector<double> joints;  // [joint_names.size()]
};
// Writes the CSV layout above (full double precision). Throws MotionFileError.
void WriteMotionCsv(const std::string& path, const std::vector<std::string>& joint_names,
                    const std::vector<MotionFrame>& frames);

}  // namespace kinema::sim
