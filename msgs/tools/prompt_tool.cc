#include "msgs/tools/prompt_tool.h"

#include <poll.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <stdexcept>

#include "msgs/decode_error.h"
#include "msgs/strings.h"
#include "msgs/transport.h"

namespace kinema::msgs {
namespace {

std::string SecondsText(double s) {
  char text[32];
  std::snprintf(text, sizeof(text), "%g s", s);
  return text;
}

std::string Describe(const MotionCommand& command) {
  std::string what = CommandActionName(command.action);
  if (command.action != CommandAction::kStop) what += " \"" + command.text + "\"";
  return what + " on stream \"" + command.stream + "\"";
}

enum class Outcome { kAccepted, kRejected, kNoReply };

// One request over `client`; prints the outcome.
Outcome Send(CommandClient& client, const PromptOptions& options, const MotionCommand& command,
             std::ostream& out, std::ostream& err) {
  const auto timeout = std::chrono::milliseconds(
      static_cast<int64_t>(std::ceil(std::max(options.timeout_s, 0.0) * 1000.0)));
  std::optional<std::string> bytes;
  try {
    bytes = client.Request(Encode(command), timeout);
  } catch (const std::length_error& e) {  // too large to send at all
    err << "kinema_prompt: " << CommandActionName(command.action) << " on stream \""
        << command.stream << "\" not sent: " << e.what() << "\n";
    return Outcome::kRejected;
  }
  if (!bytes) {
    err << "kinema_prompt: no reply from " << options.endpoint << " within "
        << SecondsText(options.timeout_s)
        << " (is kinema_generation running there? its command endpoint is "
           "node.command_endpoint; --timeout waits longer)\n";
    return Outcome::kNoReply;
  }
  CommandReply reply;
  try {
    reply = DecodeCommandReply(*bytes);
  } catch (const DecodeError& e) {
    err << "kinema_prompt: " << options.endpoint << " replied with something that is not a "
        << "CommandReply: " << e.what() << "\n";
    return Outcome::kRejected;
  }
  if (!reply.accepted) {
    err << "kinema_prompt: " << Describe(command)
        << " rejected: " << (reply.reason.empty() ? "(no reason given)" : reply.reason) << "\n";
    return Outcome::kRejected;
  }
  out << Describe(command) << ": accepted";
  if (!reply.reason.empty()) out << " (" << reply.reason << ")";
  out << std::endl;
  if (!reply.unknown_words.empty()) {
    err << "kinema_prompt: warning: the model knows no meaning for: " << Join(reply.unknown_words)
        << " (kinema_generation --vocabulary lists the words it knows)\n";
  }
  return Outcome::kAccepted;
}

// Reads `fd` one line at a time, waking up every 100 ms to check `stop_requested`.
class LineReader {
 public:
  explicit LineReader(int fd) : fd_(fd) {}
  // The next line without its newline; nullopt at the end of the input or when stopped.
  std::optional<std::string> Next(const std::function<bool()>& stop_requested) {
    while (true) {
      const size_t newline = buffer_.find('\n');
      if (newline != std::string::npos) {
        std::string line = buffer_.substr(0, newline);
        buffer_.erase(0, newline + 1);
        if (!line.empty() && line.back() == '\r') line.pop_back();
        return line;
      }
      if (eof_) {
        if (buffer_.empty()) return std::nullopt;
        std::string line;
        line.swap(buffer_);
        return line;
      }
      if (stop_requested && stop_requested()) return std::nullopt;
      pollfd item{fd_, POLLIN, 0};
      const int ready = poll(&item, 1, 100);
      if (ready < 0 && errno != EINTR) throw std::runtime_error(std::strerror(errno));
      if (ready <= 0) continue;
      char chunk[4096];
      const ssize_t n = read(fd_, chunk, sizeof(chunk));
      if (n < 0 && (errno == EINTR || errno == EAGAIN)) continue;
      if (n <= 0) {
        eof_ = true;
        continue;
      }
      buffer_.append(chunk, static_cast<size_t>(n));
    }
  }

 private:
  int fd_;
  std::string buffer_;
  bool eof_ = false;
};

}  // namespace

MotionCommand MakePromptCommand(const PromptOptions& options, CommandAction action,
                                const std::string& text) {
  MotionCommand command;
  command.stream = options.stream;
  command.action = action;
  if (action == CommandAction::kStop) return command;
  command.text = text;
  command.max_duration = options.max_duration_s;
  if (action == CommandAction::kStart) {
    command.seed = options.seed;
    command.guidance_scale = options.guidance_scale;
    command.sampling_steps = options.sampling_steps;
    command.sampler = options.sampler;
  }
  return command;
}

int RunPrompt(zmq::context_t& context, const PromptOptions& options, CommandAction action,
              const std::string& text, std::ostream& out, std::ostream& err) {
  CommandClient client(context, options.endpoint, options.curve);
  return Send(client, options, MakePromptCommand(options, action, text), out, err) ==
                 Outcome::kAccepted
             ? 0
             : 1;
}

int RunPromptInteractive(zmq::context_t& context, const PromptOptions& options, int input_fd,
                         const std::function<bool()>& stop_requested, bool prompt_marker,
                         std::ostream& out, std::ostream& err) {
  CommandClient client(context, options.endpoint, options.curve);
  LineReader reader(input_fd);
  bool running = false;  // a stream of ours is running
  bool all_accepted = true;
  out << "prompts for stream \"" << options.stream << "\" on " << options.endpoint
      << ": the first starts it, each next one is appended; an empty line, \"stop\" or the end "
         "of the input stops it"
      << std::endl;
  while (true) {
    if (prompt_marker) out << "> " << std::flush;
    const std::optional<std::string> line = reader.Next(stop_requested);
    const std::string text = line ? Trim(*line) : "";
    if (text.empty() || text == "stop") break;
    const CommandAction action = running ? CommandAction::kAppend : CommandAction::kStart;
    const Outcome outcome =
        Send(client, options, MakePromptCommand(options, action, text), out, err);
    if (outcome == Outcome::kNoReply) return 1;
    if (outcome == Outcome::kAccepted) running = true;
    all_accepted = all_accepted && outcome == Outcome::kAccepted;
  }
  if (prompt_marker) out << "\n";
  if (running) {
    const Outcome outcome =
        Send(client, options, MakePromptCommand(options, CommandAction::kStop, ""), out, err);
    all_accepted = all_accepted && outcome == Outcome::kAccepted;
  }
  return all_accepted ? 0 : 1;
}

}  // namespace kinema::msgs
