// kinema_evaluate: measures a trained MotionStreamer against the default model's targets
// (model/evaluation/evaluation.h) and writes DIR/evaluation.json (every run) and DIR/evaluation.md
// (the tables).
//   kinema_evaluate --model assets/models/default/model.yaml --dataset D --out DIR
//                   [--real-clip ../shared/data/clip_000000_272.npy]...
//                   [--heldout model/evaluation/heldout/prompts.tsv [--heldout-only]]
// Exit status 0 when the report is written, 1 on failure, 2 on a bad command line or model
// config.
#include <cstdio>
#include <exception>
#include <string>

#include "model/evaluation/demo_evaluation.h"
#include "model/evaluation/evaluation.h"
#include "model/evaluation/heldout_evaluation.h"
#include "model/evaluation/heldout_report.h"
#include "model/evaluation/report.h"
#include "model/model_config.h"
#include "model/torch/motionstreamer.h"
#include "msgs/runtime/program.h"

int main(int argc, char** argv) {
  using namespace kinema::model;
  CLI::App app(
      "Evaluate a trained MotionStreamer: TAE MPJPE, prompt following on held-out "
      "phrasings, continuation, stop rate, foot sliding, speed.");
  app.footer(
      "Exit status: 0 report written, 1 failure, 2 bad command line or model config. Progress on "
      "stderr.");
  std::string model_path, out;
  EvaluationOptions options;
  app.add_option("--model", model_path, "model config (e.g. assets/models/default/model.yaml)")
      ->required()
      ->check(CLI::ExistingFile);
  app.add_option("--dataset", options.dataset,
                 "kinema_dataset folder (test split, training walks); required unless "
                 "--heldout-only")
      ->check(CLI::ExistingDirectory);
  app.add_option("--out", out, "folder for evaluation.json and evaluation.md")->required();
  HeldOutOptions heldout;
  bool heldout_only = false;
  app.add_option("--heldout", heldout.prompts,
                 "also run this held-out prompt set (e.g. model/evaluation/heldout/prompts.tsv) "
                 "into heldout.json and heldout.md")
      ->check(CLI::ExistingFile);
  app.add_option("--heldout-seeds", heldout.seeds, "seeds per held-out prompt (default 5)")
      ->check(CLI::PositiveNumber);
  app.add_flag("--heldout-only", heldout_only, "run only the held-out prompts")->needs("--heldout");
  int demo_seeds = 10;
  app.add_option("--demo-seeds", demo_seeds,
                 "seeds of the README demo's two prompts, run with --heldout into demo.json and "
                 "demo.md (default 10; 0: not run)")
      ->check(CLI::NonNegativeNumber);
  app.callback([&] {
    if (!heldout_only && options.dataset.empty()) {
      throw CLI::RequiredError("--dataset (or --heldout-only)");
    }
  });
  app.add_option("--real-clip", options.real_clips, "real .npy [T, 272] clip at 30 fps (repeat)")
      ->check(CLI::ExistingFile);
  app.add_option("--real-clip-fps", options.real_clip_fps,
                 "frame rate of the real clips (default 60, as ../shared/data's)")
      ->check(CLI::PositiveNumber);
  app.add_option("--real-clip-from", options.real_clip_from,
                 "measure the TAE on each real clip from this fraction on (the part a tuned "
                 "decoder did not see; default 0: all of it)")
      ->check(CLI::Range(0.0, 0.99));
  app.add_option("--max-latents", options.max_latents,
                 "cut each generation after N latents (default: the block size - 1)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--tae-clips", options.tae_clips, "held-out clips for the TAE (default 200)")
      ->check(CLI::PositiveNumber);
  app.add_option("--captions", options.captions_per_family,
                 "held-out captions per family (default 20)")
      ->check(CLI::PositiveNumber);
  app.add_option("--seeds", options.seeds_per_caption, "seeds per caption (default 5)")
      ->check(CLI::PositiveNumber);
  app.add_option("--continuation", options.continuation_streams, "two-prompt streams (default 10)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--speed-latents", options.speed_latents, "latents per speed run (default 60)")
      ->check(CLI::PositiveNumber);
  app.add_option("--speed-threads", options.speed_threads, "thread counts to time (default 1 2)")
      ->check(CLI::Range(1, 256));
  app.add_option("--threads", options.threads, "worker threads (default 2)")
      ->check(CLI::Range(1, 256));
  app.add_option("--seed", options.seed, "seed of captions and sampling (default 1)");
  return kinema::msgs::RunProgram("kinema_evaluate", app, argc, argv, [&] {
    LoadOptions load;
    load.intra_op_threads = options.threads;
    const std::unique_ptr<MotionStreamer> model =
        MotionStreamer::Load(LoadModelBundle(model_path), load);
    const auto say = [](const std::string& line) {
      std::fprintf(stderr, "[evaluate] %s\n", line.c_str());
    };
    if (!heldout.prompts.empty()) {
      heldout.threads = options.threads;
      heldout.max_latents = options.max_latents;
      heldout.seed = options.seed;
      const std::vector<HeldOutPromptResult> results = EvaluateHeldOutPrompts(*model, heldout, say);
      WriteReportFile(out + "/heldout.json", HeldOutReportJson(results, heldout));
      const std::string markdown = HeldOutReportMarkdown(results, heldout);
      WriteReportFile(out + "/heldout.md", markdown);
      std::fputs(markdown.c_str(), stdout);
      if (demo_seeds > 0) {
        const std::vector<DemoTrial> demo =
            EvaluateDemo(*model, demo_seeds, options.seed, options.threads, say);
        WriteReportFile(out + "/demo.json", DemoReportJson(demo));
        const std::string demo_markdown = DemoReportMarkdown(demo);
        WriteReportFile(out + "/demo.md", demo_markdown);
        std::fputs(("\n" + demo_markdown).c_str(), stdout);
      }
      if (heldout_only) return 0;
    }
    const EvaluationReport report = EvaluateModel(*model, model_path, options, say);
    WriteReportFile(out + "/evaluation.json", EvaluationReportJson(report));
    const std::string markdown = EvaluationReportMarkdown(report);
    WriteReportFile(out + "/evaluation.md", markdown);
    std::fputs(markdown.c_str(), stdout);
    return 0;
  });
}
