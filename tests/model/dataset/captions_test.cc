// Captions: HumanML3D-style sentences with the parameters in words, several templates per family,
// and held-out phrasings that never appear in training captions.
#include "model/dataset/captions.h"

#include <gtest/gtest.h>

#include <cctype>
#include <regex>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace kinema::model {
namespace {

std::vector<std::string> Words(const std::string& text) {
  std::vector<std::string> out;
  std::string word;
  for (char c : text) {
    if (std::isalnum(static_cast<unsigned char>(c)) || c == '-') {
      word += c;
    } else if (!word.empty()) {
      out.push_back(word);
      word.clear();
    }
  }
  if (!word.empty()) out.push_back(word);
  return out;
}

// Whether `phrase` occurs in `text` as whole words.
bool ContainsPhrase(const std::string& text, const std::string& phrase) {
  const std::vector<std::string> t = Words(text), p = Words(phrase);
  for (size_t i = 0; i + p.size() <= t.size(); ++i) {
    bool match = true;
    for (size_t k = 0; k < p.size() && match; ++k) match = t[i + k] == p[k];
    if (match) return true;
  }
  return false;
}

// Parameters of every family, drawn as the data set draws them.
std::vector<MotionParams> SampleParams(int per_family) {
  std::vector<MotionParams> out;
  for (const MotionFamily& family : MotionFamilies()) {
    for (int i = 0; i < per_family; ++i) {
      Rng rng = Rng::ForStream(11, static_cast<uint64_t>(i));
      out.push_back(family.sample(rng, {2.0, 10.0, false, true}));
    }
  }
  return out;
}

TEST(MotionCaptionsTest, GivesTheExamplesOfItsHeader) {
  Rng rng(1);
  LocomotionParams walk;
  walk.speed = 0.7;
  bool slowly = false;
  for (int i = 0; i < 50; ++i)
    slowly |= CaptionSegment(walk, rng, CaptionPool::kTraining).find("walks forward slowly") !=
              std::string::npos;
  EXPECT_TRUE(slowly);
  TurnParams turn;
  turn.angle = 1.5707963267948966;
  bool ninety_left = false;
  for (int i = 0; i < 50; ++i) {
    const std::string c = CaptionSegment(turn, rng, CaptionPool::kTraining);
    EXPECT_TRUE(ContainsPhrase(c, "left")) << c;
    ninety_left |= ContainsPhrase(c, "turns to the left ninety degrees");
  }
  EXPECT_TRUE(ninety_left);
  JumpParams jump;
  jump.count = 2;
  jump.distance = 0.5;
  bool twice = false;
  for (int i = 0; i < 50; ++i)
    twice |=
        ContainsPhrase(CaptionSegment(jump, rng, CaptionPool::kTraining), "jumps forward twice");
  EXPECT_TRUE(twice);
  WaveParams wave;
  wave.hand = Side::kRight;
  bool right_hand = false;
  for (int i = 0; i < 50; ++i)
    right_hand |= ContainsPhrase(CaptionSegment(wave, rng, CaptionPool::kTraining),
                                 "waves with the right hand");
  EXPECT_TRUE(right_hand);
}

TEST(MotionCaptionsTest, EveryFamilyHasSeveralTemplatesInBothPools) {
  for (const MotionParams& params : SampleParams(10)) {
    EXPECT_GE(CaptionTemplateCount(params, CaptionPool::kTraining), 4);
    EXPECT_GE(CaptionTemplateCount(params, CaptionPool::kHeldOut), 2);
  }
}

TEST(MotionCaptionsTest, CaptionsAreLowercaseSentencesWithoutFinalPeriod) {
  Rng rng(3);
  for (const MotionParams& params : SampleParams(10)) {
    for (CaptionPool pool : {CaptionPool::kTraining, CaptionPool::kHeldOut}) {
      const std::string c = CaptionSegment(params, rng, pool);
      ASSERT_FALSE(c.empty());
      for (char ch : c) EXPECT_FALSE(std::isupper(static_cast<unsigned char>(ch))) << c;
      EXPECT_NE(c.back(), '.');
      EXPECT_EQ(c.find("  "), std::string::npos) << c;
      EXPECT_EQ(c.find('#'), std::string::npos) << "'#' separates HumanML3D fields";
      EXPECT_EQ(c.find('*'), std::string::npos) << "'*' separates stream segments";
    }
  }
}

TEST(MotionCaptionsTest, HeldOutPhrasingsNeverAppearInTrainingCaptions) {
  const std::vector<std::string> held_out = HeldOutPhrases();
  ASSERT_GE(held_out.size(), 20u);
  std::set<std::string> training;
  const std::vector<MotionParams> params = SampleParams(40);
  Rng rng(5);
  for (size_t i = 0; i < params.size(); ++i) {
    for (int k = 0; k < 6; ++k)
      training.insert(CaptionSegment(params[i], rng, CaptionPool::kTraining));
    training.insert(CaptionSequence(params[i], params[(i * 7 + 3) % params.size()], rng,
                                    CaptionPool::kTraining));
  }
  EXPECT_GT(training.size(), 3000u);
  for (const std::string& caption : training) {
    for (const std::string& phrase : held_out) {
      EXPECT_FALSE(ContainsPhrase(caption, phrase)) << "'" << phrase << "' in: " << caption;
    }
  }
  // Every held-out caption uses at least one held-out phrase, and none equals a training one.
  for (size_t i = 0; i < params.size(); i += 7) {
    const std::string c = CaptionSegment(params[i], rng, CaptionPool::kHeldOut);
    bool uses = false;
    for (const std::string& phrase : held_out) uses |= ContainsPhrase(c, phrase);
    EXPECT_TRUE(uses) << c;
    EXPECT_EQ(training.count(c), 0u) << c;
  }
}

TEST(MotionCaptionsTest, SequencesJoinBothSegments) {
  Rng rng(9);
  LocomotionParams walk;
  JumpParams jump;
  const std::string c = CaptionSequence(walk, jump, rng, CaptionPool::kTraining);
  EXPECT_NE(c.find("walk"), std::string::npos) << c;
  EXPECT_NE(c.find("then"), std::string::npos) << c;
  EXPECT_TRUE(c.find("jump") != std::string::npos || c.find("hop") != std::string::npos) << c;
  const std::vector<std::string> distinct = DistinctCaptions(walk, rng, CaptionPool::kTraining, 3);
  EXPECT_EQ(distinct.size(), 3u);
  EXPECT_EQ(std::set<std::string>(distinct.begin(), distinct.end()).size(), 3u);
}

// The caption without its subject ("a person walks" -> "walks"); empty if it has none.
std::string WithoutSubject(const std::string& caption) {
  for (const std::string subject : {"a person ", "someone ", "a man ", "a woman ", "the person "}) {
    if (caption.rfind(subject, 0) == 0) return caption.substr(subject.size());
  }
  return "";
}

// Every training verb phrase of `params` (drawn until no new one turns up for a while).
std::set<std::string> TrainingPhrases(const MotionParams& params) {
  std::set<std::string> out;
  Rng rng(17);
  for (int i = 0; i < 600; ++i) out.insert(DescribeSegment(params, rng, CaptionPool::kTraining));
  return out;
}

// Arm actions and the plain gerund phrase their layered captions must be able to use.
std::vector<std::pair<MotionParams, std::string>> RequiredGerunds() {
  std::vector<std::pair<MotionParams, std::string>> out;
  const std::pair<Side, std::string> sides[] = {
      {Side::kRight, "the right"}, {Side::kLeft, "the left"}, {Side::kBoth, "both"}};
  for (const auto& [side, words] : sides) {
    WaveParams wave;
    wave.hand = side;
    out.emplace_back(wave, "waving " + words + (side == Side::kBoth ? " hands" : " hand"));
    RaiseArmsParams raise;
    raise.arms = side;
    out.emplace_back(raise, "raising " + words + (side == Side::kBoth ? " arms" : " arm"));
    PunchParams punch;
    punch.hand = side;
    out.emplace_back(punch, "punching with " + words + (side == Side::kBoth ? " hands" : " hand"));
  }
  out.emplace_back(ClapParams{}, "clapping the hands");
  for (Side side : {Side::kRight, Side::kLeft}) {
    ReachParams reach;
    reach.hand = side;
    out.emplace_back(reach, std::string("reaching forward with the ") +
                                (side == Side::kRight ? "right" : "left") + " hand");
  }
  return out;
}

TEST(MotionCaptionsTest, LayeredCaptionsCanSayEveryBaseWhileEveryRequiredGerund) {
  LocomotionParams walk;  // 1.3 m/s: "walks forward" with no pace word is one of its phrasings
  LocomotionParams backward;
  backward.direction = TravelDirection::kBackward;
  backward.speed = 0.7;
  LocomotionParams curve;
  curve.path = PathShape::kCurve;
  curve.turn_rate = 0.4;
  TurnParams turn;  // ninety degrees to the left
  const std::vector<MotionParams> bases = {walk, backward, curve, turn};
  const std::vector<std::pair<MotionParams, std::string>> layers = RequiredGerunds();
  ASSERT_EQ(layers.size(), 12u);
  Rng rng(23);
  for (const MotionParams& base : bases) {
    const std::set<std::string> phrases = TrainingPhrases(base);
    for (const auto& [layer, gerund] : layers) {
      SCOPED_TRACE(gerund);
      bool found = false;
      for (int i = 0; i < 400 && !found; ++i) {
        const std::string c = WithoutSubject(
            CaptionSegment(CaptionedSegment{base, layer}, rng, CaptionPool::kTraining));
        ASSERT_FALSE(c.empty());
        const std::string tail = " while " + gerund;
        found = c.size() > tail.size() &&
                c.compare(c.size() - tail.size(), tail.size(), tail) == 0 &&
                phrases.count(c.substr(0, c.size() - tail.size())) == 1;
      }
      EXPECT_TRUE(found) << "'<base> while " << gerund << "' never came up";
    }
  }
  // The examples of the captions' header.
  std::set<std::string> seen;
  WaveParams right;
  for (int i = 0; i < 3000; ++i) {
    seen.insert(
        WithoutSubject(CaptionSegment(CaptionedSegment{walk, right}, rng, CaptionPool::kTraining)));
    seen.insert(
        WithoutSubject(CaptionSegment(CaptionedSegment{turn, right}, rng, CaptionPool::kTraining)));
  }
  for (const std::string example :
       {"walks forward while waving the right hand", "walks forward and waves the right hand",
        "waves the right hand while walking forward",
        "turns to the left ninety degrees while waving the right hand"}) {
    EXPECT_EQ(seen.count(example), 1u) << example;
  }
  RaiseArmsParams both;
  bool raised = false;
  for (int i = 0; i < 400; ++i) {
    raised |= CaptionSegment(CaptionedSegment{walk, both}, rng, CaptionPool::kTraining)
                  .find("with both arms raised") != std::string::npos;
  }
  EXPECT_TRUE(raised);
}

TEST(MotionCaptionsTest, LayeredCaptionsKeepThePoolsApartAndTokenise) {
  const std::vector<std::string> held_out = HeldOutPhrases();
  std::vector<CaptionedSegment> layered;
  for (const MotionParams& base : SampleParams(6)) {
    if (!std::holds_alternative<LocomotionParams>(base) &&
        !std::holds_alternative<TurnParams>(base) &&
        !std::holds_alternative<SidestepParams>(base)) {
      continue;
    }
    for (const auto& layer : RequiredGerunds()) layered.push_back({base, layer.first});
  }
  ASSERT_GT(layered.size(), 500u);
  Rng rng(29);
  std::set<std::string> training;
  for (const CaptionedSegment& segment : layered) {
    for (int k = 0; k < 3; ++k) {
      const std::string c = CaptionSegment(segment, rng, CaptionPool::kTraining);
      training.insert(c);
      for (const std::string& phrase : held_out) {
        EXPECT_FALSE(ContainsPhrase(c, phrase)) << "'" << phrase << "' in: " << c;
      }
      EXPECT_EQ(c.find("  "), std::string::npos) << c;
      EXPECT_EQ(CaptionTokens(c).find("/OTHER"), std::string::npos) << CaptionTokens(c);
    }
  }
  for (const CaptionedSegment& segment : layered) {
    const std::string c = CaptionSegment(segment, rng, CaptionPool::kHeldOut);
    bool uses = false;
    for (const std::string& phrase : held_out) uses |= ContainsPhrase(c, phrase);
    EXPECT_TRUE(uses) << c;
    EXPECT_EQ(training.count(c), 0u) << c;
  }
}

TEST(MotionCaptionsTest, SequencesOfThreeUseEveryFormInOrder) {
  LocomotionParams walk;
  TurnParams turn;
  JumpParams jump;
  const std::vector<CaptionedSegment> three = {{walk}, {turn}, {jump}};
  // A walk, a turn, a jump, in that order, joined by each form's words (no phrase of these three
  // holds a comma or "then").
  const std::string subject = "^(a person|someone|a man|a woman|the person) ";
  const std::string a = "[^,]*walk[^,]*", b = "[^,]*turn[^,]*", c = "[^,]*(jump|hop)[^,]*$";
  const std::regex then_then(subject + a + ", then " + b + ", then " + c);
  const std::regex comma_and_then(subject + a + ", (?!then )" + b + " and then " + c);
  const std::regex and_then_then(subject + a + " and then " + b + ", then " + c);
  Rng rng(31);
  int counts[3] = {0, 0, 0};
  for (int i = 0; i < 300; ++i) {
    const std::string caption = CaptionSequence(three, rng, CaptionPool::kTraining);
    const bool forms[3] = {std::regex_match(caption, then_then),
                           std::regex_match(caption, comma_and_then),
                           std::regex_match(caption, and_then_then)};
    EXPECT_EQ(forms[0] + forms[1] + forms[2], 1) << caption;
    for (int k = 0; k < 3; ++k) counts[k] += forms[k];
  }
  for (int k = 0; k < 3; ++k) EXPECT_GT(counts[k], 60) << "form " << k;
  for (int i = 0; i < 50; ++i) {
    const std::string caption = CaptionSequence(three, rng, CaptionPool::kHeldOut);
    EXPECT_NE(caption.find("after which the figure"), std::string::npos) << caption;
    EXPECT_NE(caption.find("afterwards"), std::string::npos) << caption;
  }
  EXPECT_THROW(CaptionSequence({{walk}}, rng, CaptionPool::kTraining), std::invalid_argument);
  EXPECT_THROW(CaptionSequence({{walk}, {turn}, {jump}, {walk}}, rng, CaptionPool::kTraining),
               std::invalid_argument);
}

TEST(MotionCaptionsTest, DigitsWriteCountsAndAnglesAsNumbersForTheirShare) {
  CaptionOptions digits;
  digits.digits_share = 1.0;
  JumpParams jumps;
  jumps.count = 3;
  TurnParams left;  // ninety degrees to the left
  TurnParams around;
  around.angle = -3.14159;
  TurnParams spin;
  spin.spin = true;
  spin.angle = 2.0 * 3.14159;
  TurnParams spin_and_half = spin;
  spin_and_half.angle = 3.0 * 3.14159;
  SquatParams squats;
  squats.count = 4;
  Rng rng(37);
  std::set<std::string> seen;
  for (int i = 0; i < 400; ++i) {
    for (const MotionParams& params :
         std::vector<MotionParams>{jumps, left, around, spin, spin_and_half, squats}) {
      for (CaptionPool pool : {CaptionPool::kTraining, CaptionPool::kHeldOut}) {
        const std::string c = CaptionSegment(CaptionedSegment{params}, rng, pool, digits);
        for (const std::string word :
             {"three", "four", "twice", "ninety", "forty-five", "hundred", "full", "half"}) {
          EXPECT_FALSE(ContainsPhrase(c, word)) << c;
        }
        EXPECT_FALSE(std::regex_search(CaptionTokens(c), std::regex("[0-9]/(?!NUM)")))
            << CaptionTokens(c);
        if (pool == CaptionPool::kTraining) seen.insert(WithoutSubject(c));
      }
    }
  }
  for (const std::string example :
       {"jumps 3 times", "turns to the left 90 degrees", "turns 90 degrees to the left",
        "turns 180 degrees", "spins 360 degrees", "spins around 540 degrees", "does 4 squats"}) {
    EXPECT_EQ(seen.count(example), 1u) << example;
  }
  EXPECT_EQ(CaptionTokens("a person jumps 3 times"),
            "a/DET person/NOUN jump/VERB 3/NUM times/NOUN");
  // A share: about that share of the captions, the others in words; 0 is the words of before.
  CaptionOptions half;
  half.digits_share = 0.5;
  int in_digits = 0, in_words = 0;
  for (int i = 0; i < 1000; ++i) {
    const std::string c =
        CaptionSegment(CaptionedSegment{jumps}, rng, CaptionPool::kTraining, half);
    in_digits += ContainsPhrase(c, "3 times");
    in_words += ContainsPhrase(c, "three times");
  }
  EXPECT_NEAR(in_digits / 1000.0, 0.5, 0.05) << "every jump phrasing says the count";
  EXPECT_EQ(in_digits + in_words, 1000);
  Rng a(41), b(41);
  for (int i = 0; i < 50; ++i) {
    EXPECT_EQ(CaptionSegment(CaptionedSegment{jumps}, a, CaptionPool::kTraining, CaptionOptions{}),
              CaptionSegment(jumps, b, CaptionPool::kTraining));
  }
}

TEST(MotionCaptionsTest, DistancesAreStatedRoundedForTheirShareOfStraightTravel) {
  CaptionOptions distances;
  distances.distance_share = 1.0;
  LocomotionParams walk;  // forward, straight
  LocomotionParams back = walk;
  back.direction = TravelDirection::kBackward;
  back.speed = 0.7;
  LocomotionParams run = walk;
  run.gait = Gait::kRun;
  run.speed = 4.0;
  const CaptionedSegment walked{walk, std::nullopt, 3.1, 5};
  const CaptionedSegment backed{back, std::nullopt, 2.4, 6};
  const CaptionedSegment ran{run, std::nullopt, 17.2, 20};
  Rng rng(43);
  std::set<std::string> seen;
  for (int i = 0; i < 600; ++i) {
    for (const CaptionedSegment& segment : {walked, backed, ran}) {
      const std::string c =
          WithoutSubject(CaptionSegment(segment, rng, CaptionPool::kTraining, distances));
      seen.insert(c);
      EXPECT_TRUE(c.find("metre") != std::string::npos || c.find("meter") != std::string::npos ||
                  c.find(" steps ") != std::string::npos)
          << c;
      EXPECT_EQ(CaptionTokens(c).find("/OTHER"), std::string::npos) << CaptionTokens(c);
    }
  }
  for (const std::string example :
       {"walks forward three metres", "walks three meters forward", "takes five steps forward",
        "walks backward two and a half metres", "walks two and a half meters backward",
        "takes six steps back", "runs 17 metres", "runs forward 17 meters"}) {
    EXPECT_EQ(seen.count(example), 1u) << example;
  }
  // In digits when the caption writes digits; "half a metre" below one.
  CaptionOptions both = distances;
  both.digits_share = 1.0;
  seen.clear();
  for (int i = 0; i < 400; ++i) {
    seen.insert(WithoutSubject(CaptionSegment(backed, rng, CaptionPool::kTraining, both)));
    seen.insert(WithoutSubject(CaptionSegment(CaptionedSegment{walk, std::nullopt, 0.55, 2}, rng,
                                              CaptionPool::kTraining, distances)));
  }
  for (const std::string example : {"walks 2.5 meters backward", "takes 6 steps backward",
                                    "walks forward half a metre", "walks half a meter forward"}) {
    EXPECT_EQ(seen.count(example), 1u) << example;
  }
  // Not stated: more than 15 % off once rounded (1.2 m would be "one metre"), unmeasured, a
  // curve; nor with a share of 0.
  LocomotionParams curve = walk;
  curve.path = PathShape::kCurve;
  curve.turn_rate = 0.4;
  for (const CaptionedSegment& segment :
       {CaptionedSegment{walk, std::nullopt, 1.2, 3}, CaptionedSegment{walk},
        CaptionedSegment{curve, std::nullopt, 4.0, 8}}) {
    for (int i = 0; i < 100; ++i) {
      const std::string c = CaptionSegment(segment, rng, CaptionPool::kTraining, distances);
      EXPECT_EQ(c.find("met"), std::string::npos) << c;
      EXPECT_EQ(c.find(" steps "), std::string::npos) << c;
    }
  }
  for (int i = 0; i < 100; ++i) {
    const std::string c = CaptionSegment(walked, rng, CaptionPool::kTraining);
    EXPECT_EQ(c.find("met"), std::string::npos) << c;
  }
  // A layered walk states its distance too; the pools stay apart.
  const CaptionedSegment waving{walk, WaveParams{}, 3.1, 5};
  bool layered = false;
  const std::vector<std::string> held_out = HeldOutPhrases();
  for (int i = 0; i < 400; ++i) {
    const std::string c = CaptionSegment(waving, rng, CaptionPool::kTraining, distances);
    layered |= WithoutSubject(c) == "walks forward three metres while waving the right hand";
    for (const std::string& phrase : held_out) {
      EXPECT_FALSE(ContainsPhrase(c, phrase)) << "'" << phrase << "' in: " << c;
    }
    for (const CaptionedSegment& segment : {walked, backed, ran}) {
      const std::string h = CaptionSegment(segment, rng, CaptionPool::kHeldOut, distances);
      bool uses = false;
      for (const std::string& phrase : held_out) uses |= ContainsPhrase(h, phrase);
      EXPECT_TRUE(uses) << h;
    }
  }
  EXPECT_TRUE(layered);
}

TEST(MotionCaptionsTest, TokensAreWordSlashTag) {
  EXPECT_EQ(CaptionTokens("a person walks forward slowly"),
            "a/DET person/NOUN walk/VERB forward/ADV slowly/ADV");
  EXPECT_EQ(CaptionTokens("someone punches twice"), "someone/PRON punch/VERB twice/ADV");
  EXPECT_EQ(CaptionTokens("the person throws six punches, then claps"),
            "the/DET person/NOUN throw/VERB six/NUM punches/NOUN then/ADV clap/VERB");
  std::istringstream words(CaptionTokens("an individual twirls around a full circle"));
  std::string token;
  while (words >> token) EXPECT_NE(token.find('/'), std::string::npos) << token;
}

}  // namespace
}  // namespace kinema::model
