// robot_frames: starts a motion on a running Kinema pipeline and prints its robot frames.
// Subscribes to the retarget node's robot/frame first, then sends a MotionCommand "start" with
// the prompt to the generation node, prints the reply and N frames of the stream, sends "stop".
// Exit status: 0 done; 1 no reply, rejected or timed out; 2 bad command line.
#include <chrono>
#include <functional>
#include <iomanip>
#include <iostream>
#include <map>
#include <optional>
#include <sstream>
#include <string>
#include <zmq.hpp>

#include "msgs/motion_command.h"
#include "msgs/robot_description.h"
#include "msgs/topics.h"
#include "msgs/transport.h"

namespace {

namespace msgs = kinema::msgs;

constexpr char kUsage[] =
    "usage: robot_frames [--command ENDPOINT] [--frames ENDPOINT] [--count N (>= 1)]\n"
    "                    [--stream ID] [--seed N (>= 0)] [--timeout S (> 0)] PROMPT\n";

struct Options {
  std::string command_endpoint = msgs::kGenerationCommandEndpoint;  // the generation node's
  std::string frames_endpoint = msgs::kRetargetPubEndpoint;         // the retarget node's
  int count = 30;                                                   // robot frames to print
  std::string stream = "example";
  std::optional<uint64_t> seed;  // absent: the node chooses
  double timeout_s = 10;         // longest wait for a reply or the next robot frame, s
  std::string prompt;

  std::chrono::milliseconds timeout() const {
    return std::chrono::milliseconds(static_cast<int64_t>(timeout_s * 1000));
  }
};

// Parses all of `text` into `value`; false unless it is one number, not negative.
template <typename T>
bool Parse(const std::string& text, T& value) {
  std::istringstream in(text);
  return !text.empty() && text[0] != '-' && in >> value && in.eof();
}

// Fills `o` from options with a value each, then PROMPT; returns what is wrong, or "".
std::string ParseCommandLine(int argc, char** argv, Options& o) {
  using Value = const std::string&;  // each option stores its value, says if it is valid
  const std::map<std::string, std::function<bool(Value)>> options = {
      {"--command", [&](Value v) { return !(o.command_endpoint = v).empty(); }},
      {"--frames", [&](Value v) { return !(o.frames_endpoint = v).empty(); }},
      {"--stream", [&](Value v) { return !(o.stream = v).empty(); }},
      {"--count", [&](Value v) { return Parse(v, o.count) && o.count >= 1; }},
      {"--seed", [&](Value v) { return Parse(v, o.seed.emplace()); }},
      {"--timeout", [&](Value v) { return Parse(v, o.timeout_s) && o.timeout_s > 0; }}};
  if (argc % 2 != 0) return "expected options with a value each, then one PROMPT, last";
  for (int i = 1; i + 1 < argc; i += 2) {
    const auto option = options.find(argv[i]);
    if (option == options.end()) return "unknown option \"" + std::string(argv[i]) + "\"";
    const std::string value = argv[i + 1];
    if (!option->second(value)) return option->first + ": invalid value \"" + value + "\"";
  }
  o.prompt = argv[argc - 1];
  return "";
}

// Prints "robot_frames: <parts>" on stderr; returns exit status 1.
template <typename... Parts>
int Fail(const Parts&... parts) {
  (std::cerr << "robot_frames: " << ... << parts) << std::endl;
  return 1;
}

// Sends `command` and prints the reply; returns 0 if it was accepted.
int Send(msgs::CommandClient& client, const Options& o, const msgs::MotionCommand& command) {
  const std::string what = msgs::CommandActionName(command.action) + (" \"" + o.stream + "\"");
  const std::optional<std::string> bytes = client.Request(msgs::Encode(command), o.timeout());
  if (!bytes) {
    return Fail("no reply to ", what, " from ", o.command_endpoint, " within ", o.timeout_s,
                " s (is kinema_generation running there?)");
  }
  const msgs::CommandReply reply = msgs::DecodeCommandReply(*bytes);
  if (!reply.accepted) return Fail(what, " rejected: ", reply.reason);
  std::cout << what << ": accepted (" << reply.reason << ")" << std::endl;
  return 0;
}

// Prints o.count frames of our stream, one line each; 1 after a timeout or the stream's end.
int PrintFrames(msgs::Subscriber& sub, const Options& o) {
  for (int printed = 0; printed < o.count;) {
    const std::optional<msgs::ReceivedMessage> m = sub.Receive(o.timeout());
    if (!m) return Fail("no robot frame for ", o.timeout_s, " s, ", printed, " of ", o.count);
    if (m->topic != msgs::kRobotFrameTopic) continue;  // a longer topic with the same prefix
    const msgs::RobotFrame f = msgs::DecodeRobotFrame(m->body);
    if (f.stream != o.stream) continue;  // another client's stream
    const auto& p = f.root_position;     // m, Z up
    const auto& q = f.joint_positions;   // rad, in the description's joint order
    std::cout << f.stream << " frame " << f.frame << ": root (" << p[0] << ", " << p[1] << ", "
              << p[2] << ") m, q";
    for (size_t j = 0; j < q.size() && j < 6; ++j) std::cout << " " << q[j];
    std::cout << " ... rad" << std::endl;
    if (++printed < o.count && f.end_of_stream) return Fail("the stream ended after ", printed);
  }
  return 0;
}

int Run(const Options& o) {
  zmq::context_t context(1);
  msgs::Subscriber sub(context, {{o.frames_endpoint}, {std::string(msgs::kRobotFrameTopic)}});
  msgs::CommandClient client(context, o.command_endpoint);
  msgs::MotionCommand start, stop;
  start.stream = stop.stream = o.stream;
  start.text = o.prompt;
  start.seed = o.seed;
  stop.action = msgs::CommandAction::kStop;
  if (Send(client, o, start) != 0) return 1;
  const int frames_status = PrintFrames(sub, o);
  return Send(client, o, stop) != 0 ? 1 : frames_status;
}

}  // namespace

int main(int argc, char** argv) {
  Options options;
  if (const std::string problem = ParseCommandLine(argc, argv, options); !problem.empty()) {
    std::cerr << "robot_frames: error: " << problem << "\n" << kUsage;
    return 2;
  }
  std::cout << std::fixed << std::setprecision(3);
  try {
    return Run(options);
  } catch (const std::exception& e) {  // a malformed endpoint, a message that does not decode
    return Fail("error: ", e.what());
  }
}
