// Sentence-T5 (sentence-transformers' T5 sentence encoders, sentence-t5-xxl for the published
// MotionStreamer weights): a sentence-transformers model folder loaded as published and run as
// SentenceTransformer.encode runs it:
//   ids     = T5Tokenizer(spiece.model, max_seq_length)(text)     model/text/t5_tokenizer.h
//   hidden  = T5Encoder(config.json, model.safetensors | pytorch_model.bin)(ids)
//                                                                 model/text/t5_encoder.h
//   pooled  = mean of hidden over the tokens (</s> included)       1_Pooling/
//   dense   = pooled . W^T (+ b), then the activation, per Dense    2_Dense/, ...
//   feature = dense / max(|dense|, 1e-12)                          Normalize
// The folder: modules.json (Transformer, Pooling, Dense..., Normalize, in that order),
// sentence_bert_config.json, config.json, spiece.model, the encoder weights, and each module's
// folder. Every file and tensor is checked at load; a missing or mismatched one is an error
// naming it. Weights stored in 16 bits stay in 16 bits.
#pragma once

#include <memory>
#include <ostream>
#include <string>
#include <vector>

#include "model/kernels/packed_linear.h"
#include "model/text/t5_encoder.h"
#include "model/text/t5_tokenizer.h"
#include "model/text/text_encoder.h"

namespace kinema::model {

// Every stage of a batch run (float32, row-major).
struct SentenceT5Stages {
  std::vector<float> last_hidden_state;  // [batch, length, d_model]
  std::vector<float> mean_pooled;        // [batch, d_model]
  std::vector<float> dense;              // [batch, dim]: after the last Dense (= pooled if none)
  std::vector<float> embedding;          // [batch, dim]: normalised (= dense without Normalize)
};

class SentenceT5Encoder final : public TextEncoder {
 public:
  // Loads the sentence-transformers folder `folder`; encodes with up to `threads` threads.
  // Throws TextEncoderError (a file: missing, unreadable, not what the folder says) or
  // WeightsError (a tensor: missing, unexpected, mis-shaped), each naming the file.
  static std::shared_ptr<const SentenceT5Encoder> Load(const std::string& folder, int threads);

  int dim() const override { return dim_; }
  std::string name() const override;
  // The normalised feature of `text` (any text; over max_seq_length tokens it is truncated).
  std::vector<float> Encode(const std::string& text) const override;
  bool costly() const override { return true; }  // every weight is read per prompt
  // Encode, calling `pause` before each linear layer of each encoder block.
  std::vector<float> EncodePausing(const std::string& text,
                                   const EncodePause& pause) const override;
  void PrintVocabulary(std::ostream& out) const override;

  // Every stage for `ids` [batch, length] with `mask` [batch, length] (1 token, 0 padding);
  // `pause` as in EncodePausing.
  SentenceT5Stages Run(const std::vector<int>& ids, const std::vector<int>& mask, int batch,
                       int length, const EncodePause& pause = {}) const;
  const T5Tokenizer& tokenizer() const { return *tokenizer_; }
  const T5Encoder& encoder() const { return *encoder_; }
  // Bytes of all weights held (encoder and Dense layers).
  size_t weight_bytes() const;

 private:
  struct Dense {
    kernels::PackedLinear linear;
    std::vector<float> bias;  // empty: none
    bool tanh = false;        // activation: Tanh (true) or Identity
  };

  SentenceT5Encoder() = default;

  std::string folder_;
  int threads_ = 1;
  int dim_ = 0;
  bool normalize_ = false;
  std::unique_ptr<T5Tokenizer> tokenizer_;
  std::unique_ptr<T5Encoder> encoder_;
  std::vector<Dense> dense_;
};

}  // namespace kinema::model
