// The model the generation node serves: its config file loaded with the node's sampling preset,
// and the report of kinema_generation --check-model.
#pragma once

#include <string>

#include "model/generation/generation_node.h"
#include "model/model_config.h"

namespace kinema::model {

// config.model loaded, with config.preset (an offered sampling preset) applied when set. Throws
// std::runtime_error naming the file when there is none (and how to get one),
// msgs::ConfigError for a bad config file, std::invalid_argument for a preset that is unknown or
// not offered (listing the offered ones).
ModelBundle LoadNodeModel(const GenerationNodeConfig& config);

// Loads the model exactly as the node does and builds the generation service (which encodes
// the idle prompt, as the node's start-up does). Returns the report: the model's sizes,
// parameter count, sampler and weight precisions, its text encoder and whether it knows the
// empty and the idle prompt, then "ok: the generation node can serve this model". Throws what
// loading throws.
std::string CheckNodeModel(const GenerationNodeConfig& config);

// What the model's text encoder understands (TextEncoder::PrintVocabulary: the default model's
// words and synonyms, or a table's prompts), read without loading the weights. Throws what
// loading the config or the encoder throws.
std::string DescribeVocabulary(const GenerationNodeConfig& config);

}  // namespace kinema::model
