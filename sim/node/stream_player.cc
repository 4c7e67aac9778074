#include "sim/node/stream_player.h"

#include <algorithm>

namespace kinema::sim {

StreamPlayer::StreamPlayer(const StreamSettings& settings, double fps)
    : settings_(settings), fps_(fps) {}

double StreamPlayer::DueTime(const Entry& e) const {
  if (!settings_.realtime) return e.arrival_s;
  const double offset =
      (static_cast<double>(e.frame.frame) - static_cast<double>(anchor_index_)) / fps_;
  return anchor_time_ + offset;
}

void StreamPlayer::Push(msgs::RobotFrame frame, double now_s, InputCounters* counters) {
  if (!anchored_) {
    anchored_ = true;
    anchor_time_ = now_s + settings_.delay_s;
    anchor_index_ = frame.frame;
  }
  if (queue_.size() >= static_cast<size_t>(settings_.buffer_frames)) {
    queue_.pop_front();
    ++counters->overflow;
  }
  const auto position =
      std::upper_bound(queue_.begin(), queue_.end(), frame.frame,
                       [](uint64_t index, const Entry& e) { return index < e.frame.frame; });
  queue_.insert(position, Entry{std::move(frame), now_s});
}

std::optional<msgs::RobotFrame> StreamPlayer::Pop(double now_s, InputCounters* counters) {
  if (queue_.empty()) return std::nullopt;
  const Entry& front = queue_.front();
  const double due = DueTime(front);
  if (due > now_s) return std::nullopt;
  if (settings_.realtime && front.arrival_s > due) {
    // Played at once, and the schedule restarts from it as from a first frame (with the
    // playout delay again): otherwise after one stall every later frame would be late too.
    ++counters->late;
    anchor_time_ = now_s + settings_.delay_s;
    anchor_index_ = front.frame.frame;
  }
  msgs::RobotFrame frame = std::move(queue_.front().frame);
  queue_.pop_front();
  return frame;
}

std::optional<msgs::RobotFrame> StreamPlayer::PopAny() {
  if (queue_.empty()) return std::nullopt;
  msgs::RobotFrame frame = std::move(queue_.front().frame);
  queue_.pop_front();
  return frame;
}

double StreamPlayer::TimeToNext(double now_s) const {
  if (queue_.empty()) return 1e9;
  return std::max(0.0, DueTime(queue_.front()) - now_s);
}

}  // namespace kinema::sim
