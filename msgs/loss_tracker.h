// Counting what a subscriber lost, also across publisher restarts.
//
// Every stream message and status carries the publisher's seq (one counter per topic) and its
// incarnation (random at the publisher's start, msgs/incarnation.h). Within one incarnation a
// loss is a gap in seq. When the incarnation changes the publisher restarted and its seq started
// again, so seq says nothing about what was lost in between; for stream messages the frame index
// does: a stream that was seen before the restart and goes on after it lost the frames between
// the last one seen and the first one after.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <string_view>

namespace kinema::msgs {

class LossTracker {
 public:
  enum class Verdict {
    kFirst,           // the first message of this source
    kInOrder,         // seq is the last one + 1
    kGap,             // seq jumped: the messages between were lost (counted)
    kDuplicateOrOld,  // seq at or below the last one, same publisher (counted)
    kRestart,         // a new publisher incarnation (counted in restarts())
  };
  // Where a stream message is in its stream.
  struct StreamPosition {
    std::string_view stream;
    uint64_t frame = 0;
    bool end_of_stream = false;
  };

  // `source` names one publisher's sequence (its topic, and its endpoint when a subscriber listens
  // to several). `incarnation` 0 means the publisher did not say: then a seq of 0 after higher
  // ones is taken as a restart. `position` is given for stream messages.
  Verdict Observe(const std::string& source, uint64_t incarnation, uint64_t seq,
                  const StreamPosition* position = nullptr);

  uint64_t lost() const { return lost_; }                  // messages missing: gaps, restarts
  uint64_t out_of_order() const { return out_of_order_; }  // duplicates and old messages
  uint64_t restarts() const { return restarts_; }          // publisher restarts seen

 private:
  struct Sequence {
    uint64_t incarnation = 0;
    uint64_t last_seq = 0;
  };
  struct StreamState {
    uint64_t incarnation = 0;  // of the publisher that sent its last frame
    uint64_t last_frame = 0;
  };
  static constexpr size_t kMaxStreams = 4096;  // open streams remembered per source

  Verdict ObserveSequence(const std::string& source, uint64_t incarnation, uint64_t seq);
  void ObserveStream(const std::string& source, uint64_t incarnation,
                     const StreamPosition& position);

  std::map<std::string, Sequence> sequences_;
  // source -> stream id -> state; looked up by the frame's stream id without a copy of it.
  std::map<std::string, std::map<std::string, StreamState, std::less<>>> streams_;
  uint64_t lost_ = 0;
  uint64_t out_of_order_ = 0;
  uint64_t restarts_ = 0;
};

}  // namespace kinema::msgs
