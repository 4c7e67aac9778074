// Prompts to text features: one interface, several encoders.
//
// The transformer is conditioned on a fixed-size sentence feature (768 values for the
// published model, whose encoder is sentence-T5-XXL). Encoders are interchangeable behind
// TextEncoder; MakeTextEncoder is the registry that builds the one a model config names.
//  * "table" (EmbeddingTable): embeddings precomputed offline and loaded from a file, prompt
//    -> vector. For users of the published weights: sentence-T5-XXL is far too large to run
//    here, so its features are computed once in Python (launch/write_embeddings.py writes the
//    table).
//  * "hashing" (HashingTextEncoder, model/text/hashing_text_encoder.h): the project's own encoder
//    for its default model, feature hashing of words and character n-grams; `path` is its
//    parameter file (empty: the built-in defaults).
// The empty prompt '' (the unconditional branch of classifier-free guidance) is encoded once
// per generator.
#pragma once

#include <map>
#include <memory>
#include <ostream>
#include <stdexcept>
#include <string>
#include <vector>

#include "model/model_config.h"

namespace kinema::model {

// A prompt that cannot be encoded (e.g. not in a table) or an encoder that cannot be built.
class TextEncoderError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// What an encoder makes of a prompt's words.
struct PromptWords {
  // Whether some word of the prompt means something to the encoder. False for a prompt of only
  // unknown words and for one with no content word at all ("a person"): its feature would say
  // nothing about a motion.
  bool any_known = true;
  // The content words the encoder has no meaning for, lowercase, in order, each once.
  std::vector<std::string> unknown;
};

// How an encoder reads a prompt: the texts it encodes, in the order the motion plays them.
struct PromptPlan {
  std::vector<std::string> parts;  // never empty
  std::string reading;             // for people: what the encoder understood; "" if verbatim
};

class TextEncoder {
 public:
  virtual ~TextEncoder() = default;
  virtual int dim() const = 0;           // feature size
  virtual std::string name() const = 0;  // for logs, e.g. "sentence-t5-xxl table (12 prompts)"
  // The feature of `text`, [dim()]. Thread-safe. Throws TextEncoderError.
  virtual std::vector<float> Encode(const std::string& text) const = 0;
  // Which of the prompt's words the encoder knows. This default, for an encoder that takes any
  // text as meant (a table: a prompt is in it or cannot be encoded at all), knows them all.
  virtual PromptWords Words(const std::string& text) const;
  // The parts of `text` a motion plays one after the other. This default, for an encoder that
  // takes any text as meant, plays the text itself. Thread-safe, never throws for any bytes.
  virtual PromptPlan Plan(const std::string& text) const;
  // What the encoder understands, for people: its words, or the prompts of a table.
  virtual void PrintVocabulary(std::ostream& out) const = 0;
};

// Precomputed embeddings. Prompts are matched exactly (byte for byte).
class EmbeddingTable final : public TextEncoder {
 public:
  // Throws TextEncoderError if a vector does not have `dim` finite values.
  EmbeddingTable(std::map<std::string, std::vector<float>> table, int dim, std::string encoder);

  // Reads a table file (JSON, format in model/README.md). Throws TextEncoderError naming the
  // file and the bad entry.
  static std::shared_ptr<const EmbeddingTable> Load(const std::string& path);
  // Writes the table in the format Load reads. Throws TextEncoderError on I/O failure.
  void Save(const std::string& path) const;

  int dim() const override { return dim_; }
  std::string name() const override;
  // Throws TextEncoderError naming the prompt if the table has no entry for it.
  std::vector<float> Encode(const std::string& text) const override;
  void PrintVocabulary(std::ostream& out) const override;  // the prompts, one per line
  size_t size() const { return table_.size(); }

 private:
  std::map<std::string, std::vector<float>> table_;
  int dim_;
  std::string encoder_;  // what produced the vectors, e.g. "sentence-t5-xxl"
  std::string source_;   // the file it was loaded from, if any
};

// The encoder `config` describes. Throws TextEncoderError for an unknown kind (listing the
// known kinds) or an encoder that cannot be loaded.
std::shared_ptr<const TextEncoder> MakeTextEncoder(const TextEncoderConfig& config);

}  // namespace kinema::model
