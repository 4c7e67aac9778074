// kinema_dataset: the procedural, captioned motion data set (model/dataset/dataset_writer.h).
//   kinema_dataset generate OUT --count N --seed S [--threads 2] [--families a,b]
//                           [--family-weight turn_in_place=2.5] [...]
//   kinema_dataset stats OUT          what a written data set holds, read back from its files
//   kinema_dataset report [--real F]  realism: generated jumps vs a real clip, gait vs literature
//   kinema_dataset render DIR         one stick-figure PNG per family (docs/dataset/)
//   kinema_dataset families           the registry
//   kinema_dataset lexicon DIR --encoder F   add the WordNet synonym lexicon to a text encoder
// Exit status 0 on success, 1 on failure, 2 on a bad command line.
#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdio>
#include <exception>
#include <fstream>
#include <string>
#include <vector>

#include "model/dataset/dataset_writer.h"
#include "model/dataset/realism_report.h"
#include "model/dataset/stick_figure.h"
#include "model/text/synonym_lexicon.h"
#include "model/training/training_data.h"

namespace {

// "NAME=FACTOR" -> name and factor; "" when it parses with FACTOR > 0, else what is wrong.
std::string ParseFamilyWeight(const std::string& item, std::string* name, double* factor) {
  const size_t eq = item.find('=');
  if (eq == std::string::npos || eq == 0) return "expected NAME=FACTOR, got '" + item + "'";
  *name = item.substr(0, eq);
  try {
    size_t used = 0;
    *factor = std::stod(item.substr(eq + 1), &used);
    if (used == item.size() - eq - 1 && *factor > 0.0 && std::isfinite(*factor)) return "";
  } catch (const std::exception&) {
  }
  return "expected a factor > 0 after '=' in '" + item + "'";
}

}  // namespace

