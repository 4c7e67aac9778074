// MotionCommand (client -> generation node, request/reply on motion/command) and its reply.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "msgs/limits.h"

namespace kinema::msgs {

enum class CommandAction {
  kStart,   // a new stream with a prompt (an existing stream of that id is replaced)
  kAppend,  // a prompt that continues the same stream's motion from where it is
  kStop,    // end the stream; its last frame carries end_of_stream
};

// "start", "append", "stop".
const char* CommandActionName(CommandAction action);

struct MotionCommand {
  static constexpr char kType[] = "motion_command";
  static constexpr uint64_t kVersion = 1;

  // The limits below are msgs/limits.h's (msgs/README.md states them).
  // Stream id, chosen by the client: 1..kMaxStreamIdBytes bytes of ASCII letters, digits, '_',
  // '-' and '.', not starting with '.' or '-' (msgs/text_rules.h).
  std::string stream;
  CommandAction action = CommandAction::kStart;
  // The prompt; required (non-empty) for start and append unless `embedding` is given. At most
  // kMaxPromptBytes of UTF-8, no control characters, not only white space.
  std::string text;
  // A precomputed text embedding used instead of encoding `text` (e.g. sentence-T5 features
  // for the published weights); its size must match the model's text feature (768 there), at
  // most kMaxEmbeddingValues.
  std::optional<std::vector<float>> embedding;
  std::optional<uint64_t> seed;  // sampling seed; absent = chosen by the node
  // Classifier-free guidance scale, 0..kMaxGuidanceScale (model: 4).
  std::optional<float> guidance_scale;
  // Diffusion steps per latent, 1..kMaxSamplingSteps (model: 50; the node allows at most the
  // model's training steps).
  std::optional<uint32_t> sampling_steps;
  // The sampler: "ddpm" (the published one), "ddim" or "dpm-solver++"; 1..kMaxSamplerNameBytes.
  // With sampling_steps, set per stream at start (an append may repeat the stream's values).
  std::optional<std::string> sampler;
  std::optional<float> max_duration;  // seconds of motion for this prompt, > 0, at most
                                      // kMaxDurationSeconds
  // Forward compatibility: further options as one msgpack map with string keys, carried
  // through unchanged (the encoding of that map; empty when absent).
  std::string options_msgpack;
};

// Wire keys: type v stream action text [embedding seed guidance steps sampler max_duration
// options].
std::string Encode(const MotionCommand& command);
// Throws DecodeError; checks every constraint stated on the fields above (CheckMotionCommand).
MotionCommand DecodeMotionCommand(std::string_view bytes);
// Throws DecodeError naming the field ("motion_command.text") when `command` breaks a rule
// stated above: what DecodeMotionCommand checks beyond the wire types, for a command built in
// code.
void CheckMotionCommand(const MotionCommand& command);

struct CommandReply {
  static constexpr char kType[] = "command_reply";
  static constexpr uint64_t kVersion = 1;

  bool accepted = false;
  std::string reason;  // why it was rejected (or a note when accepted), <= kMaxReasonBytes
  std::string stream;  // the command's stream id (empty if the command could not be decoded)
  // The prompt's words that the model's text encoder has no meaning for (lowercase, in order,
  // each once; at most kMaxUnknownWords of at most kMaxPromptBytes). Absent on the wire: none.
  std::vector<std::string> unknown_words;
};

// Wire keys: type v accepted reason stream [unknown_words].
std::string Encode(const CommandReply& reply);
CommandReply DecodeCommandReply(std::string_view bytes);

}  // namespace kinema::msgs
