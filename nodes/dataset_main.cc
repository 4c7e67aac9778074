// kinema_dataset: the procedural, captioned motion data set (model/dataset/dataset_writer.h).
//   kinema_dataset generate OUT --count N --seed S [--threads 2] [--families a,b] [...]
//   kinema_dataset stats OUT          what a written data set holds, read back from its files
//   kinema_dataset report [--real F]  realism: generated jumps vs a real clip, gait vs literature
//   kinema_dataset render DIR         one stick-figure PNG per family (docs/dataset/)
//   kinema_dataset families           the registry
//   kinema_dataset lexicon DIR --encoder F   add the WordNet synonym lexicon to a text encoder
#include <cstdio>

#include "model/dataset/dataset_options.h"
#include "model/dataset/dataset_writer.h"
#include "model/dataset/families.h"
#include "model/dataset/realism_report.h"
#include "model/dataset/stick_figure.h"
#include "model/training/caption_lexicon.h"
#include "msgs/runtime/program.h"

int main(int argc, char** argv) {
  using namespace kinema::model;  // NOLINT: a main
  CLI::App app("Procedural, captioned motion data set in the HumanML3D-272 layout.");
  app.require_subcommand(1);
  app.footer(
      "Exit status: 0 success, 1 failure, 2 bad command line. "
      "'kinema_dataset SUBCOMMAND --help' describes each subcommand.");
  DatasetConfig config;
  std::string out;
  CLI::App* generate = app.add_subcommand("generate", "write N clips to a folder");
  generate->add_option("out", out, "output folder")->required();
  generate->footer(
      "The layout: model/dataset/dataset_writer.h. A data set already in OUT is "
      "replaced; any other non-empty OUT is refused. One seed and options give "
      "byte-identical files for any --threads.");
  AddDatasetOptions(*generate, config);
  int64_t max_clips = 500;
  CLI::App* stats = app.add_subcommand("stats", "summarise a written data set");
  stats->add_option("out", out, "data set folder")->required()->check(CLI::ExistingDirectory);
  stats->add_option("--max-clips", max_clips, "motions to decode for the checks (default 500)")
      ->check(CLI::Range(int64_t{0}, int64_t{10'000'000}));
  RealismConfig realism;
  CLI::App* report = app.add_subcommand("report", "realism report (Markdown on stdout)");
  report->add_option("--real", realism.real_clip, "real 272-dim clip, 60 fps")
      ->check(CLI::ExistingFile);
  report->add_option("--jump-clips", realism.jump_clips, "generated jump clips (default 400)")
      ->check(CLI::Range(1, 100'000));
  report->add_option("--gait-clips", realism.gait_clips, "generated walks per pace (default 150)")
      ->check(CLI::Range(1, 100'000));
  report->add_option("--seed", realism.seed, "seed (default 1)");
  int panels = 8;
  CLI::App* render = app.add_subcommand("render", "one stick-figure PNG per family");
  render->add_option("out", out, "folder for the PNGs")->required()->check(CLI::ExistingDirectory);
  render->add_option("--families", config.clips.families, "only these families")->delimiter(',');
  render->add_option("--seed", config.seed, "seed (default 1)");
  render->add_option("--panels", panels, "frames per picture (default 8)")
      ->check(CLI::Range(1, 32));
  app.add_subcommand("families", "list the motion families");
  CaptionLexiconOptions lexicon;
  CLI::App* lexicon_cmd = app.add_subcommand(
      "lexicon", "add the WordNet synonym lexicon of the training captions to a text encoder");
  lexicon_cmd->add_option("dataset", lexicon.dataset, "data set folder (its train captions)")
      ->required()
      ->check(CLI::ExistingDirectory);
  lexicon_cmd->add_option("--encoder", lexicon.encoder, "hashing text encoder JSON")
      ->required()
      ->check(CLI::ExistingFile);
  lexicon_cmd->add_option("--out", lexicon.out, "where to write it (default: --encoder)");
  lexicon_cmd->add_flag("--read-prompts", lexicon.read_prompts,
                        "also switch on the prompt reader (for a model trained on this data "
                        "set's captions; model/README.md, \"Text encoders\")");
  lexicon_cmd->add_option("--wordnet", lexicon.wordnet_dir, "WordNet dict folder")
      ->check(CLI::ExistingDirectory);
  return kinema::msgs::RunProgram("kinema_dataset", app, argc, argv, [&] {
    if (generate->parsed()) {
      std::printf(
          "%s\n",
          FormatDatasetSummary(out, WriteDataset(out, config, ProgressPrinter(stderr))).c_str());
    } else if (stats->parsed()) {
      std::printf("%s", FormatDatasetStats(MeasureDatasetFiles(out, max_clips)).c_str());
    } else if (report->parsed()) {
      std::printf("%s", FormatRealismReport(BuildRealismReport(realism)).c_str());
    } else if (render->parsed()) {
      for (const std::string& path :
           RenderFamilyPictures(out, config.seed, config.clips.families, panels)) {
        std::printf("%s\n", path.c_str());
      }
    } else if (lexicon_cmd->parsed()) {
      std::printf("%s", AddCaptionLexicon(lexicon).c_str());
    } else {
      for (const MotionFamily& f : MotionFamilies()) {
        std::printf("%-14s %s\n", std::string(f.name).c_str(), std::string(f.summary).c_str());
      }
    }
    return 0;
  });
}
