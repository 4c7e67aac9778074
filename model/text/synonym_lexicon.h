// The hashing text encoder's synonym lexicon (hashing_text_encoder.h), built from WordNet
// (Princeton WordNet 3.0 through its C library, Debian's wordnet-dev and wordnet-base).
//
// The training vocabulary is the content words of the training captions. Every word of it is
// looked up in WordNet in each part of speech (its base forms by WordNet's morphology, so
// "jumps" is the verb "jump"), and the words of its synsets are mapped to it:
//  * synonyms, the other words of the same synset ("leap" in {jump, leap, bound, spring});
//  * hyponyms, the words of the synsets one level below ("stroll", a kind of "walk"), at half
//    the weight;
// each scored by how central that synset is to the mapped word itself, 1 / (1 + its rank among
// the word's senses): "race" goes to "run" (its first sense), not to "move" (a later one).
// A WordNet word whose stem is already a training stem or a stop word is never mapped (the
// training meaning wins); one reachable from several training words goes to the best score,
// then the most frequent training word. Multi-word entries ("jump_off") are skipped: the
// encoder substitutes single words. Nothing here looks at evaluation captions; Coverage only
// counts, for a report, how many words of a text a lexicon covers.
#pragma once

#include <map>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "model/text/hashing_text_encoder.h"

namespace kinema::model {

// WordNet could not be opened (wordnet-base not installed, or a wrong directory).
class LexiconError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct SynonymLexicon {
  std::map<std::string, std::string> synonyms;                      // unknown stem -> training stem
  std::map<std::string, std::map<std::string, std::string>> forms;  // HashingTextEncoderConfig's
  std::set<std::string> vocabulary;  // HashingTextEncoderConfig's: the training words
  size_t training_words = 0;         // distinct content words of the training captions
  size_t training_stems = 0;
  size_t found_in_wordnet = 0;  // training words with at least one WordNet sense
};

// Builds the lexicon for `encoder`'s stop words and stemming from `training_captions`.
// `wordnet_dir` is WordNet's dict directory (empty: the library's default,
// /usr/share/wordnet). Throws LexiconError when WordNet cannot be opened. WordNet's library
// keeps global state: call it from one thread at a time.
SynonymLexicon BuildSynonymLexicon(const std::vector<std::string>& training_captions,
                                   const HashingTextEncoder& encoder,
                                   const std::string& wordnet_dir = "");

struct LexiconCoverage {
  size_t unknown_words = 0;  // distinct content words whose stem no training caption uses
  size_t mapped = 0;         // of which the lexicon maps
};
// Of the distinct content words in `texts` that `base` without its lexicon cannot know (their
// stem is in no training caption), how many `lexicon` maps to a training word.
LexiconCoverage Coverage(const std::vector<std::string>& texts,
                         const std::vector<std::string>& training_captions,
                         const HashingTextEncoder& base, const SynonymLexicon& lexicon);

}  // namespace kinema::model
