#include "model/motion/bvh.h"

#include <array>
#include <charconv>
#include <cmath>
#include <fstream>
#include <sstream>

#include "model/motion/rotation.h"

namespace kinema::model {
namespace {

constexpr int kMaxJoints = 1024;
constexpr int kMaxDepth = 256;
constexpr double kRadToDeg = 180.0 / M_PI;

constexpr std::array<std::string_view, kBvhJointCount> kNames = {
    "Pelvis",     "Left_hip",    "Right_hip",    "Spine1",      "Left_knee",     "Right_knee",
    "Spine2",     "Left_ankle",  "Right_ankle",  "Spine3",      "Left_foot",     "Right_foot",
    "Neck",       "Left_collar", "Right_collar", "Head",        "Left_shoulder", "Right_shoulder",
    "Left_elbow", "Right_elbow", "Left_wrist",   "Right_wrist", "Left_palm",     "Right_palm"};

constexpr std::array<std::string_view, 6> kChannelNames = {"Xposition", "Yposition", "Zposition",
                                                           "Xrotation", "Yrotation", "Zrotation"};

struct Token {
  std::string_view text;
  int line = 0;
};

// Whitespace-separated tokens with their line numbers; `{` and `}` are ordinary tokens because
// BVH writers always separate them.
class Tokens {
 public:
  Tokens(std::string_view text, const std::string& source) : source_(source) {
    int line = 1;
    size_t i = 0;
    while (i < text.size()) {
      const char c = text[i];
      if (c == '\n') ++line;
      if (c == ' ' || c == '\t' || c == '\r' || c == '\n') {
        ++i;
        continue;
      }
      size_t end = i;
      while (end < text.size() && text[end] != ' ' && text[end] != '\t' && text[end] != '\r' &&
             text[end] != '\n') {
        ++end;
      }
      tokens_.push_back({text.substr(i, end - i), line});
      i = end;
    }
  }

  [[noreturn]] void Fail(const std::string& what) const {
    const int line = pos_ < tokens_.size() ? tokens_[pos_].line
                     : tokens_.empty()     ? 1
                                           : tokens_.back().line;
    throw BvhError(source_ + ":" + std::to_string(line) + ": " + what);
  }
  bool AtEnd() const { return pos_ >= tokens_.size(); }
  size_t Remaining() const { return tokens_.size() - pos_; }
  std::string_view Peek() const { return AtEnd() ? std::string_view() : tokens_[pos_].text; }
  std::string_view Next(const char* what) {
    if (AtEnd()) Fail(std::string("unexpected end of file, expected ") + what);
    return tokens_[pos_++].text;
  }
  void Expect(std::string_view word) {
    const std::string_view got = Next(std::string(word).c_str());
    if (got != word) {
      --pos_;
      Fail("expected '" + std::string(word) + "', got '" + std::string(got) + "'");
    }
  }
  double Number(const char* what) {
    const std::string_view text = Next(what);
    double value = 0.0;
    const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), value);
    if (error != std::errc() || end != text.data() + text.size() || !std::isfinite(value)) {
      --pos_;
      Fail(std::string("expected a finite number for ") + what + ", got '" + std::string(text) +
           "'");
    }
    return value;
  }
  int Integer(const char* what, int max) {
    const std::string_view text = Next(what);
    int value = 0;
    const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), value);
    if (error != std::errc() || end != text.data() + text.size() || value < 0 || value > max) {
      --pos_;
      Fail(std::string("expected an integer in [0, ") + std::to_string(max) + "] for " + what +
           ", got '" + std::string(text) + "'");
    }
    return value;
  }

 private:
  const std::string& source_;
  std::vector<Token> tokens_;
  size_t pos_ = 0;
};

Eigen::Vector3d ParseOffset(Tokens& tokens) {
  tokens.Expect("OFFSET");
  Eigen::Vector3d offset;
  for (int k = 0; k < 3; ++k) offset[k] = tokens.Number("OFFSET");
  return offset;
}

