// Where the AR trainer's sequences lie on a caption's latents (model/training/training_data.h).
#include <gtest/gtest.h>

#include <random>

#include "model/training/training_data.h"

namespace kinema::model {
namespace {

TEST(TrainingWindowTest, AFirstCaptionsWindowStaysInsideItsSpan) {
  std::mt19937_64 rng(7);
  for (int k = 0; k < 2000; ++k) {
    const TrainingWindow w = ChooseTrainingWindow(0, 30, 40, 1.0, 0.0, rng);
    EXPECT_EQ(w.start, 0);
    EXPECT_EQ(w.count, 30);
    EXPECT_EQ(w.first_target, 0);
    const TrainingWindow cut = ChooseTrainingWindow(0, 60, 40, 1.0, 0.0, rng);
    EXPECT_GE(cut.start, 0);
    EXPECT_LE(cut.start + cut.count, 60);
    EXPECT_EQ(cut.count, 40);
  }
}

TEST(TrainingWindowTest, ALaterCaptionsWindowsStartInTheMotionBeforeItAtTheGivenShare) {
  std::mt19937_64 rng(11);
  int with_context = 0, longest_context = 0;
  const int trials = 4000;
  for (int k = 0; k < trials; ++k) {
    const TrainingWindow w = ChooseTrainingWindow(25, 50, 40, 0.5, 0.0, rng);
    EXPECT_EQ(w.first_target, 25);
    EXPECT_GE(w.start, 25 - 20) << "at most max_latents / 2 latents of context";
    EXPECT_LE(w.start + w.count, 50);
    EXPECT_LE(w.count, 40);
    if (w.start < 25) {
      ++with_context;
      longest_context = std::max<int>(longest_context, static_cast<int>(25 - w.start));
      EXPECT_EQ(w.count, std::min<int64_t>(50 - w.start, 40)) << "the rest of the span follows";
    }
  }
  EXPECT_NEAR(static_cast<double>(with_context) / trials, 0.5, 0.04);
  EXPECT_EQ(longest_context, 20);
  // Share 0: the trainer as before, every window inside the span.
  for (int k = 0; k < 500; ++k)
    EXPECT_GE(ChooseTrainingWindow(25, 50, 40, 0.0, 0.0, rng).start, 25);
  // Less motion before than max_latents / 2: the context is at most all of it.
  for (int k = 0; k < 500; ++k) EXPECT_GE(ChooseTrainingWindow(3, 20, 40, 1.0, 0.0, rng).start, 0);
}

TEST(TrainingWindowTest, ALongCaptionsWindowEndsWithItAtTheGivenShare) {
  std::mt19937_64 rng(13);
  const int trials = 4000;
  int at_end = 0;
  for (int k = 0; k < trials; ++k) {
    const TrainingWindow w = ChooseTrainingWindow(0, 70, 40, 0.0, 0.5, rng);
    EXPECT_EQ(w.count, 40);
    EXPECT_GE(w.start, 0);
    EXPECT_LE(w.start + w.count, 70);
    at_end += w.start + w.count == 70;
  }
  // Half chosen at the end, plus the uniform windows that land there (1 in 31).
  EXPECT_NEAR(static_cast<double>(at_end) / trials, 0.5 + 0.5 / 31, 0.04);
  // A caption that fits whole is unaffected: its window is all of it, end latent included.
  for (int k = 0; k < 200; ++k) {
    const TrainingWindow w = ChooseTrainingWindow(0, 30, 40, 0.0, 1.0, rng);
    EXPECT_EQ(w.start, 0);
    EXPECT_EQ(w.count, 30);
  }
}

TEST(TrainingWindowTest, TheSameGeneratorStateGivesTheSameWindow) {
  std::mt19937_64 a(5), b(5);
  for (int k = 0; k < 100; ++k) {
    const TrainingWindow x = ChooseTrainingWindow(10, 40, 16, 0.5, 0.5, a);
    const TrainingWindow y = ChooseTrainingWindow(10, 40, 16, 0.5, 0.5, b);
    EXPECT_EQ(x.start, y.start);
    EXPECT_EQ(x.count, y.count);
  }
}

}  // namespace
}  // namespace kinema::model
