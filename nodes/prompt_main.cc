// kinema_prompt: sends prompts to the generation node (start / append / stop, or interactive).
#include <unistd.h>

#include <iostream>

#include "msgs/curve_keys.h"
#include "msgs/limits.h"
#include "msgs/runtime/program.h"
#include "msgs/runtime/shutdown_signal.h"
#include "msgs/text_rules.h"
#include "msgs/tools/prompt_tool.h"

int main(int argc, char** argv) {
  kinema::msgs::ShutdownSignal shutdown;  // Ctrl-C in interactive mode stops the stream
  CLI::App app("Send text prompts to the generation node (MotionCommand on motion/command).");
  app.require_subcommand(1);
  app.fallthrough();  // before the subcommands, which inherit it: options after them work too
  kinema::msgs::PromptOptions options;
  std::string text;
  CLI::App* start = app.add_subcommand("start", "start the stream with a prompt");
  start->add_option("text", text, "the prompt, e.g. \"a person walks forward\"")->required();
  CLI::App* append = app.add_subcommand("append", "change the prompt of the running stream");
  append->add_option("text", text, "the next prompt")->required();
  CLI::App* stop = app.add_subcommand("stop", "end the stream (its next frame is the last)");
  CLI::App* interactive = app.add_subcommand(
      "interactive",
      "prompts from stdin, one a line: the first starts the stream, each next one is appended; "
      "an empty line, \"stop\", end of input or Ctrl-C stops it");
  (void)stop;

  app.add_option("-e,--endpoint", options.endpoint, "the generation node's command endpoint")
      ->capture_default_str();
  app.add_option("--stream", options.stream,
                 "stream id: 1 to " + std::to_string(kinema::msgs::kMaxStreamIdBytes) +
                     " ASCII letters, digits, '_', '-', '.', not starting with '.' or '-'")
      ->check(CLI::Validator(
          [](const std::string& id) { return kinema::msgs::StreamIdProblem(id); }, "ID"))
      ->capture_default_str();
  uint64_t seed = 0;
  float max_duration = 0, guidance = 0;
  uint32_t steps = 0;
  CLI::Option* seed_opt = app.add_option("--seed", seed, "sampling seed (start)");
  CLI::Option* duration_opt =
      app.add_option("--max-duration", max_duration, "seconds of motion per prompt")
          ->check(CLI::PositiveNumber);
  CLI::Option* guidance_opt =
      app.add_option("--guidance", guidance, "classifier-free guidance scale (start)")
          ->check(CLI::NonNegativeNumber);
  std::string sampler;
  CLI::Option* steps_opt =
      app.add_option("--steps", steps,
                     "diffusion steps per latent (start; default: the model's, 50 published)")
          ->check(CLI::PositiveNumber);
  CLI::Option* sampler_opt =
      app.add_option("--sampler", sampler,
                     "ddpm (the published, exact), ddim or dpm-solver++ (few-step; start)")
          ->check(CLI::IsMember({"ddpm", "ddim", "dpm-solver++"}));
  std::string key_file, server_key;
  CLI::Option* key_opt =
      app.add_option("--key", key_file,
                     "this client's key pair (kinema_keys generate NAME), for a node with CURVE");
  CLI::Option* server_key_opt =
      app.add_option("--server-key", server_key, "the node's public key (text or .pub file)");
  key_opt->needs(server_key_opt);
  server_key_opt->needs(key_opt);
  app.add_option("--timeout", options.timeout_s, "seconds to wait for each reply")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.footer(
      "Options go before or after the subcommand. Exit status: 0 accepted, 1 rejected or no "
      "reply, 2 bad command line.");
  return kinema::msgs::RunProgram("kinema_prompt", app, argc, argv, [&] {
    using kinema::msgs::CommandAction;
    if (*seed_opt) options.seed = seed;
    if (*duration_opt) options.max_duration_s = max_duration;
    if (*guidance_opt) options.guidance_scale = guidance;
    if (*steps_opt) options.sampling_steps = steps;
    if (*sampler_opt) options.sampler = sampler;
    if (*key_opt) {
      options.curve = kinema::msgs::CurveClient{kinema::msgs::ReadCurvePublicKey(server_key),
                                                kinema::msgs::ReadCurveSecretKeyFile(key_file)};
    }
    zmq::context_t context;
    if (*interactive) {
      return kinema::msgs::RunPromptInteractive(
          context, options, STDIN_FILENO, [&] { return shutdown.Requested(); },
          isatty(STDIN_FILENO) != 0, std::cout, std::cerr);
    }
    const CommandAction action = *start    ? CommandAction::kStart
                                 : *append ? CommandAction::kAppend
                                           : CommandAction::kStop;
    return kinema::msgs::RunPrompt(context, options, action, text, std::cout, std::cerr);
  });
}
