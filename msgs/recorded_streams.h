// The frames of one stream in a recording (msgs/recording.h), decoded: what the exporters read
// (`kinema_convert bvh|csv REC.kbag ...`).
//
// A recording may hold several streams (each MotionCommand "start" names one). The stream is
// chosen by id; with no id given, the recording must hold exactly one, and the error otherwise
// lists the ones it holds. Frames come back in frame order (sorted by their frame index; a
// frame index recorded twice, e.g. after a new "start" of the same id, keeps its first frame and
// is counted in `duplicates`). Undecodable records of the topic are skipped and counted, and so
// is damage to the file (msgs/recording.h): the frames are those of the intact records, and
// `damage` says what was skipped (callers warn about it).
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "msgs/recording.h"
#include "msgs/robot_description.h"
#include "msgs/smpl_frame.h"

namespace kinema::msgs {

// The recording has no usable frames for the request (no such topic, no such stream, several
// streams and none chosen, no matching robot description). The message names the file, the
// topic and, where it applies, the streams it holds.
class RecordedStreamError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct RecordedSmplStream {
  std::string stream;                // the chosen stream id
  std::vector<SmplFrame> frames;     // motion/smpl of that stream, in frame order, >= 1
  double fps = 30.0;                 // Hz, of the first frame
  uint64_t undecodable = 0;          // motion/smpl records that did not decode (all streams)
  uint64_t duplicates = 0;           // frames left out: their frame index was already there
  std::vector<std::string> streams;  // every stream id of the topic, in order of appearance
  RecordingDamage damage;            // what the reader skipped (the whole file)
};

// The motion/smpl frames of `stream` (empty: the only stream). Throws RecordingError (not a
// recording) or RecordedStreamError.
RecordedSmplStream ReadSmplStream(const std::string& path, const std::string& stream);

struct RecordedRobotStream {
  std::string stream;              // the chosen stream id
  std::vector<RobotFrame> frames;  // robot/frame of that stream, in frame order, >= 1
  // The latest robot/description whose model_hash equals the frames' (joint names in the order
  // of the frames' joint values).
  RobotDescription description;
  // Hz: the fps of the stream's motion/smpl frames when the recording has them (the frames were
  // computed one per SmplFrame), otherwise 30 (the pipeline's rate).
  double fps = 30.0;
  uint64_t undecodable = 0;  // robot/frame and robot/description records that did not decode
  uint64_t duplicates = 0;   // frames left out: their frame index was already there
  std::vector<std::string> streams;  // every stream id of the topic, in order of appearance
  RecordingDamage damage;            // what the reader skipped (the whole file)
};

// The robot/frame frames of `stream` (empty: the only stream) and the robot description they
// were computed for. Throws RecordingError or RecordedStreamError (also when there is no
// robot/description for the frames' model hash, or a frame's joint count differs from it).
RecordedRobotStream ReadRobotStream(const std::string& path, const std::string& stream);

}  // namespace kinema::msgs
