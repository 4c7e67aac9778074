#include "msgs/recorded_streams.h"

#include <algorithm>
#include <map>
#include <optional>
#include <set>

#include "msgs/decode_error.h"
#include "msgs/topics.h"

namespace kinema::msgs {
namespace {

std::string Quoted(const std::vector<std::string>& names) {
  std::string out;
  for (const std::string& n : names) out += (out.empty() ? "\"" : ", \"") + n + "\"";
  return out;
}

// The frames of every stream on `topic`, in recording order; other topics go to `other`, what
// the reader skipped to `damage`.
template <typename Frame, typename Decode, typename Other>
std::map<std::string, std::vector<Frame>> ReadTopic(const std::string& path, std::string_view topic,
                                                    Decode decode, Other other,
                                                    std::vector<std::string>* order,
                                                    uint64_t* undecodable,
                                                    RecordingDamage* damage) {
  std::map<std::string, std::vector<Frame>> streams;
  RecordingReader reader(path);
  while (std::optional<Record> record = reader.Next()) {
    if (record->topic != topic) {
      other(*record);
      continue;
    }
    Frame frame;
    try {
      frame = decode(record->body);
    } catch (const DecodeError&) {
      ++*undecodable;
      continue;
    }
    auto [it, inserted] = streams.try_emplace(frame.stream);
    if (inserted) order->push_back(frame.stream);
    it->second.push_back(std::move(frame));
  }
  *damage = reader.damage();
  return streams;
}

// The chosen stream's frames, in frame order without repeated indices.
template <typename Frame>
std::vector<Frame> Choose(const std::string& path, std::string_view topic,
                          std::map<std::string, std::vector<Frame>>& streams,
                          const std::vector<std::string>& order, const std::string& requested,
                          const RecordingDamage& damage, std::string* chosen,
                          uint64_t* duplicates) {
  if (streams.empty()) {
    throw RecordedStreamError(path + ": no " + std::string(topic) + " messages in the recording " +
                              (damage.any()
                                   ? "(it is damaged: " + DescribeDamage(damage) + ")"
                                   : std::string("(was the publisher's endpoint recorded?)")));
  }
  if (requested.empty() && streams.size() > 1) {
    throw RecordedStreamError(path + ": " + std::to_string(streams.size()) + " streams on " +
                              std::string(topic) + " (" + Quoted(order) +
                              "); choose one with --stream");
  }
  *chosen = requested.empty() ? order.front() : requested;
  const auto it = streams.find(*chosen);
  if (it == streams.end()) {
    throw RecordedStreamError(path + ": no stream \"" + *chosen + "\" on " + std::string(topic) +
                              "; the recording holds " + Quoted(order));
  }
  std::vector<Frame> frames = std::move(it->second);
  std::stable_sort(frames.begin(), frames.end(),
                   [](const Frame& a, const Frame& b) { return a.frame < b.frame; });
  const auto last = std::unique(frames.begin(), frames.end(),
                                [](const Frame& a, const Frame& b) { return a.frame == b.frame; });
  *duplicates = static_cast<uint64_t>(frames.end() - last);
  frames.erase(last, frames.end());
  return frames;
}

}  // namespace

RecordedSmplStream ReadSmplStream(const std::string& path, const std::string& stream) {
  RecordedSmplStream result;
  auto streams = ReadTopic<SmplFrame>(
      path, kSmplFrameTopic, DecodeSmplFrame, [](const Record&) {}, &result.streams,
      &result.undecodable, &result.damage);
  result.frames = Choose(path, kSmplFrameTopic, streams, result.streams, stream, result.damage,
                         &result.stream, &result.duplicates);
  if (result.frames.front().fps > 0.0f) result.fps = result.frames.front().fps;
  return result;
}

RecordedRobotStream ReadRobotStream(const std::string& path, const std::string& stream) {
  RecordedRobotStream result;
  std::vector<RobotDescription> descriptions;
  std::map<std::string, float> smpl_fps;  // stream id -> fps of its first SmplFrame
  auto streams = ReadTopic<RobotFrame>(
      path, kRobotFrameTopic, DecodeRobotFrame,
      [&](const Record& record) {
        try {
          if (record.topic == kRobotDescriptionTopic) {
            descriptions.push_back(DecodeRobotDescription(record.body));
          } else if (record.topic == kSmplFrameTopic) {
            const SmplFrame frame = DecodeSmplFrame(record.body);
            smpl_fps.try_emplace(frame.stream, frame.fps);
          }
        } catch (const DecodeError&) {
          if (record.topic == kRobotDescriptionTopic) ++result.undecodable;
        }
      },
      &result.streams, &result.undecodable, &result.damage);
  result.frames = Choose(path, kRobotFrameTopic, streams, result.streams, stream, result.damage,
                         &result.stream, &result.duplicates);

  const std::string& hash = result.frames.front().model_hash;
  const auto match = std::find_if(descriptions.rbegin(), descriptions.rend(),
                                  [&](const RobotDescription& d) { return d.model_hash == hash; });
  if (match == descriptions.rend()) {
    std::set<std::string> seen;
    for (const RobotDescription& d : descriptions)
      seen.insert(d.robot + " (model " + d.model_hash + ")");
    std::string others;
    for (const std::string& s : seen) others += (others.empty() ? "" : ", ") + s;
    throw RecordedStreamError(
        path + ": no " + std::string(kRobotDescriptionTopic) + " for the frames of stream \"" +
        result.stream + "\" (model " + hash + ")" +
        (descriptions.empty() ? std::string("; the recording has none (record the retarget node's "
                                            "endpoint: it re-publishes the description)")
                              : "; the recording's are for " + others));
  }
  result.description = *match;
  const size_t joints = result.description.joint_names.size();
  for (const RobotFrame& f : result.frames) {
    if (f.joint_positions.size() != joints || f.model_hash != hash) {
      throw RecordedStreamError(
          path + ": frame " + std::to_string(f.frame) + " of stream \"" + result.stream +
          "\" has " + std::to_string(f.joint_positions.size()) + " joint values for model " +
          f.model_hash + "; robot " + result.description.robot + " (model " + hash + ") has " +
          std::to_string(joints) + " joints");
    }
  }
  const auto fps = smpl_fps.find(result.stream);
  if (fps != smpl_fps.end() && fps->second > 0.0f) result.fps = fps->second;
  return result;
}

}  // namespace kinema::msgs
