#include "model/dataset/dataset_options.h"

#include <stdexcept>
#include <string>
#include <utility>

#include "model/dataset/clip.h"

namespace kinema::model {
namespace {

void AddCaptionOptions(CLI::App& generate, CaptionOptions& captions) {
  generate
      .add_option("--digits", captions.digits_share,
                  "share of the captions that write counts and angles as digits: \"jumps 3 "
                  "times\", \"turns to the left 90 degrees\" (default 0: words)")
      ->check(CLI::Range(0.0, 1.0));
  generate
      .add_option("--distances", captions.distance_share,
                  "share of the straight walk, jog and run captions (forward or backward) that "
                  "state the distance the root travels, \"walks forward three metres\", and for "
                  "walks the steps, \"takes four steps forward\" (default 0)")
      ->check(CLI::Range(0.0, 1.0));
}

void AddClipOptions(CLI::App& generate, ClipSamplerConfig& clips) {
  generate.add_option("--families", clips.families, "only these families (comma list)")
      ->delimiter(',');
  generate.add_option("--min-seconds", clips.min_seconds, "shortest clip (default 2)")
      ->check(CLI::Range(1.4, 10.0));
  generate.add_option("--max-seconds", clips.max_seconds, "longest clip (default 10)")
      ->check(CLI::Range(1.4, 10.0));
  generate
      .add_option("--two-segment", clips.two_segment_fraction,
                  "share of two-segment clips (default 0.35)")
      ->check(CLI::Range(0.0, 1.0));
  generate
      .add_option("--follow-locomotion", clips.follow_locomotion_share,
                  "share of the two-segment clips that are locomotion followed by one of "
                  "--follow-families (default 0: families drawn independently)")
      ->check(CLI::Range(0.0, 1.0));
  generate
      .add_option("--follow-families", clips.follow_locomotion_families,
                  "what follows the locomotion (comma list; default turn_in_place)")
      ->delimiter(',');
  generate
      .add_option("--follow-moving", clips.follow_moving_share,
                  "share of the follow-up turns that begin mid-stride: the locomotion does not "
                  "stop first (default 0: it stops, then turns)")
      ->check(CLI::Range(0.0, 1.0));
  generate
      .add_option("--layered", clips.layered_share,
                  "share of the clips that are one segment moving the legs (walk, jog, run, "
                  "curve, circle, sidestep, turn, spin) with an arm action (wave, raise arms, "
                  "punch, clap, reach) layered over it (default 0)")
      ->check(CLI::Range(0.0, 1.0));
  generate
      .add_option("--three-segment", clips.three_segment_share,
                  "share of the clips (of those not layered) that are three segments in "
                  "sequence, within --max-seconds (default 0)")
      ->check(CLI::Range(0.0, 1.0));
  generate
      .add_option_function<std::vector<std::string>>(
          "--family-weight",
          [&clips](const std::vector<std::string>& items) {
            for (const std::string& item : items)
              clips.family_weights.insert(ParseFamilyWeight(item));
          },
          "NAME=FACTOR: draw a family FACTOR times as often as the registry's weight (comma "
          "list, e.g. turn_in_place=2.5,spin=2; default 1 for every family)")
      ->delimiter(',')
      ->check(
          [](const std::string& item) -> std::string {
            try {
              ParseFamilyWeight(item);
              return "";
            } catch (const std::invalid_argument& e) {
              return e.what();
            }
          },
          "NAME=FACTOR");
}

}  // namespace

void AddDatasetOptions(CLI::App& generate, DatasetConfig& config) {
  generate.add_option("--count,-n", config.count, "clips (default 1000)")
      ->check(CLI::Range(int64_t{1}, int64_t{10'000'000}));
  generate.add_option("--seed,-s", config.seed, "seed (default 1)");
  generate.add_option("--threads,-j", config.threads, "worker threads (default 2)")
      ->check(CLI::Range(1, 256));
  AddClipOptions(generate, config.clips);
  AddCaptionOptions(generate, config.captions);
}

}  // namespace kinema::model
