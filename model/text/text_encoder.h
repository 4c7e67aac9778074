// Prompts to text features: one interface, several encoders.
//
// The transformer is conditioned on a fixed-size sentence feature (768 values for the
// published model, whose encoder is sentence-T5-XXL). Encoders are interchangeable behind
// TextEncoder; MakeTextEncoder is the registry that builds the one a model config names.
//  * "table" (EmbeddingTable): embeddings precomputed offline and loaded from a file, prompt
//    -> vector, computed offline in Python (launch/write_embeddings.py writes the table).
//  * "hashing" (HashingTextEncoder, model/text/hashing_text_encoder.h): the project's own encoder
//    for its default model, feature hashing of words and character n-grams; `path` is its
//    parameter file (empty: the built-in defaults).
//  * "sentence-t5" (SentenceT5Encoder, model/text/sentence_t5.h): the published model's own
//    encoder run here from its sentence-transformers folder (`path`), any prompt; `cache` may
//    name a table answered first.
// The empty prompt '' (the unconditional branch of classifier-free guidance) is encoded once
// per generator.
#pragma once

#include <functional>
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

// Called by an encoder between the steps of a long encoding; it may block, so that work that
// is due goes first. Empty: no pauses.
using EncodePause = std::function<void()>;

class TextEncoder {
 public:
  virtual ~TextEncoder() = default;
  virtual int dim() const = 0;           // feature size
  virtual std::string name() const = 0;  // for logs, e.g. "sentence-t5-xxl table (12 prompts)"
  // The feature of `text`, [dim()]. Thread-safe. Throws TextEncoderError.
  virtual std::vector<float> Encode(const std::string& text) const = 0;
  // Whether an encoding takes long enough (and enough of the machine) that a caller serving
  // real-time work should run it in the background. This default: no.
  virtual bool costly() const { return false; }
  // Encode, calling `pause` (if set) between the steps of an encoding that takes long. This
  // default, for an encoder that is quick, is Encode.
  virtual std::vector<float> EncodePausing(const std::string& text, const EncodePause& pause) const;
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
  // The vector of `text`, or null if the table has none.
  const std::vector<float>* Find(const std::string& text) const;

 private:
  std::map<std::string, std::vector<float>> table_;
  int dim_;
  std::string encoder_;  // what produced the vectors, e.g. "sentence-t5-xxl"
  std::string source_;   // the file it was loaded from, if any
};

// An encoder with a table in front: a prompt in the table is answered from it, any other by the
// encoder (e.g. sentence-T5 with the table launch/write_embeddings.py wrote, whose prompts then
// cost nothing to encode). Throws TextEncoderError if the two differ in dim.
class CachedTextEncoder final : public TextEncoder {
 public:
  CachedTextEncoder(std::shared_ptr<const EmbeddingTable> cache,
                    std::shared_ptr<const TextEncoder> encoder);
  int dim() const override { return encoder_->dim(); }
  std::string name() const override;
  std::vector<float> Encode(const std::string& text) const override;
  std::vector<float> EncodePausing(const std::string& text,
                                   const EncodePause& pause) const override;
  bool costly() const override { return encoder_->costly(); }
  PromptWords Words(const std::string& text) const override { return encoder_->Words(text); }
  PromptPlan Plan(const std::string& text) const override { return encoder_->Plan(text); }
  void PrintVocabulary(std::ostream& out) const override { encoder_->PrintVocabulary(out); }

 private:
  std::shared_ptr<const EmbeddingTable> cache_;
  std::shared_ptr<const TextEncoder> encoder_;
};

// The encoder `config` describes. Throws TextEncoderError for an unknown kind (listing the
// known kinds) or an encoder that cannot be loaded.
std::shared_ptr<const TextEncoder> MakeTextEncoder(const TextEncoderConfig& config);

}  // namespace kinema::model
