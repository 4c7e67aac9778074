// Real-time playout of one stream's frames: each frame waits in a bounded buffer until its
// nominal time, first frame arrival + stream.delay_s + (index - first index) / fps, and is
// then handed out, in frame order. A frame that arrives after its time is counted late and
// handed out at once, and the schedule re-anchors on it as on a first frame (the next frame is
// due stream.delay_s + 1 / fps later), so a stall counts once, not for every later frame; when the
// buffer is full the oldest frame is dropped (counted as overflow; the validation then sees the gap
// as missing frames). With stream.realtime false frames are handed out as soon as they arrive.
//
// Time is passed in explicitly (seconds on a steady clock), so tests drive it.
#pragma once

#include <deque>
#include <optional>

#include "msgs/robot_description.h"
#include "sim/frame_input.h"
#include "sim/sim_settings.h"

namespace kinema::sim {

class StreamPlayer {
 public:
  StreamPlayer(const StreamSettings& settings, double fps);

  // Queues a frame that arrived at now_s; counts overflow in `counters`.
  void Push(msgs::RobotFrame frame, double now_s, InputCounters* counters);
  // The next frame if it is due at now_s (counting it late if it arrived after its time).
  std::optional<msgs::RobotFrame> Pop(double now_s, InputCounters* counters);
  // Hands out the next frame whatever the time (for the end of a stream); nullopt if empty.
  std::optional<msgs::RobotFrame> PopAny();
  // Seconds until the next frame is due (0 if it is due, a large number if empty).
  double TimeToNext(double now_s) const;

  size_t size() const { return queue_.size(); }
  bool empty() const { return queue_.empty(); }

 private:
  struct Entry {
    msgs::RobotFrame frame;
    double arrival_s;
  };
  double DueTime(const Entry& e) const;

  StreamSettings settings_;
  double fps_;
  bool anchored_ = false;
  double anchor_time_ = 0.0;   // when the first frame is due
  uint64_t anchor_index_ = 0;  // its frame index
  std::deque<Entry> queue_;    // sorted by frame index
};

}  // namespace kinema::sim
