// The command client behind `kinema_prompt` (thin main nodes/prompt_main.cc): sends
// MotionCommands (start / append / stop, msgs/motion_command.h) to the generation node's command
// endpoint (request/reply, msgs::CommandClient) and prints its CommandReply.
//
// Each Run* function writes what was accepted to `out` and what was rejected or got no reply to
// `err`, and returns the process exit status: 0 every command was accepted, 1 a command was
// rejected (the node's reason is printed) or no reply came within the timeout (the message names
// the endpoint and the timeout). The node is the authority on what it accepts (text size, the
// model's sampling steps, its duration and guidance limits), so nothing but the command line's
// syntax is checked here.
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <ostream>
#include <string>
#include <zmq.hpp>

#include "msgs/motion_command.h"
#include "msgs/topics.h"
#include "msgs/transport.h"

namespace kinema::msgs {

struct PromptOptions {
  std::string endpoint = kGenerationCommandEndpoint;  // the generation node's command socket
  std::string stream = "demo";                        // stream id of the commands
  std::optional<uint64_t> seed;                       // sampling seed (start only)
  std::optional<float> guidance_scale;                // classifier-free guidance (start only)
  std::optional<uint32_t> sampling_steps;             // diffusion steps per latent (start only)
  std::optional<std::string> sampler;                 // ddpm, ddim, dpm-solver++ (start only)
  std::optional<float> max_duration_s;                // s of motion per prompt (start, append)
  // Wait this long for each reply, s: a prompt is encoded before the node answers, which with
  // sentence-T5-XXL beside running streams takes seconds.
  double timeout_s = 30.0;
  // CURVE to a node that has a key: its public key and this client's key pair; none: plaintext.
  std::optional<CurveClient> curve = std::nullopt;
};

// The command `action` with `text` and the options that apply to it: the per-stream ones (seed,
// guidance, sampler, steps) only on start, the per-prompt one (max duration) on start and
// append, none on stop.
MotionCommand MakePromptCommand(const PromptOptions& options, CommandAction action,
                                const std::string& text);

// Sends one command and prints the reply, e.g.
//   start "a person walks forward" on stream "demo": accepted (started)
//   kinema_prompt: warning: the model knows no meaning for: briskly (kinema_generation ...)
//   kinema_prompt: append on stream "demo" rejected: no stream 'demo' is running ...
//   kinema_prompt: no reply from ipc:///tmp/kinema/generation.cmd within 5 s (is ...)
int RunPrompt(zmq::context_t& context, const PromptOptions& options, CommandAction action,
              const std::string& text, std::ostream& out, std::ostream& err);

// Interactive mode: reads prompts from the file descriptor `input_fd` (stdin in the main) line by
// line. The first prompt starts the stream, each later one is appended to it live; an empty
// line, "stop", the end of the input or `stop_requested()` (Ctrl-C) stops the stream and ends.
// A rejected prompt is reported and the next line tried (as a start again while no stream is
// running). When `prompt_marker` is set, "> " is written to `out` before each line is read (for
// a terminal). Returns 0 if every command was accepted, 1 if one was rejected or got no reply
// (no reply ends the session at once: the node is gone).
int RunPromptInteractive(zmq::context_t& context, const PromptOptions& options, int input_fd,
                         const std::function<bool()>& stop_requested, bool prompt_marker,
                         std::ostream& out, std::ostream& err);

}  // namespace kinema::msgs
