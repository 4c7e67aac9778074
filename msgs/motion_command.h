// MotionCommand (client -> generation node, request/reply on motion/command) and its reply.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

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

  std::string stream;  // stream id, 1..256 bytes, chosen by the client
  CommandAction action = CommandAction::kStart;
  std::string text;  // the prompt; required (non-empty) for start and append; <= 4096 bytes
  // A precomputed text embedding used instead of encoding `text` (e.g. sentence-T5 features
  // for the published weights); its size must match the model's text feature (768 there).
  std::optional<std::vector<float>> embedding;
  std::optional<uint64_t> seed;            // sampling seed; absent = chosen by the node
  std::optional<float> guidance_scale;     // classifier-free guidance scale, >= 0 (model: 4)
  std::optional<uint32_t> sampling_steps;  // diffusion steps per latent, 1..1000 (model: 50)
  // The sampler: "ddpm" (the published one), "ddim" or "dpm-solver++"; 1..32 bytes. With
  // sampling_steps, set per stream at start (an append may repeat the stream's values).
  std::optional<std::string> sampler;
  std::optional<float> max_duration;  // seconds of motion for this prompt, > 0
  // Forward compatibility: further options as one msgpack map with string keys, carried
  // through unchanged (the encoding of that map; empty when absent).
  std::string options_msgpack;
};

// Wire keys: type v stream action text [embedding seed guidance steps sampler max_duration
// options].
std::string Encode(const MotionCommand& command);
// Throws DecodeError; checks every constraint stated on the fields above.
MotionCommand DecodeMotionCommand(std::string_view bytes);

struct CommandReply {
  static constexpr char kType[] = "command_reply";
  static constexpr uint64_t kVersion = 1;

  bool accepted = false;
  std::string reason;  // why it was rejected (or a note when accepted), <= 4096 bytes
  std::string stream;  // the command's stream id (empty if the command could not be decoded)
};

// Wire keys: type v accepted reason stream.
std::string Encode(const CommandReply& reply);
CommandReply DecodeCommandReply(std::string_view bytes);

}  // namespace kinema::msgs
