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

class TextEncoder {
 public:
  virtual ~TextEncoder() = default;
  virtual int dim() const = 0;           // feature size
  virtual std::string name() const = 0;  // for logs, e.g. "sentence-t5-xxl table (12 prompts)"
  // The feature of `text`, [dim()]. Thread-safe. Throws TextEncoderError.
  virtual std::vector<float> Encode(const std::string& text) const = 0;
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
