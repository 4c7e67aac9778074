// kinema_topic: list, echo and measure the rate of topics, like `ros2 topic`.
#include <iostream>

#include "msgs/runtime/program.h"
#include "msgs/runtime/shutdown_signal.h"
#include "msgs/tools/topic_tools.h"

int main(int argc, char** argv) {
  kinema::msgs::ShutdownSignal shutdown;  // first: the tools' threads inherit the signal mask
  CLI::App app(
      "Inspect kinema topics. Listens to the three nodes' default endpoints unless "
      "-e/--endpoint is given (repeatable).");
  app.require_subcommand(1);
  std::vector<std::string> endpoints;
  const auto add_endpoints = [&](CLI::App* sub) {
    sub->add_option("-e,--endpoint", endpoints, "publisher endpoint to connect to (repeatable)");
  };

  kinema::msgs::ListOptions list;
  CLI::App* list_cmd = app.add_subcommand("list", "topics seen, with type, rate and publisher");
  add_endpoints(list_cmd);
  list_cmd->add_option("-d,--duration", list.duration_s, "seconds to listen")
      ->check(CLI::PositiveNumber);

  kinema::msgs::EchoOptions echo;
  CLI::App* echo_cmd = app.add_subcommand("echo", "print the messages of a topic");
  echo_cmd->add_option("topic", echo.topic, "topic, e.g. motion/smpl")->required();
  add_endpoints(echo_cmd);
  echo_cmd->add_flag("--json", echo.json, "one JSON object per line");
  echo_cmd->add_option("-n,--count", echo.count, "stop after N messages");
  echo_cmd->add_flag("--full", echo.full_arrays, "print long arrays completely");
  echo_cmd->add_flag("--latest", echo.latest, "skip to the newest message when behind");
  echo_cmd->add_option("--timeout", echo.timeout_s,
                       "fail after this many seconds without a message");

  kinema::msgs::HzOptions hz;
  CLI::App* hz_cmd = app.add_subcommand("hz", "rate, jitter and losses of a topic");
  hz_cmd->add_option("topic", hz.topic, "topic, e.g. robot/frame")->required();
  add_endpoints(hz_cmd);
  hz_cmd->add_option("-w,--window", hz.window_s, "statistics window, s")
      ->check(CLI::PositiveNumber);
  hz_cmd->add_option("-d,--duration", hz.duration_s, "stop after this many seconds");

  const auto stop = [&] { return shutdown.Requested(); };
  return kinema::msgs::RunProgram("kinema_topic", app, argc, argv, [&] {
    zmq::context_t context;
    if (!endpoints.empty()) list.endpoints = echo.endpoints = hz.endpoints = endpoints;
    if (*list_cmd) return kinema::msgs::RunTopicList(context, list, stop, std::cout, std::cerr);
    if (*echo_cmd) return kinema::msgs::RunTopicEcho(context, echo, stop, std::cout, std::cerr);
    return kinema::msgs::RunTopicHz(context, hz, stop, std::cout, std::cerr);
  });
}
