#include "sim/motion_file.h"

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>

#include "msgs/decode_error.h"
#include "msgs/recording.h"
#include "msgs/strings.h"
#include "msgs/topics.h"

namespace kinema::sim {
namespace {

constexpr const char* kFixedColumns[] = {"time",    "root_x",  "root_y",  "root_z",
                                         "root_qw", "root_qx", "root_qy", "root_qz"};
constexpr size_t kFixed = 8;

std::vector<std::string> Split(const std::string& line) {
  std::vector<std::string> fields;
  std::string field;
  std::istringstream in(line);
  while (std::getline(in, field, ',')) fields.push_back(msgs::Trim(field));
  if (!line.empty() && line.back() == ',') fields.push_back("");
  return fields;
}

bool ParseNumber(const std::string& text, double* value) {
  if (text.empty()) return false;
  char* end = nullptr;
  errno = 0;
  *value = std::strtod(text.c_str(), &end);
  return end == text.c_str() + text.size() && errno != ERANGE;
}

}  // namespace

MotionFormat DetectMotionFormat(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw MotionFileError(path + ": cannot open the motion file");
  char head[10] = {};
  in.read(head, sizeof(head));
  return std::string(head, static_cast<size_t>(in.gcount())) == "KINEMABAG\n"
             ? MotionFormat::kRecording
             : MotionFormat::kCsv;
}

std::vector<std::string> RecordingStreams(const std::string& path) {
  std::vector<std::string> streams;
  try {
    msgs::RecordingReader reader(path);
    while (std::optional<msgs::Record> record = reader.Next()) {
      if (record->topic != msgs::kRobotFrameTopic) continue;
      try {
        const msgs::RobotFrame frame = msgs::DecodeRobotFrame(record->body);
        if (std::find(streams.begin(), streams.end(), frame.stream) == streams.end()) {
          streams.push_back(frame.stream);
        }
      } catch (const msgs::DecodeError&) {
      }
    }
  } catch (const msgs::RecordingError& e) {
    throw MotionFileError(e.what());
  }
  return streams;
}

FeedSummary FeedRecording(const std::string& path, const std::string& stream, const SimRobot& robot,
                          Validation* validation) {
  FeedSummary summary;
  summary.stream = stream;
  try {
    msgs::RecordingReader reader(path);
    while (std::optional<msgs::Record> record = reader.Next()) {
      ++summary.records;
      if (record->topic == msgs::kRobotDescriptionTopic) {
        ++summary.descriptions;
        try {
          const msgs::RobotDescription d = msgs::DecodeRobotDescription(record->body);
          if (!robot.AcceptsHash(d.model_hash)) {
            const std::string w = "the recording's robot description is for " + d.robot +
                                  " (model " + d.model_hash + "), not " + robot.robot().name() +
                                  " (model " + robot.robot().hash() + ")";
            if (std::find(summary.warnings.begin(), summary.warnings.end(), w) ==
                summary.warnings.end()) {
              summary.warnings.push_back(w);
            }
          }
        } catch (const msgs::DecodeError& e) {
          summary.warnings.push_back(std::string("undecodable robot description: ") + e.what());
        }
        continue;
      }
      if (record->topic != msgs::kRobotFrameTopic) continue;
      msgs::RobotFrame frame;
      try {
        frame = msgs::DecodeRobotFrame(record->body);
      } catch (const msgs::DecodeError&) {
        ++validation->input().decode_errors;
        continue;
      }
      if (frame.stream != stream) {
        if (std::find(summary.other_streams.begin(), summary.other_streams.end(), frame.stream) ==
            summary.other_streams.end()) {
          summary.other_streams.push_back(frame.stream);
        }
        continue;
      }
      validation->Add(frame);
    }
    if (reader.damage().any()) {
      summary.warnings.push_back(path + " is damaged: " + msgs::DescribeDamage(reader.damage()) +
                                 "; its intact records were validated");
    }
  } catch (const msgs::RecordingError& e) {
    throw MotionFileError(e.what());
  }
  return summary;
}

FeedSummary FeedCsv(const std::string& path, const SimRobot& robot, Validation* validation) {
  std::ifstream in(path);
  if (!in) throw MotionFileError(path + ": cannot open the CSV file");
  FeedSummary summary;
  summary.stream = validation->stream();
  const std::vector<SimJoint>& joints = robot.joints();
  std::vector<int> column_of_joint(joints.size(), -1);
  size_t columns = 0;
  bool header = false;
  std::string line;
  std::vector<double> values, joint_values(joints.size());
  uint64_t line_number = 0;
  while (std::getline(in, line)) {
    ++line_number;
    const std::string trimmed = msgs::Trim(line);
    if (trimmed.empty() || trimmed[0] == '#') continue;
    const std::vector<std::string> fields = Split(trimmed);
    if (!header) {
      const std::string where = path + ": header (line " + std::to_string(line_number) + ")";
      for (size_t i = 0; i < kFixed; ++i) {
        if (i >= fields.size() || fields[i] != kFixedColumns[i]) {
          throw MotionFileError(where + ": column " + std::to_string(i + 1) + " must be \"" +
                                kFixedColumns[i] + "\" (" +
                                "time,root_x,root_y,root_z,root_qw,root_qx,root_qy,root_qz, "
                                "then joint names)");
        }
      }
      std::vector<std::string> unknown, valid;
      for (const SimJoint& j : joints) valid.push_back(j.name);
      for (size_t c = kFixed; c < fields.size(); ++c) {
        const auto it = std::find(valid.begin(), valid.end(), fields[c]);
        if (it == valid.end()) {
          unknown.push_back(fields[c]);
          continue;
        }
        const size_t j = static_cast<size_t>(it - valid.begin());
        if (column_of_joint[j] >= 0) {
          throw MotionFileError(where + ": joint \"" + fields[c] + "\" appears twice");
        }
        column_of_joint[j] = static_cast<int>(c);
      }
      std::vector<std::string> missing;
      for (size_t j = 0; j < joints.size(); ++j) {
        if (column_of_joint[j] < 0) missing.push_back(joints[j].name);
      }
      if (!unknown.empty() || !missing.empty()) {
        throw MotionFileError(
            where + ": does not fit robot " + robot.robot().name() +
            (unknown.empty() ? "" : "; not its joints: " + msgs::Join(unknown)) +
            (missing.empty() ? "" : "; its joints without a column: " + msgs::Join(missing)) +
            " (its joints: " + msgs::Join(valid) + ")");
      }
      columns = fields.size();
      header = true;
      continue;
    }
    if (fields.size() != columns) {
      ++validation->input().decode_errors;
      continue;
    }
    values.resize(columns);
    bool parsed = true;
    for (size_t c = 0; c < columns && parsed; ++c) parsed = ParseNumber(fields[c], &values[c]);
    if (!parsed) {
      ++validation->input().decode_errors;
      continue;
    }
    for (size_t j = 0; j < joints.size(); ++j) joint_values[j] = values[column_of_joint[j]];
    validation->AddTimed(values[0], &values[1], &values[4], joint_values.data(),
                         joint_values.size(), 0.0);
    ++summary.records;
  }
  if (!header) throw MotionFileError(path + ": no header row (see the CSV layout)");
  return summary;
}

void WriteMotionCsv(const std::string& path, const std::vector<std::string>& joint_names,
                    const std::vector<MotionFrame>& frames) {
  std::ofstream out(path, std::ios::trunc);
  if (!out) throw MotionFileError(path + ": cannot create the CSV file");
  out << "time,root_x,root_y,root_z,root_qw,root_qx,root_qy,root_qz";
  for (const std::string& name : joint_names) out << "," << name;
  out << "\n";
  char number[40];
  const auto put = [&](double v) {
    std::snprintf(number, sizeof(number), "%.17g", v);
    out << number;
  };
  for (const MotionFrame& f : frames) {
    if (f.joints.size() != joint_names.size()) {
      throw MotionFileError(path + ": a frame has " + std::to_string(f.joints.size()) +
                            " joint values for " + std::to_string(joint_names.size()) + " joints");
    }
    put(f.time_s);
    const auto field = [&](double v) {
      out << ",";
      put(v);
    };
    for (double v : f.root_position) field(v);
    for (double v : f.root_quaternion) field(v);
    for (double v : f.joints) field(v);
    out << "\n";
  }
  out.close();
  if (!out) throw MotionFileError(path + ": cannot write the CSV file");
}

}  // namespace kinema::sim
