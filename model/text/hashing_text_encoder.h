// The project's own text encoder: signed feature hashing of words, word pairs and character
// n-grams into a fixed-size vector (the "hashing" kind of MakeTextEncoder).
//
// Why a fixed, untrained encoder: the default model is trained on captions from a small,
// regular grammar (model/dataset/captions.h), where the words themselves ("walks", "left",
// "twice", "jumps") carry the meaning. Hashing them needs no training, no vocabulary file and
// no network, is deterministic, and gives every word a feature, including words never seen:
// an unknown word still shares its character n-grams with related words ("strolling" with
// "strolls"), and a caption of only unknown words is simply a weak, harmless feature.
//
// A feature of the text is the sum, over its content words, of
//   word_weight   * h(word)
//   stem_weight   * h(stem(word))                   ("walks", "walking", "walked" -> "walk")
//   bigram_weight * h(stem_i + " " + stem_i+1)      (word order: "turns left" vs "left ... turns")
//   ngram_weight  * sum over the word's k character n-grams of h("#" + ngram) / sqrt(k)
// where h(s) is a sparse vector with `hashes` entries of +-1 at positions chosen by a seeded
// 64-bit FNV-1a hash. The sum is scaled to unit length. Words are lowercase runs of letters and
// digits; stop words (articles, the subjects "a person", "someone", ...) are dropped first, so
// the subject of a caption does not make two different motions look alike.
//
// The empty text (and any text with no content word) gives the zero vector: the unconditional
// feature of classifier-free guidance.
//
// Synonyms: a word whose stem no training caption uses means nothing to a model trained on
// hashed training words ("leaps" shares no feature with "jumps"). An optional lexicon maps such
// stems to training stems ("leap" -> "jump", built from WordNet by model/text/synonym_lexicon.h);
// before hashing, a mapped word is replaced by the training word of that stem with the same
// ending ("leaps" -> "jumps", "leaping" -> "jumping"). Training captions are unaffected (their
// stems are never keys), so a lexicon can be added to a trained model.
//
// Its parameters are a small JSON file (format "kinema-hashing-text-encoder", version 2; version
// 1 files, without a lexicon, still load; "vocabulary" and "read_prompts" are optional).
// Immutable, thread-safe.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include "model/text/text_encoder.h"

namespace kinema::model {

struct HashingTextEncoderConfig {
  int dim = 768;               // feature size (the published sentence features' 768)
  uint64_t seed = 1;           // of the hash: a different seed is a different encoder
  int hashes = 2;              // +-1 entries per hashed item (spreads collisions)
  float word_weight = 1.0f;    // weight of each content word
  float stem_weight = 0.8f;    // weight of its stem (English inflections stripped)
  float bigram_weight = 0.6f;  // weight of each pair of consecutive content stems
  float ngram_weight = 0.5f;   // length of a word's character n-gram part
  int ngram_min = 3;           // character n-gram lengths, of the word wrapped in '<' '>'
  int ngram_max = 4;
  std::set<std::string> stop_words;  // dropped before hashing
  // The lexicon: stem of an unknown word -> training stem, and per training stem its training
  // words by ending ("", "s", "ed", "ing"; "*": the most frequent one).
  std::map<std::string, std::string> synonyms;
  std::map<std::string, std::map<std::string, std::string>> forms;
  // The training captions' content words: with their other endings and the synonyms that map
  // to them, the words the model has a meaning for. Empty: not recorded (files before it), every
  // word counts as known.
  std::set<std::string> vocabulary;
  // Read prompts (model/reading/prompt_reader.h) into the training grammar's captions before
  // encoding them: for a model trained on the procedural data set's captions.
  bool read_prompts = false;

  // Throws TextEncoderError for a non-positive dim or hashes, negative weights, bad n-grams, or
  // a synonym whose target stem has no "*" form.
  void Validate() const;
};

// The defaults above with the stop words of the data set's captions.
HashingTextEncoderConfig DefaultHashingTextEncoderConfig();

class HashingTextEncoder final : public TextEncoder {
 public:
  explicit HashingTextEncoder(HashingTextEncoderConfig config);

  // Reads the JSON parameter file. Throws TextEncoderError naming the file and the bad field.
  static std::shared_ptr<const HashingTextEncoder> Load(const std::string& path);
  // Writes the parameters in the format Load reads. Throws TextEncoderError on I/O failure.
  void Save(const std::string& path) const;

  int dim() const override { return config_.dim; }
  std::string name() const override;
  // Never throws for any input bytes (non-ASCII bytes separate words).
  std::vector<float> Encode(const std::string& text) const override;

  // The content words of `text` as Encode sees them (lowercased, stop words removed, lexicon
  // synonyms replaced).
  std::vector<std::string> ContentWords(const std::string& text) const;
  // A content word is known when its stem, after the lexicon's replacement, is the stem of a
  // vocabulary word; an encoder without a vocabulary cannot tell and knows every word. A word
  // with non-ASCII letters is always unknown (Encode sees only its ASCII letters).
  // With read_prompts, a prompt has known words when the reader reads a motion in it; its
  // unknown words are the content words the reader did not use.
  PromptWords Words(const std::string& text) const override;
  // With read_prompts: the canonical captions of the read parts ("a person turns to the left
  // ninety degrees", then "a person waves with the right hand"); a prompt the reader reads as no
  // motion, and any prompt without read_prompts, is played as typed. An arm action read as done
  // during a walk or turn is one layered caption when the vocabulary has layered captions'
  // words ("waving"), else the two play one after the other.
  PromptPlan Plan(const std::string& text) const override;
  // The vocabulary, then the lexicon's synonyms (a stem -> the training word it is read as) and
  // the stop words.
  void PrintVocabulary(std::ostream& out) const override;
  // `word` without an English inflection: -ing, -ed, -es, -s, then a final e or a doubled final
  // consonant ("waving" -> "wav", "waves" -> "wav", "spinning" -> "spin").
  static std::string Stem(const std::string& word);
  // The inflection Stem removes: "ing", "ed", "s" (also for -es) or "".
  static std::string Ending(const std::string& word);
  const HashingTextEncoderConfig& config() const { return config_; }

 private:
  // The words of `text`, lowercased, stop words removed: runs of ASCII letters and digits.
  std::vector<std::string> Tokens(const std::string& text) const;
  // `word`, or its lexicon replacement.
  std::string Substitute(const std::string& word) const;
  // Adds weight * h(item) to `feature`.
  void AddHashed(const std::string& item, float weight, std::vector<float>* feature) const;

  HashingTextEncoderConfig config_;
  std::set<std::string> known_stems_;  // of the vocabulary
  std::string source_;                 // the file it was loaded from, if any
};

}  // namespace kinema::model
