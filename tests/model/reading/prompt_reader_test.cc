// The prompt reader: what typed prompts are read as, and the captions written for them.
#include "model/reading/prompt_reader.h"

#include <gtest/gtest.h>

#include <set>
#include <string>
#include <vector>

#include "model/dataset/captions.h"
#include "model/dataset/families.h"
#include "model/reading/canonical_caption.h"
#include "model/reading/prompt_tokens.h"

namespace kinema::model {
namespace {

// The captions of the parts, in order.
std::vector<std::string> Captions(const std::string& prompt) {
  std::vector<std::string> out;
  for (const ReadPart& part : ReadPrompt(prompt).parts) out.push_back(CanonicalCaption(part));
  return out;
}

std::string Only(const std::string& prompt) {
  const std::vector<std::string> captions = Captions(prompt);
  return captions.size() == 1 ? captions.front() : "(" + std::to_string(captions.size()) + ")";
}

TEST(PromptTokensTest, ReadsNumbersAndUnits) {
  const auto tokens = TokenizePrompt("Turn 135° then walk 2.5 m, a hundred and eighty degrees");
  std::vector<PromptToken> expected = {
      {TokenKind::kWord, "turn", 0, {}},   {TokenKind::kAngle, "", 135, {}},
      {TokenKind::kWord, "then", 0, {}},   {TokenKind::kWord, "walk", 0, {}},
      {TokenKind::kDistance, "", 2.5, {}}, {TokenKind::kBreak, "", 0, {}},
      {TokenKind::kAngle, "", 180, {}}};
  EXPECT_EQ(tokens, expected);
  EXPECT_EQ(TokenizePrompt("ten feet")[0].value, 10 * 0.3048);
  EXPECT_EQ(TokenizePrompt("forty-five degrees")[0].value, 45);
  EXPECT_EQ(TokenizePrompt("one and a half turns")[0].value, 540);
  EXPECT_EQ(TokenizePrompt("half a turn")[0].value, 180);
  EXPECT_EQ(TokenizePrompt("a quarter turn")[0].value, 90);
  EXPECT_EQ(TokenizePrompt("twice")[0].kind, TokenKind::kCount);
  const auto steps = TokenizePrompt("a couple of steps");
  ASSERT_EQ(steps.size(), 2u);
  EXPECT_EQ(steps[0].kind, TokenKind::kCount);
  EXPECT_EQ(steps[0].value, 2);
  EXPECT_EQ(steps[0].text, "step");
  EXPECT_EQ(TokenizePrompt("3m")[0].kind, TokenKind::kDistance);
  EXPECT_EQ(TokenizePrompt("90deg")[0].value, 90);
}

TEST(PromptTokensTest, AnyBytesAreTokens) {
  EXPECT_TRUE(TokenizePrompt("").empty());
  EXPECT_TRUE(TokenizePrompt(",,, ;;").empty());
  std::string bytes;
  for (int c = 0; c < 256; ++c) bytes.push_back(static_cast<char>(c));
  EXPECT_NO_THROW(TokenizePrompt(bytes));
  EXPECT_NO_THROW(ReadPrompt(bytes));
  EXPECT_NO_THROW(ReadPrompt("1.2.3.4 999999999999999999999999 degrees 0.0.0"));
}

TEST(PromptReaderTest, ReadsEachKindWithOtherWords) {
  EXPECT_EQ(Only("the robot strolls ahead"), "a person walks forward slowly");
  EXPECT_EQ(Only("he hurries forward"), "a person walks forward quickly");
  EXPECT_EQ(Only("She is walking forwards at a slow pace."), "a person walks forward slowly");
  EXPECT_EQ(Only("retreat a little"), "a person walks backward slowly");
  EXPECT_EQ(Only("the man backs away"), "a person walks backward slowly");
  EXPECT_EQ(Only("sprint"), "a person runs forward");
  EXPECT_EQ(Only("trot along"), "a person jogs forward");
  EXPECT_EQ(Only("slide over to the right"), "a person takes two steps to the right");
  EXPECT_EQ(Only("step to the left three times"), "a person takes three steps to the left");
  EXPECT_EQ(Only("pivot right"), "a person turns to the right ninety degrees");
  EXPECT_EQ(Only("rotate to the left by 45 degrees"),
            "a person turns to the left forty-five degrees");
  EXPECT_EQ(Only("face the opposite direction"), "a person turns around");
  EXPECT_EQ(Only("do an about-face"), "a person turns around");
  EXPECT_EQ(Only("twirl counter clockwise"),
            "a person spins around counter-clockwise one full turn");
  EXPECT_EQ(Only("make two full turns to the right"),
            "a person spins around clockwise two full turns");
  EXPECT_EQ(Only("go round in a circle"), "a person walks in a circle");
  EXPECT_EQ(Only("veer left"), "a person walks in a curve to the left");
  EXPECT_EQ(Only("bounce up and down four times"), "a person jumps in place four times");
  EXPECT_EQ(Only("leap ahead"), "a person jumps forward");
  EXPECT_EQ(Only("hop backwards twice"), "a person jumps backward twice");
  EXPECT_EQ(Only("jump sideways to the right"), "a person jumps to the right");
  EXPECT_EQ(Only("do 3 squats"), "a person squats three times");
  EXPECT_EQ(Only("kneel down low"), "a person crouches down");
  EXPECT_EQ(Only("say hello with the left hand"), "a person waves with the left hand");
  EXPECT_EQ(Only("wave both arms"), "a person waves with both hands");
  EXPECT_EQ(Only("hands up!"), "a person raises both arms above the head");
  EXPECT_EQ(Only("lift one arm"), "a person raises the right arm above the head");
  EXPECT_EQ(Only("hold the left arm out to the side"), "a person raises the left arm to the side");
  EXPECT_EQ(Only("stretch upward with the right hand"),
            "a person reaches forward and up with the right hand");
  EXPECT_EQ(Only("kick with the left foot"), "a person kicks with the left leg");
  EXPECT_EQ(Only("jab twice with the left fist"),
            "a person punches forward with the left hand twice");
  EXPECT_EQ(Only("applaud"), "a person claps the hands four times");
  EXPECT_EQ(Only("wait"), "a person stands still");
  EXPECT_EQ(Only("make a u-turn"), "a person turns around");
  EXPECT_EQ(Only("one complete 360 degree rotation"), "a person spins around one full turn");
  EXPECT_EQ(Only("spread the arms out wide"), "a person raises both arms to the side");
  EXPECT_EQ(Only("hop on one foot"), "a person jumps in place");  // a stance, not a length
  EXPECT_EQ(Only("do a 180"), "a person turns around");
  EXPECT_EQ(Only("a few deep knee bends"), "a person squats three times");
  EXPECT_EQ(Only("hustle on"), "a person walks forward quickly");
  EXPECT_EQ(Only("reverse a bit"), "a person walks backward slowly");
  EXPECT_EQ(Only("throw a left hook"), "a person punches forward with the left hand");
  EXPECT_EQ(Only("raise your hand"), "a person raises the right arm above the head");
  EXPECT_EQ(Only("raise your hands"), "a person raises both arms above the head");
  EXPECT_EQ(Only("do nothing for a while"), "a person stands still");
  EXPECT_EQ(Only("squat down low and hold the position"), "a person crouches down");
  // A clause of another verb keeps its words: no circle from "look around".
  EXPECT_EQ(Only("walk forward then stop and look around"), "a person walks forward");
}

TEST(PromptReaderTest, ReadsTyposOneEditAway) {
  EXPECT_EQ(Only("walkin forward"), "a person walks forward");
  EXPECT_EQ(Only("jupms up"), "a person jumps in place");
  EXPECT_EQ(Only("walk backwrds"), "a person walks backward slowly");
  EXPECT_EQ(Only("turn aroud"), "a person turns around");
}

TEST(PromptReaderTest, ReadsSequencesInTheirOrder) {
  EXPECT_EQ(Captions("walk forward, then turn right"),
            (std::vector<std::string>{"a person walks forward",
                                      "a person turns to the right ninety degrees"}));
  EXPECT_EQ(Captions("after two jumps she crouches"),
            (std::vector<std::string>{"a person jumps in place twice", "a person crouches down"}));
  EXPECT_EQ(Captions("he claps after kicking with the right leg"),
            (std::vector<std::string>{"a person kicks with the right leg",
                                      "a person claps the hands four times"}));
  EXPECT_EQ(Captions("before turning left, wave"),
            (std::vector<std::string>{"a person waves with the right hand",
                                      "a person turns to the left ninety degrees"}));
  EXPECT_EQ(Captions("jog. stop. squat once."),
            (std::vector<std::string>{"a person jogs forward", "a person squats once"}));
  EXPECT_EQ(Captions("crouch down and stand back up, then run"),
            (std::vector<std::string>{"a person crouches down", "a person runs forward"}));
  // "after" a quantity is a time, not an order; the quantity is the walk's.
  const PromptReading after = ReadPrompt("start walking, and after five metres turn right");
  ASSERT_EQ(after.parts.size(), 2u);
  EXPECT_EQ(after.parts[0].action.kind, MotionKind::kWalk);
  EXPECT_EQ(after.parts[0].action.distance_m, 5.0);
  EXPECT_EQ(after.parts[1].action.kind, MotionKind::kTurn);
  EXPECT_EQ(Captions("a b c walk, jump, turn left, wave, clap").size(),
            static_cast<size_t>(kMaxReadParts));
}

TEST(PromptReaderTest, ReadsArmActionsDuringWalksAndTurns) {
  EXPECT_EQ(Only("walk ahead while waving the right hand"),
            "a person walks forward while waving the right hand");
  EXPECT_EQ(Only("while jogging, lift both arms"), "a person jogs forward while raising both arms");
  EXPECT_EQ(Only("march on with both arms raised"),
            "a person walks forward while raising both arms");
  EXPECT_EQ(Only("turn left and wave"),
            "a person turns to the left ninety degrees while waving the right hand");
  EXPECT_EQ(Only("clap while walking backwards"),
            "a person walks backward slowly while clapping the hands");
  EXPECT_EQ(Only("walk forward as you turn right"), "a person walks in a curve to the right");
  EXPECT_EQ(Only("walking ahead, she waves her right hand"),
            "a person walks forward while waving the right hand");
  EXPECT_EQ(Only("with both arms raised, he marches on"),
            "a person walks forward while raising both arms");
  // Legs and legs cannot be layered: one after the other.
  EXPECT_EQ(Captions("jump and kick").size(), 2u);
}

TEST(PromptReaderTest, LeavesOutWhatItDoesNotKnow) {
  EXPECT_FALSE(ReadPrompt("a person dances the salsa").understood());
  EXPECT_FALSE(ReadPrompt("plays the guitar").understood());
  EXPECT_FALSE(ReadPrompt("a person moves").understood());  // a generic verb names no motion
  EXPECT_FALSE(ReadPrompt("").understood());
  const PromptReading reading = ReadPrompt("she reaches up to grab a cup from the shelf");
  ASSERT_TRUE(reading.understood());
  const std::set<std::string> used(reading.used_words.begin(), reading.used_words.end());
  EXPECT_TRUE(used.count("reaches"));
  EXPECT_TRUE(used.count("up"));
  EXPECT_FALSE(used.count("shelf"));
  EXPECT_FALSE(used.count("cup"));
  // Negated and compared motions are not asked for.
  EXPECT_EQ(Only("walk on without stopping"), "a person walks forward");
  EXPECT_EQ(Only("crouch as if hiding from someone running"), "a person crouches down");
}

// For a model trained with distance captions, straight walks, jogs and runs say how far they go
// as the data set does (whole metres, half metres below 3 m; steps for walks).
TEST(CanonicalCaptionTest, DistancesAsTheDataSetStatesThem) {
  CanonicalCaptionOptions distances;
  distances.distances = true;
  const auto caption = [&](const std::string& prompt) {
    const PromptReading reading = ReadPrompt(prompt);
    return reading.parts.size() == 1 ? CanonicalCaption(reading.parts[0], distances) : "";
  };
  EXPECT_EQ(caption("walk 3 metres"), "a person walks forward three metres");
  EXPECT_EQ(caption("walk forward 1.4 m"), "a person walks forward one and a half metres");
  EXPECT_EQ(caption("back up ten feet"), "a person walks backward three metres");
  EXPECT_EQ(caption("take four steps back"), "a person takes four steps backward");
  EXPECT_EQ(caption("jog 20 meters"), "a person jogs forward 20 metres");
  EXPECT_EQ(caption("walk half a metre"), "a person walks forward half a metre");
  // Without the option, or without a distance, the plain captions.
  EXPECT_EQ(caption("walk"), "a person walks forward");
  EXPECT_EQ(CanonicalCaption(ReadPrompt("walk 3 metres").parts[0]), "a person walks forward");
}

// Every caption the reader writes is one the data set's training grammar writes: the model saw
// it (with other subjects) while learning.
TEST(CanonicalCaptionTest, EveryCaptionIsATrainingCaption) {
  std::set<std::string> training;
  const std::vector<MotionFamily> families = MotionFamilies();
  Rng rng(7);
  for (int round = 0; round < 4000; ++round) {
    for (const MotionFamily& family : families) {
      const MotionParams params = family.sample(rng, SegmentBudget{});
      for (int k = 0; k < 4; ++k)
        training.insert(DescribeSegment(params, rng, CaptionPool::kTraining));
    }
  }
  std::vector<std::string> prompts = {"walk",
                                      "walk slowly",
                                      "walk fast",
                                      "walk backward",
                                      "walk backward slowly",
                                      "jog",
                                      "run",
                                      "walk sideways to the left",
                                      "walk sideways to the right",
                                      "step left",
                                      "step right twice",
                                      "take a step to the right",
                                      "turn left",
                                      "turn right 45 degrees",
                                      "turn left 135 degrees",
                                      "turn around",
                                      "turn around to the right",
                                      "spin",
                                      "spin clockwise",
                                      "spin left twice",
                                      "spin half a turn",
                                      "spin one and a half turns",
                                      "curve left",
                                      "curve right",
                                      "circle",
                                      "circle left",
                                      "circle right",
                                      "jump",
                                      "jump twice",
                                      "jump three times",
                                      "jump forward",
                                      "jump back twice",
                                      "jump left",
                                      "jump right",
                                      "squat",
                                      "squat once",
                                      "squat four times",
                                      "crouch",
                                      "wave",
                                      "wave left",
                                      "wave both",
                                      "raise both arms",
                                      "raise the left arm",
                                      "raise both arms forward",
                                      "raise the right arm to the side",
                                      "raise both arms twice",
                                      "reach",
                                      "reach up",
                                      "reach down with the left hand",
                                      "reach with both hands",
                                      "kick",
                                      "kick left three times",
                                      "punch",
                                      "punch left twice",
                                      "punch with both fists",
                                      "clap",
                                      "clap three times",
                                      "stand"};
  for (const std::string& prompt : prompts) {
    const PromptReading reading = ReadPrompt(prompt);
    ASSERT_EQ(reading.parts.size(), 1u) << prompt;
    const std::string caption = CanonicalCaption(reading.parts.front());
    ASSERT_EQ(caption.rfind("a person ", 0), 0u) << caption;
    EXPECT_TRUE(training.count(caption.substr(9))) << prompt << " -> " << caption;
  }
}

}  // namespace
}  // namespace kinema::model
