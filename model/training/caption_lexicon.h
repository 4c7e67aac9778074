// The text encoder's synonym lexicon made from a data set (kinema_dataset lexicon): the WordNet
// words a data set's training captions do not use, mapped to the words they do
// (model/text/synonym_lexicon.h), written into a hashing text encoder's file.
#pragma once

#include <string>

namespace kinema::model {

struct CaptionLexiconOptions {
  std::string dataset;      // data set folder: its train split's captions are the vocabulary
  std::string encoder;      // hashing text encoder JSON (text_encoder.json) to extend
  std::string out;          // where to write the extended encoder (empty: `encoder`, in place)
  std::string wordnet_dir;  // WordNet's dict folder (empty: /usr/share/wordnet)
  // Also switch on the prompt reader (HashingTextEncoderConfig::read_prompts), for a model
  // trained on the procedural data set's captions.
  bool read_prompts = false;
};

// Builds the lexicon, writes the encoder, and returns what the tool prints: how many synonyms
// map to how many training stems and, when the data set has heldout_captions.txt, how many of
// their words unknown to training the lexicon maps. Training captions encode exactly as before,
// so a model trained with the encoder keeps working. Throws LexiconError (WordNet cannot be
// opened) and the readers' errors naming the file.
std::string AddCaptionLexicon(const CaptionLexiconOptions& options);

}  // namespace kinema::model
