// Captions that state amounts say what the synthesized motion does: the angle a turn or a spin
// turns by and the number of jumps, in digits; the distance a walk, jog or run travels and a
// walk's steps, in words or digits. Clips come from the data set's own path
// (GenerateDatasetClip), captions from its text lines, and the measures are taken here from the
// poses and contact labels.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <optional>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "model/dataset/dataset_writer.h"
#include "model/dataset/motion_quality.h"
#include "model/motion/rotation.h"

namespace kinema::model {
namespace {

constexpr double kPi = 3.14159265358979323846;

// The captions of a clip's text lines.
std::vector<std::string> Captions(const DatasetClip& clip) {
  std::vector<std::string> out;
  for (const std::string& line : clip.text_lines) out.push_back(line.substr(0, line.find('#')));
  return out;
}

// Total yaw change of the root over a clip, unwrapped, degrees (+ = left).
double TurnDegrees(const SynthesizedClip& clip) {
  double total = 0.0;
  for (size_t i = 1; i < clip.poses.size(); ++i) {
    const double a = -HeadingAngle(clip.poses[i - 1].local_rotations[0]);
    const double b = -HeadingAngle(clip.poses[i].local_rotations[0]);
    total += std::remainder(b - a, 2.0 * kPi);
  }
  return total * 180.0 / kPi;
}

DatasetConfig DigitsOnly(const std::vector<std::string>& families) {
  DatasetConfig config;
  config.seed = 13;
  config.clips.families = families;
  config.clips.two_segment_fraction = 0.0;
  config.captions.digits_share = 1.0;
  return config;
}

TEST(StatedAmountsTest, DigitAnglesAreTheAnglesTheTurnsAndSpinsTurn) {
  const DatasetConfig config = DigitsOnly({"turn_in_place", "spin"});
  const std::regex degrees("([0-9]+) degrees");
  int stated = 0;
  for (int64_t i = 0; i < 60; ++i) {
    const DatasetClip clip = GenerateDatasetClip(config, i);
    const double measured = std::abs(TurnDegrees(clip.clip));
    for (const std::string& caption : Captions(clip)) {
      std::smatch match;
      if (!std::regex_search(caption, match, degrees)) continue;
      ++stated;
      // Turns to the nearest 45 degrees, spins to the nearest half turn, of angles drawn within
      // 5 degrees of those; the motion turns by its angle within a few degrees.
      EXPECT_NEAR(std::stod(match[1]), measured, 12.0) << caption;
      EXPECT_EQ(caption.find("ninety"), std::string::npos) << caption;
    }
  }
  EXPECT_GT(stated, 60);
}

TEST(StatedAmountsTest, DigitCountsAreTheJumpsTheMotionMakes) {
  const DatasetConfig config = DigitsOnly({"jump_in_place", "jump_forward"});
  const std::regex times("([0-9]+) times");
  int stated = 0;
  for (int64_t i = 0; i < 60; ++i) {
    const DatasetClip clip = GenerateDatasetClip(config, i);
    const int jumps = static_cast<int>(AnalyzeJumps(clip.clip.poses, clip.clip.fps).jumps.size());
    for (const std::string& caption : Captions(clip)) {
      std::smatch match;
      if (std::regex_search(caption, match, times)) {
        ++stated;
        EXPECT_EQ(std::stoi(match[1]), jumps) << caption;
      } else if (caption.find(" once") != std::string::npos) {
        EXPECT_EQ(jumps, 1) << caption;
      }
      EXPECT_EQ(caption.find("twice"), std::string::npos) << caption;
    }
  }
  EXPECT_GT(stated, 40);
}

// The distance a caption states, m ("three metres", "2.5 meters", "half a metre", "one and a
// half metres"), if any.
std::optional<double> StatedMetres(const std::string& caption) {
  static const std::map<std::string, double> kNumbers = {
      {"one", 1},   {"two", 2},   {"three", 3}, {"four", 4}, {"five", 5},    {"six", 6},
      {"seven", 7}, {"eight", 8}, {"nine", 9},  {"ten", 10}, {"eleven", 11}, {"twelve", 12}};
  std::istringstream stream(caption);
  std::vector<std::string> words;
  for (std::string word; stream >> word;) {
    if (word.back() == ',') word.pop_back();
    words.push_back(word);
  }
  for (size_t i = 1; i < words.size(); ++i) {
    if (words[i].rfind("metre", 0) != 0 && words[i].rfind("meter", 0) != 0) continue;
    const std::string& before = words[i - 1];
    if (before.find_first_not_of("0123456789.") == std::string::npos) return std::stod(before);
    if (before == "a" && i >= 2 && words[i - 2] == "half") return 0.5;  // "half a metre"
    if (before == "half" && i >= 4 && words[i - 3] == "and") {          // "two and a half"
      return kNumbers.at(words[i - 4]) + 0.5;
    }
    return kNumbers.at(before);
  }
  return std::nullopt;
}

// The steps a caption states ("takes four steps forward", "takes 9 steps back"), if any.
std::optional<int> StatedSteps(const std::string& caption) {
  static const std::map<std::string, int> kNumbers = {
      {"two", 2},   {"three", 3}, {"four", 4}, {"five", 5},    {"six", 6},    {"seven", 7},
      {"eight", 8}, {"nine", 9},  {"ten", 10}, {"eleven", 11}, {"twelve", 12}};
  std::smatch match;
  if (!std::regex_search(caption, match, std::regex("takes ([a-z0-9]+) steps (forward|back)"))) {
    return std::nullopt;
  }
  const std::string n = match[1];
  return n.find_first_not_of("0123456789") == std::string::npos ? std::stoi(n) : kNumbers.at(n);
}

// Measured here: the root's horizontal travel over frames [begin, end), m, and the frames in
// it where a foot comes down from the air.
double RootTravel(const SynthesizedClip& clip, int begin, int end) {
  const Eigen::Vector3d d = clip.poses[end - 1].positions[0] - clip.poses[begin].positions[0];
  return std::hypot(d.x(), d.z());
}
int Landings(const SynthesizedClip& clip, int begin, int end) {
  int n = 0;
  for (int f = std::max(begin, 1); f < end; ++f) {
    for (int side = 0; side < 2; ++side) {
      n += clip.contacts[f][side] != FootContact::kNone &&
           clip.contacts[f - 1][side] == FootContact::kNone;
    }
  }
  return n;
}

TEST(StatedAmountsTest, DistancesAreWithinFifteenPercentOfTheRootsTravelAndStepsAreCounted) {
  DatasetConfig config;
  config.seed = 17;
  config.clips.families = {"walk_forward", "walk_backward", "jog", "run"};
  config.clips.two_segment_fraction = 0.5;
  config.captions.distance_share = 1.0;
  config.captions.digits_share = 0.5;
  int distances = 0, steps = 0, in_words = 0, in_digits = 0, metres = 0, meters = 0;
  for (int64_t i = 0; i < 120; ++i) {
    const DatasetClip clip = GenerateDatasetClip(config, i);
    const SynthesizedClip& motion = clip.clip;
    for (const std::string& line : clip.text_lines) {
      const std::string caption = line.substr(0, line.find('#'));
      // The span a caption describes: a one-segment clip's captions, and every clip's caption
      // lines of one segment (a span other than 0#0).
      const double to = std::stod(line.substr(line.rfind('#') + 1));
      const double from = std::stod(line.substr(line.find('#', line.find('#') + 1) + 1));
      int begin = 0, end = static_cast<int>(motion.poses.size());
      if (to > 0.0) {
        begin = static_cast<int>(std::lround(from * motion.fps));
        end = static_cast<int>(std::lround(to * motion.fps));
      } else if (motion.segments.size() > 1) {
        continue;  // a whole-sequence caption: several distances
      }
      if (const std::optional<double> stated = StatedMetres(caption)) {
        ++distances;
        const double travelled = RootTravel(motion, begin, end);
        EXPECT_NEAR(*stated, travelled, 0.15 * travelled) << caption;
        const bool digits = std::regex_search(caption, std::regex("[0-9] met"));
        in_digits += digits;
        in_words += !digits;
        metres += caption.find(" metre") != std::string::npos;
        meters += caption.find(" meter") != std::string::npos;
      }
      if (const std::optional<int> stated = StatedSteps(caption)) {
        ++steps;
        EXPECT_EQ(*stated, Landings(motion, begin, end)) << caption;
      }
    }
  }
  EXPECT_GT(distances, 150);
  EXPECT_GT(steps, 20);
  EXPECT_GT(in_words, 30);
  EXPECT_GT(in_digits, 30);
  EXPECT_GT(metres, 30);
  EXPECT_GT(meters, 30);
  // A share of 0 states none; curves, circles and sideways walks never.
  DatasetConfig off = config;
  off.captions.distance_share = 0.0;
  DatasetConfig bends = config;
  bends.clips.families = {"walk_curve", "walk_circle", "walk_sideways", "turn_in_place"};
  for (int64_t i = 0; i < 40; ++i) {
    for (const DatasetConfig& c : {off, bends}) {
      for (const std::string& caption : Captions(GenerateDatasetClip(c, i))) {
        EXPECT_FALSE(StatedMetres(caption).has_value()) << caption;
        EXPECT_FALSE(StatedSteps(caption).has_value()) << caption;
      }
    }
  }
}

}  // namespace
}  // namespace kinema::model