int main(int argc, char** argv) {
  using namespace kinema::model;
  CLI::App app("Procedural, captioned motion data set in the HumanML3D-272 layout.");
  app.require_subcommand(1);
  app.footer(
      "Exit status: 0 success, 1 failure (message on stderr), 2 bad command line.\n"
      "'kinema_dataset SUBCOMMAND --help' describes each subcommand.");
  DatasetConfig config;
  std::string out;
  int64_t max_clips = 500;
  RealismConfig realism;
  int panels = 8;
  CLI::App* generate = app.add_subcommand("generate", "write N clips to a folder");
  generate->add_option("out", out, "output folder")->required();
  generate->footer(
      "HumanML3D-272 layout (model/dataset/dataset_writer.h): motions/, texts/, "
      "train/val/test.txt,\n"
      "mean.npy, std.npy, dataset.json. A data set already in OUT is replaced; any other\n"
      "non-empty OUT is refused. The same seed and options give byte-identical files for any\n"
      "--threads. Progress on stderr, the summary on stdout.");
  generate->add_option("--count,-n", config.count, "clips (default 1000)")
      ->check(CLI::Range(int64_t{1}, int64_t{10'000'000}));
  generate->add_option("--seed,-s", config.seed, "seed (default 1)");
  generate->add_option("--threads,-j", config.threads, "worker threads (default 2)")
      ->check(CLI::Range(1, 256));
  generate->add_option("--families", config.clips.families, "only these families (comma list)")
      ->delimiter(',');
  generate->add_option("--min-seconds", config.clips.min_seconds, "shortest clip (default 2)")
      ->check(CLI::Range(1.4, 10.0));
  generate->add_option("--max-seconds", config.clips.max_seconds, "longest clip (default 10)")
      ->check(CLI::Range(1.4, 10.0));
  generate
      ->add_option("--two-segment", config.clips.two_segment_fraction,
                   "share of two-segment clips (default 0.35)")
      ->check(CLI::Range(0.0, 1.0));
  generate
      ->add_option("--follow-locomotion", config.clips.follow_locomotion_share,
                   "share of the two-segment clips that are locomotion followed by one of "
                   "--follow-families (default 0: families drawn independently)")
      ->check(CLI::Range(0.0, 1.0));
  generate
      ->add_option("--follow-families", config.clips.follow_locomotion_families,
                   "what follows the locomotion (comma list; default turn_in_place)")
      ->delimiter(',');
  std::vector<std::string> family_weights;
  generate
      ->add_option("--family-weight", family_weights,
                   "NAME=FACTOR: draw a family FACTOR times as often as the registry's weight "
                   "(comma list, e.g. turn_in_place=2.5,spin=2; default 1 for every family)")
      ->delimiter(',')
      ->check(
          [](const std::string& item) {
            std::string name;
            double factor = 0.0;
            return ParseFamilyWeight(item, &name, &factor);
          },
          "NAME=FACTOR");
  generate
      ->add_option("--follow-moving", config.clips.follow_moving_share,
                   "share of the follow-up turns that begin mid-stride: the locomotion does not "
                   "stop first (default 0: it stops, then turns)")
      ->check(CLI::Range(0.0, 1.0));
  CLI::App* stats = app.add_subcommand("stats", "summarise a written data set");
  stats->add_option("out", out, "data set folder")->required()->check(CLI::ExistingDirectory);
  stats->add_option("--max-clips", max_clips, "motions to decode for the checks (default 500)")
      ->check(CLI::Range(int64_t{0}, int64_t{10'000'000}));
  CLI::App* report = app.add_subcommand("report", "realism report (Markdown on stdout)");
  report->add_option("--real", realism.real_clip, "real 272-dim clip, 60 fps (default: none)")
      ->check(CLI::ExistingFile);
  report->add_option("--jump-clips", realism.jump_clips, "generated jump clips (default 400)")
      ->check(CLI::Range(1, 100'000));
  report->add_option("--gait-clips", realism.gait_clips, "generated walks per pace (default 150)")
      ->check(CLI::Range(1, 100'000));
  report->add_option("--seed", realism.seed, "seed (default 1)");
  CLI::App* render = app.add_subcommand("render", "one stick-figure PNG per family");
  render->add_option("out", out, "folder for the PNGs")->required()->check(CLI::ExistingDirectory);
  render->add_option("--families", config.clips.families, "only these families")->delimiter(',');
  render->add_option("--seed", config.seed, "seed (default 1)");
  render->add_option("--panels", panels, "frames per picture (default 8)")
      ->check(CLI::Range(1, 32));
  app.add_subcommand("families", "list the motion families");
  std::string encoder_path, encoder_out, wordnet_dir;
  CLI::App* lexicon = app.add_subcommand(
      "lexicon", "add the WordNet synonym lexicon of the training captions to a text encoder");
  lexicon->add_option("dataset", out, "data set folder (its train split's captions)")
      ->required()
      ->check(CLI::ExistingDirectory);
  lexicon->add_option("--encoder", encoder_path, "hashing text encoder JSON (text_encoder.json)")
      ->required()
      ->check(CLI::ExistingFile);
  lexicon->add_option("--out", encoder_out, "where to write it (default: --encoder, in place)");
  lexicon->add_option("--wordnet", wordnet_dir, "WordNet dict folder (default /usr/share/wordnet)")
      ->check(CLI::ExistingDirectory);
  lexicon->footer(
      "Maps words no training caption uses to training words by WordNet synonyms and hyponyms\n"
      "(model/text/synonym_lexicon.h); training captions encode exactly as before, so a trained\n"
      "model keeps working. Prints how many of the data set's held-out caption words it maps.");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  try {
    if (generate->parsed()) {
      // Each item passed the option's check; an unknown NAME is refused by the sampler, with
      // the valid names.
      for (const std::string& item : family_weights) {
        std::string name;
        double factor = 0.0;
        ParseFamilyWeight(item, &name, &factor);
        config.clips.family_weights[name] = factor;
      }
      const DatasetSummary s = WriteDataset(out, config, ProgressPrinter(stderr));
      std::printf("%s: %lld clips (%lld two-segment), %.2f h of motion in %.1f s (%.1f clips/s)\n",
                  out.c_str(), static_cast<long long>(s.clips),
                  static_cast<long long>(s.two_segment_clips), s.frames / 30.0 / 3600.0, s.seconds,
                  s.clips / s.seconds);
    } else if (stats->parsed()) {
      std::printf("%s", FormatDatasetStats(MeasureDatasetFiles(out, max_clips)).c_str());
    } else if (report->parsed()) {
      std::printf("%s", FormatRealismReport(BuildRealismReport(realism)).c_str());
    } else if (render->parsed()) {
      for (const std::string& path :
           RenderFamilyPictures(out, config.seed, config.clips.families, panels)) {
        std::printf("%s\n", path.c_str());
      }
    } else if (lexicon->parsed()) {
      std::vector<std::string> captions;
      for (const std::string& id : ReadSplit(out, "train")) {
        for (const ClipCaption& c : ReadCaptions(out, id)) captions.push_back(c.text);
      }
      const auto encoder = HashingTextEncoder::Load(encoder_path);
      const SynonymLexicon words = BuildSynonymLexicon(captions, *encoder, wordnet_dir);
      HashingTextEncoderConfig config = encoder->config();
      config.synonyms = words.synonyms;
      config.forms = words.forms;
      HashingTextEncoder(config).Save(encoder_out.empty() ? encoder_path : encoder_out);
      std::printf(
          "%s: %zu synonyms for the %zu training stems (%zu of %zu training words in "
          "WordNet)\n",
          (encoder_out.empty() ? encoder_path : encoder_out).c_str(), words.synonyms.size(),
          words.training_stems, words.found_in_wordnet, words.training_words);
      std::ifstream held_out(out + "/heldout_captions.txt");
      std::vector<std::string> texts;
      for (std::string line; std::getline(held_out, line);) {
        const size_t tab = line.find('\t');  // "id<TAB>caption"
        texts.push_back(tab == std::string::npos ? line : line.substr(tab + 1));
      }
      if (!texts.empty()) {
        const LexiconCoverage c = Coverage(texts, captions, *encoder, words);
        std::printf("held-out captions: %zu of their %zu words unknown to training are mapped\n",
                    c.mapped, c.unknown_words);
      }
    } else {
      for (const MotionFamily& f : MotionFamilies()) {
        std::printf("%-14s %s\n", std::string(f.name).c_str(), std::string(f.summary).c_str());
      }
    }
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "kinema_dataset: error: %s\n", e.what());
    return 1;
  }
}
