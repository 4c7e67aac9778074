#include "msgs/loss_tracker.h"

namespace kinema::msgs {

LossTracker::Verdict LossTracker::Observe(const std::string& source, uint64_t incarnation,
                                          uint64_t seq, const StreamPosition* position) {
  const Verdict verdict = ObserveSequence(source, incarnation, seq);
  if (position != nullptr && verdict != Verdict::kDuplicateOrOld) {
    ObserveStream(source, incarnation, *position);
  }
  return verdict;
}

LossTracker::Verdict LossTracker::ObserveSequence(const std::string& source, uint64_t incarnation,
                                                  uint64_t seq) {
  auto [it, inserted] = sequences_.try_emplace(source, Sequence{incarnation, seq});
  if (inserted) return Verdict::kFirst;
  Sequence& s = it->second;
  const bool restarted =
      incarnation != s.incarnation || (incarnation == 0 && seq == 0 && s.last_seq > 0);
  if (restarted) {
    s = {incarnation, seq};
    ++restarts_;
    return Verdict::kRestart;
  }
  if (seq == s.last_seq + 1) {
    s.last_seq = seq;
    return Verdict::kInOrder;
  }
  if (seq > s.last_seq + 1) {
    lost_ += seq - s.last_seq - 1;
    s.last_seq = seq;
    return Verdict::kGap;
  }
  ++out_of_order_;
  return Verdict::kDuplicateOrOld;
}

void LossTracker::ObserveStream(const std::string& source, uint64_t incarnation,
                                const StreamPosition& position) {
  auto& streams = streams_[source];
  auto it = streams.find(position.stream);
  if (it != streams.end() && it->second.incarnation != incarnation && position.frame > 0 &&
      position.frame > it->second.last_frame + 1) {
    // The same stream goes on from a restarted publisher: what came between is lost. (Within
    // one incarnation the seq gaps have counted it already.)
    lost_ += position.frame - it->second.last_frame - 1;
  }
  if (position.end_of_stream) {
    if (it != streams.end()) streams.erase(it);
    return;
  }
  if (it == streams.end()) {
    if (streams.size() >= kMaxStreams) streams.erase(streams.begin());
    it = streams.emplace(std::string(position.stream), StreamState{}).first;
  }
  it->second = {incarnation, position.frame};
}

}  // namespace kinema::msgs
