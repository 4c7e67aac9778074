// Random-weight sentence-T5 folders in the published layout, for tests and benchmarks at any
// size: the real size (sentence-t5-xxl, 9.7 GB in float16) is written tensor by tensor, never
// held in memory.
#pragma once

#include <cstdint>
#include <string>

#include "model/checkpoint/state_dict.h"
#include "model/text/t5_encoder.h"

namespace kinema::model {

struct RandomSentenceT5Options {
  T5Config encoder;               // sizes; feed_forward_proj is written as given
  int dense_out = 768;            // the Dense projection's width (no Dense when 0)
  int max_seq_length = 256;       // sentence_bert_config.json
  DType dtype = DType::kFloat16;  // of every tensor: float32, float16 or bfloat16
  std::string spiece_model;       // the tokenizer to copy in (its pieces must fit vocab_size)
  uint64_t seed = 1;
};

// sentence-t5-xxl's sizes: the encoder of T5-11B (d_model 1024, 24 layers of 128 heads of 128,
// d_ff 65536, relu, 32128 ids) and its Dense 1024 -> 768.
T5Config SentenceT5XxlConfig();

// Writes a sentence-transformers folder (modules.json, sentence_bert_config.json, config.json,
// tokenizer files, model.safetensors, 1_Pooling/, 2_Dense/) with random weights: layer norms
// 1 + U(-0.1, 0.1), every other weight U(-a, a) with a = sqrt(3 / fan_in). Creates `folder`.
// Throws TextEncoderError or WeightsError naming what could not be written.
void WriteRandomSentenceT5(const RandomSentenceT5Options& options, const std::string& folder);

}  // namespace kinema::model