void ParseJoint(Tokens& tokens, int parent, int depth, BvhMotion* motion) {
  if (depth > kMaxDepth) tokens.Fail("joints nested deeper than " + std::to_string(kMaxDepth));
  if (static_cast<int>(motion->joints.size()) >= kMaxJoints) {
    tokens.Fail("more than " + std::to_string(kMaxJoints) + " joints");
  }
  const int index = static_cast<int>(motion->joints.size());
  motion->joints.emplace_back();
  motion->joints[index].name = std::string(tokens.Next("a joint name"));
  motion->joints[index].parent = parent;
  tokens.Expect("{");
  motion->joints[index].offset = ParseOffset(tokens);
  motion->joints[index].first_channel = motion->channel_count;
  if (tokens.Peek() == "CHANNELS") {
    tokens.Next("CHANNELS");
    const int count = tokens.Integer("the channel count", 6);
    for (int c = 0; c < count; ++c) {
      const std::string_view name = tokens.Next("a channel name");
      int found = -1;
      for (int k = 0; k < 6; ++k) {
        if (name == kChannelNames[k]) found = k;
      }
      if (found < 0) {
        tokens.Fail("unknown channel '" + std::string(name) +
                    "' (expected Xposition, Yposition, Zposition, Xrotation, Yrotation or "
                    "Zrotation)");
      }
      motion->joints[index].channels.push_back(static_cast<BvhChannel>(found));
    }
    motion->channel_count += count;
  }
  while (true) {
    const std::string_view word = tokens.Next("JOINT, End Site or '}'");
    if (word == "}") return;
    if (word == "JOINT") {
      ParseJoint(tokens, index, depth + 1, motion);
    } else if (word == "End") {
      tokens.Expect("Site");
      tokens.Expect("{");
      motion->joints[index].end_site = ParseOffset(tokens);
      tokens.Expect("}");
    } else {
      tokens.Fail("expected JOINT, End Site or '}', got '" + std::string(word) + "'");
    }
  }
}

// Children of each exporter joint in ascending index order, visited depth first.
void AppendDepthFirst(int joint, std::vector<int>* order) {
  order->push_back(joint);
  for (int child = 1; child < kBvhJointCount; ++child) {
    if (BvhJointParent(child) == joint) AppendDepthFirst(child, order);
  }
}

bool IsLeaf(int joint) {
  for (int child = 1; child < kBvhJointCount; ++child) {
    if (BvhJointParent(child) == joint) return false;
  }
  return true;
}

void AppendFixed(double value, std::string* out) {
  char buffer[64];
  const auto [end, error] =
      std::to_chars(buffer, buffer + sizeof(buffer), value, std::chars_format::fixed, 6);
  if (error != std::errc()) throw BvhError("FormatBvh: cannot format " + std::to_string(value));
  // Values that round to zero print as "0.000000", never "-0.000000".
  const bool negative_zero =
      buffer[0] == '-' && std::string_view(buffer + 1, end - buffer - 1) == "0.000000";
  out->append(negative_zero ? buffer + 1 : buffer, end);
}

void AppendVector(const Eigen::Vector3d& v, std::string* out) {
  for (int k = 0; k < 3; ++k) {
    out->push_back(' ');
    AppendFixed(v[k], out);
  }
}

}  // namespace

std::string_view BvhJointName(int joint) { return kNames.at(static_cast<size_t>(joint)); }

int BvhJointParent(int joint) {
  if (joint == kJointCount) return msgs::kLeftWrist;
  if (joint == kJointCount + 1) return msgs::kRightWrist;
  return msgs::kSmplParents.at(static_cast<size_t>(joint));
}

std::optional<int> BvhMotion::FindJoint(std::string_view name) const {
  for (size_t j = 0; j < joints.size(); ++j) {
    if (joints[j].name == name) return static_cast<int>(j);
  }
  return std::nullopt;
}

Eigen::Matrix3d BvhMotion::LocalRotation(int frame, int joint) const {
  const BvhJoint& j = joints.at(static_cast<size_t>(joint));
  Eigen::Matrix3d r = Eigen::Matrix3d::Identity();
  for (size_t c = 0; c < j.channels.size(); ++c) {
    const int kind = static_cast<int>(j.channels[c]);
    if (kind < 3) continue;
    const double angle = frames(frame, j.first_channel + static_cast<int>(c)) / kRadToDeg;
    r = r * Eigen::AngleAxisd(angle, Eigen::Vector3d::Unit(kind - 3)).toRotationMatrix();
  }
  return r;
}

Eigen::Vector3d BvhMotion::Translation(int frame, int joint) const {
  const BvhJoint& j = joints.at(static_cast<size_t>(joint));
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
  for (size_t c = 0; c < j.channels.size(); ++c) {
    const int kind = static_cast<int>(j.channels[c]);
    if (kind < 3) t[kind] = frames(frame, j.first_channel + static_cast<int>(c));
  }
  return t;
}

