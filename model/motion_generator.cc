#include "model/motion_generator.h"

#include <stdexcept>
#include <string>
#include <unordered_set>

namespace kinema::model {

void CheckBatch(const std::vector<MotionStream*>& streams,
                const std::vector<MotionChunk*>& chunks) {
  if (streams.size() != chunks.size()) {
    throw std::invalid_argument("NextBatch: " + std::to_string(streams.size()) + " streams but " +
                                std::to_string(chunks.size()) + " chunks");
  }
  std::unordered_set<const MotionStream*> seen;
  for (size_t i = 0; i < streams.size(); ++i) {
    if (!streams[i] || !chunks[i]) {
      throw std::invalid_argument("NextBatch: entry " + std::to_string(i) + " has a null " +
                                  (streams[i] ? "chunk" : "stream"));
    }
    if (!seen.insert(streams[i]).second) {
      throw std::invalid_argument("NextBatch: stream " + std::to_string(i) +
                                  " appears twice in the batch");
    }
  }
}

void MotionGenerator::NextBatch(const std::vector<MotionStream*>& streams,
                                const std::vector<MotionChunk*>& chunks,
                                std::vector<StreamStatus>* statuses) const {
  CheckBatch(streams, chunks);
  statuses->assign(streams.size(), StreamStatus::kFailed);
  for (size_t i = 0; i < streams.size(); ++i) (*statuses)[i] = streams[i]->Next(chunks[i]);
}

}  // namespace kinema::model
