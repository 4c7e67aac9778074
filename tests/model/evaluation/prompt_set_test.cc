// The held-out prompt set: the committed file loads, holds enough prompts of every family and
// composition, none of them a caption the training grammar writes; a broken file is refused
// naming the line and what is wrong.
#include "model/evaluation/prompt_set.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cctype>
#include <cstdio>
#include <fstream>
#include <map>
#include <set>

#include "model/dataset/captions.h"
#include "model/dataset/families.h"

namespace kinema::model {
namespace {

const std::string kPromptSet =
    std::string(KINEMA_SOURCE_DIR) + "/model/evaluation/heldout/prompts.tsv";

// Lowercase letters, digits and single spaces: "A person walks forward." = "a person walks
// forward".
std::string Normalised(const std::string& text) {
  std::string out;
  for (char c : text) {
    const unsigned char u = static_cast<unsigned char>(c);
    if (std::isalnum(u)) {
      out.push_back(static_cast<char>(std::tolower(u)));
    } else if (!out.empty() && out.back() != ' ') {
      out.push_back(' ');
    }
  }
  while (!out.empty() && out.back() == ' ') out.pop_back();
  return out;
}

TEST(PromptSetTest, TheCommittedSetCoversEveryFamilyAndComposition) {
  const std::vector<HeldOutPrompt> prompts = LoadPromptSet(kPromptSet);
  std::map<std::string, int> per_family, stating;
  for (const HeldOutPrompt& p : prompts) {
    ++per_family[p.family];
    if (!p.params.empty()) ++stating[p.family];
  }
  for (const auto& [family, keys] : PromptFamilies()) {
    EXPECT_GE(per_family[family], 20) << family;
  }
  EXPECT_GE(per_family["sequence"], 40);
  EXPECT_GE(per_family["simultaneous"], 40);
  // Amounts: angles, counts, distances and speeds are stated often enough to be measured.
  for (const char* family : {"turn_left", "turn_right", "walk_forward", "walk_backward"}) {
    EXPECT_GE(stating[family], 8) << family;
  }
  for (const char* family : {"jump_in_place", "clap", "squat", "wave_right"}) {
    EXPECT_GE(stating[family], 5) << family;
  }
  for (const HeldOutPrompt& p : prompts) {
    if (p.family == "sequence") {
      EXPECT_GE(p.parts.size(), 2u) << p.line;
    } else if (p.family == "simultaneous") {
      EXPECT_EQ(p.parts.size(), 2u) << p.line;
    }
  }
}

TEST(PromptSetTest, NoPromptIsACaptionTheTrainingGrammarWrites) {
  // Many draws of every family's parameters, each with all the captions its templates allow,
  // and two-segment sentences: the plain forms ("a person walks forward") come up many times.
  std::set<std::string> training;
  const std::vector<MotionFamily> families = MotionFamilies();
  std::vector<MotionParams> drawn;
  for (size_t f = 0; f < families.size(); ++f) {
    for (int draw = 0; draw < 300; ++draw) {
      Rng rng = Rng::ForStream(17, f * 1000 + static_cast<size_t>(draw));
      const MotionParams params = families[f].sample(rng, SegmentBudget{});
      for (const std::string& c : DistinctCaptions(params, rng, CaptionPool::kTraining, 30)) {
        training.insert(Normalised(c));
      }
      drawn.push_back(params);
    }
  }
  Rng rng(5);
  for (int i = 0; i < 20000; ++i) {
    const MotionParams& a = drawn[static_cast<size_t>(i * 7919) % drawn.size()];
    const MotionParams& b = drawn[static_cast<size_t>(i * 104729 + 3) % drawn.size()];
    training.insert(Normalised(CaptionSequence(a, b, rng, CaptionPool::kTraining)));
  }
  ASSERT_GT(training.size(), 5000u);
  for (const HeldOutPrompt& p : LoadPromptSet(kPromptSet)) {
    EXPECT_EQ(training.count(Normalised(p.text)), 0u)
        << "line " << p.line << ": \"" << p.text << "\" is a training caption";
  }
}

std::string LoadError(const std::string& contents) {
  const std::string path = "/tmp/kinema-prompts-" + std::to_string(::getpid()) + ".tsv";
  std::ofstream(path) << contents;
  try {
    LoadPromptSet(path);
  } catch (const PromptSetError& e) {
    std::remove(path.c_str());
    return e.what();
  }
  std::remove(path.c_str());
  return "(accepted)";
}

TEST(PromptSetTest, ABrokenFileIsRefusedNamingTheLineAndTheField) {
  const std::string ok = "# a comment\nturn_left\tangle_deg=90\tshe turns left\n";
  EXPECT_EQ(LoadError(ok), "(accepted)");
  EXPECT_NE(LoadError(ok + "dance\t-\tshe dances\n").find(":3: unknown family \"dance\""),
            std::string::npos);
  EXPECT_NE(LoadError(ok + "turn_left\tcount=2\tturns left twice\n")
                .find(":3: turn_left has no parameter \"count\" (it takes angle_deg)"),
            std::string::npos);
  EXPECT_NE(LoadError(ok + "clap\tcount=two\tclaps twice\n")
                .find(":3: parameter count: \"two\" is not a value it takes"),
            std::string::npos);
  EXPECT_NE(LoadError(ok + "walk_forward\tspeed=medium\twalks\n").find("\"medium\""),
            std::string::npos);
  EXPECT_NE(LoadError(ok + "walk_forward\t-\n").find(":3: expected family<TAB>parameters<TAB>"),
            std::string::npos);
  EXPECT_NE(LoadError(ok + "turn_left\t-\tShe turns left\n")
                .find(":3: the prompt \"She turns "
                      "left\" is there twice"),
            std::string::npos);
  EXPECT_NE(LoadError(ok + "sequence\tparts=walk_forward\twalks\n")
                .find(":3: sequence: expected 2 or 3 parts"),
            std::string::npos);
  EXPECT_NE(LoadError(ok + "simultaneous\tparts=walk_forward+tango\twalks, dancing\n")
                .find(":3: part \"tango\": unknown family"),
            std::string::npos);
  const std::vector<HeldOutPrompt> parsed = [&] {
    const std::string path = "/tmp/kinema-prompts-ok-" + std::to_string(::getpid()) + ".tsv";
    std::ofstream(path) << "sequence\tparts=walk_forward(steps=3;speed=slow)>turn_left(angle_deg="
                           "90)\tthree slow steps, then a left turn\n";
    const std::vector<HeldOutPrompt> p = LoadPromptSet(path);
    std::remove(path.c_str());
    return p;
  }();
  ASSERT_EQ(parsed.size(), 1u);
  ASSERT_EQ(parsed[0].parts.size(), 2u);
  EXPECT_EQ(parsed[0].parts[0].family, "walk_forward");
  EXPECT_EQ(parsed[0].parts[0].params.at("steps"), "3");
  EXPECT_EQ(parsed[0].parts[0].params.at("speed"), "slow");
  EXPECT_EQ(parsed[0].parts[1].params.at("angle_deg"), "90");
}

}  // namespace
}  // namespace kinema::model