BvhMotion ParseBvh(std::string_view text, const std::string& source) {
  Tokens tokens(text, source);
  BvhMotion motion;
  tokens.Expect("HIERARCHY");
  tokens.Expect("ROOT");
  ParseJoint(tokens, -1, 0, &motion);
  tokens.Expect("MOTION");
  tokens.Expect("Frames:");
  const int frames = tokens.Integer("Frames", 100000000);
  tokens.Expect("Frame");
  tokens.Expect("Time:");
  motion.frame_time = tokens.Number("Frame Time");
  if (!(motion.frame_time > 0.0)) tokens.Fail("Frame Time must be > 0");
  // Checked before allocating, so a huge Frames count in a small file cannot exhaust memory.
  const uint64_t values = static_cast<uint64_t>(frames) * motion.channel_count;
  if (values != tokens.Remaining()) {
    tokens.Fail("expected " + std::to_string(frames) + " frames x " +
                std::to_string(motion.channel_count) + " channels = " + std::to_string(values) +
                " values, found " + std::to_string(tokens.Remaining()));
  }
  motion.frames.resize(frames, motion.channel_count);
  for (int f = 0; f < frames; ++f) {
    for (int c = 0; c < motion.channel_count; ++c) motion.frames(f, c) = tokens.Number("a frame");
  }
  return motion;
}

BvhMotion ReadBvh(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw BvhError(path + ": cannot open for reading");
  std::ostringstream contents;
  contents << in.rdbuf();
  return ParseBvh(contents.str(), path);
}

std::string FormatBvh(const std::vector<SmplPose>& poses, double fps,
                      const BvhExportOptions& options) {
  if (poses.empty()) throw BvhError("FormatBvh: expected at least 1 frame, got 0");
  if (!(std::isfinite(fps) && fps > 0.0)) {
    throw BvhError("FormatBvh: fps must be finite and > 0, got " + std::to_string(fps));
  }
  std::vector<int> order;
  AppendDepthFirst(0, &order);
  const auto offset = [&options](int joint) -> Eigen::Vector3d {
    if (joint == kJointCount) return Eigen::Vector3d(msgs::kSmplLeftHandEnd.data());
    if (joint == kJointCount + 1) return Eigen::Vector3d(msgs::kSmplRightHandEnd.data());
    return options.skeleton.offsets[joint];
  };

  std::string out = "HIERARCHY\n";
  std::vector<int> depth(kBvhJointCount, 0);
  std::vector<int> open;  // joints whose '}' is still to be written
  for (int joint : order) {
    const int parent = BvhJointParent(joint);
    while (!open.empty() && open.back() != parent) {
      out.append(depth[open.back()], '\t').append("}\n");
      open.pop_back();
    }
    depth[joint] = parent < 0 ? 0 : depth[parent] + 1;
    const std::string tabs(depth[joint], '\t');
    out += tabs + (parent < 0 ? "ROOT " : "JOINT ") + std::string(BvhJointName(joint)) + "\n";
    out += tabs + "{\n" + tabs + "\tOFFSET";
    AppendVector(offset(joint), &out);
    out += "\n" + tabs +
           (parent < 0 ? "\tCHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation "
                         "Xrotation\n"
                       : "\tCHANNELS 3 Zrotation Yrotation Xrotation\n");
    if (IsLeaf(joint)) {
      out += tabs + "\tEnd Site\n" + tabs + "\t{\n" + tabs + "\t\tOFFSET";
      AppendVector(Eigen::Vector3d::Zero(), &out);
      out += "\n" + tabs + "\t}\n";
    }
    open.push_back(joint);
  }
  while (!open.empty()) {
    out.append(depth[open.back()], '\t').append("}\n");
    open.pop_back();
  }

  out += "MOTION\nFrames: " + std::to_string(poses.size()) + "\nFrame Time: ";
  AppendFixed(1.0 / fps, &out);
  out += "\n";
  for (size_t f = 0; f < poses.size(); ++f) {
    const SmplPose& pose = poses[f];
    std::string line;
    for (int joint : order) {
      if (joint == 0) {
        Eigen::Vector3d root = pose.root_position;
        if (options.reference_root_position) root += options.skeleton.offsets[0];
        AppendVector(root, &line);
      }
      const Eigen::Matrix3d r =
          joint < kJointCount ? pose.local_rotations[joint] : Eigen::Matrix3d::Identity();
      if (!r.allFinite() || !pose.root_position.allFinite()) {
        throw BvhError("FormatBvh: frame " + std::to_string(f) + ", joint " +
                       std::string(BvhJointName(joint)) + ": non-finite value");
      }
      AppendVector(EulerZyxFromMatrix(r) * kRadToDeg, &line);
    }
    out.append(line, 1, std::string::npos).push_back('\n');
  }
  return out;
}

void WriteBvh(const std::string& path, const std::vector<SmplPose>& poses, double fps,
              const BvhExportOptions& options) {
  const std::string text = FormatBvh(poses, fps, options);
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(text.data(), static_cast<std::streamsize>(text.size()));
  if (!out) throw BvhError(path + ": cannot write");
}

}  // namespace kinema::model
