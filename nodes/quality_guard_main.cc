// kinema_quality_guard: measures what each fast sampling preset gives up against the exact
// mode on a trained model (model/evaluation/quality_guard.h), and writes DIR/quality_guard.json and
// DIR/quality_guard.md.
//   kinema_quality_guard --model assets/models/default/model.yaml --out DIR [--presets ...]
// Exit status 0 when the report is written, 1 on failure, 2 on a bad command line or model
// config.
#include <cstdio>
#include <exception>
#include <string>

#include "model/evaluation/evaluation.h"
#include "model/evaluation/quality_guard.h"
#include "model/evaluation/report.h"
#include "model/model_config.h"
#include "msgs/runtime/program.h"

int main(int argc, char** argv) {
  using namespace kinema::model;
  CLI::App app(
      "Quality guard of the sampling presets: prompt following, Frechet distance to the exact "
      "mode's motions, per-latent deviation under identical noise, and speed.");
  app.footer(
      "Exit status: 0 report written, 1 failure, 2 bad command line or model config. Progress on "
      "stderr.");
  std::string model_path, out;
  QualityGuardOptions options;
  app.add_option("--model", model_path,
                 "trained model config (e.g. assets/models/default/model.yaml)")
      ->required()
      ->check(CLI::ExistingFile);
  app.add_option("--out", out, "folder for quality_guard.json and quality_guard.md")->required();
  app.add_option("--presets", options.presets, "presets to measure (default: all but exact)");
  app.add_option("--captions", options.captions_per_family, "held-out captions per family")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  app.add_option("--seeds", options.seeds_per_caption, "seeds per caption")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  app.add_option("--max-latents", options.max_latents, "latents per generation")
      ->capture_default_str()
      ->check(CLI::Range(2, 1000));
  app.add_option("--deviation-prompts", options.deviation_prompts,
                 "(prompt, seed) pairs of the deviation measure")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  app.add_option("--speed-threads", options.speed_threads, "LibTorch threads of the speed runs")
      ->capture_default_str()
      ->check(CLI::Range(1, 256));
  app.add_option("--threads", options.threads, "worker threads of the generations")
      ->capture_default_str()
      ->check(CLI::Range(1, 256));
  app.add_option("--seed", options.seed, "seed of captions and sampling")->capture_default_str();
  return kinema::msgs::RunProgram("kinema_quality_guard", app, argc, argv, [&] {
    const QualityGuardReport report = RunQualityGuard(
        LoadModelBundle(model_path), model_path, options, [](const std::string& line) {
          std::fprintf(stderr, "[quality-guard] %s\n", line.c_str());
        });
    WriteReportFile(out + "/quality_guard.json", QualityGuardJson(report));
    WriteReportFile(out + "/quality_guard.md", QualityGuardMarkdown(report));
    std::printf("%s", QualityGuardMarkdown(report).c_str());
    return 0;
  });
}
