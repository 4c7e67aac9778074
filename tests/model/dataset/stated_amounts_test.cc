// Captions that state amounts in digits say what the synthesized motion does: the angle a turn
// or a spin turns by, the number of jumps. Clips come from the data set's own path
// (GenerateDatasetClip), captions from its text lines.
#include <gtest/gtest.h>

#include <cmath>
#include <regex>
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

}  // namespace
}  // namespace kinema::model
