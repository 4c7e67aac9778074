#include "model/training/caption_lexicon.h"

#include <cstdio>
#include <fstream>
#include <vector>

#include "model/text/hashing_text_encoder.h"
#include "model/text/synonym_lexicon.h"
#include "model/training/training_data.h"

namespace kinema::model {
namespace {

std::vector<std::string> TrainingCaptions(const std::string& dataset) {
  std::vector<std::string> captions;
  for (const std::string& id : ReadSplit(dataset, "train")) {
    for (const ClipCaption& c : ReadCaptions(dataset, id)) captions.push_back(c.text);
  }
  return captions;
}

// The captions of heldout_captions.txt ("id<TAB>caption" lines); none when it is absent.
std::vector<std::string> HeldOutCaptions(const std::string& dataset) {
  std::ifstream in(dataset + "/heldout_captions.txt");
  std::vector<std::string> texts;
  for (std::string line; std::getline(in, line);) {
    const size_t tab = line.find('\t');
    texts.push_back(tab == std::string::npos ? line : line.substr(tab + 1));
  }
  return texts;
}

}  // namespace

std::string AddCaptionLexicon(const CaptionLexiconOptions& o) {
  const std::vector<std::string> captions = TrainingCaptions(o.dataset);
  const auto encoder = HashingTextEncoder::Load(o.encoder);
  const SynonymLexicon words = BuildSynonymLexicon(captions, *encoder, o.wordnet_dir);
  HashingTextEncoderConfig config = encoder->config();
  config.synonyms = words.synonyms;
  config.forms = words.forms;
  config.vocabulary = words.vocabulary;
  if (o.read_prompts) config.read_prompts = true;
  const std::string out = o.out.empty() ? o.encoder : o.out;
  HashingTextEncoder(config).Save(out);
  char line[512];
  std::snprintf(line, sizeof(line),
                "%s: %zu synonyms for the %zu training stems (%zu of %zu training words in "
                "WordNet)\n",
                out.c_str(), words.synonyms.size(), words.training_stems, words.found_in_wordnet,
                words.training_words);
  std::string report = line;
  const std::vector<std::string> held_out = HeldOutCaptions(o.dataset);
  if (!held_out.empty()) {
    const LexiconCoverage c = Coverage(held_out, captions, *encoder, words);
    std::snprintf(line, sizeof(line),
                  "held-out captions: %zu of their %zu words unknown to training are mapped\n",
                  c.mapped, c.unknown_words);
    report += line;
  }
  return report;
}

}  // namespace kinema::model
