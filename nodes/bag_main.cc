// kinema_bag: record topics to a file, play them back, summarise a recording (`ros2 bag`).
#include <iostream>

#include "msgs/runtime/program.h"
#include "msgs/runtime/shutdown_signal.h"
#include "msgs/tools/bag_tools.h"

int main(int argc, char** argv) {
  kinema::msgs::ShutdownSignal shutdown;  // first: threads inherit the blocked signals
  CLI::App app("Record and play back kinema topics.");
  app.require_subcommand(1);
  app.footer(
      "Exit status: 0 success, 1 failure (info and play: also a damaged recording, one whose "
      "records had to be skipped, unless --force), 2 bad command line.");

  kinema::msgs::RecordOptions record;
  CLI::App* record_cmd = app.add_subcommand("record", "record messages to a file until Ctrl-C");
  record_cmd->add_option("file", record.path, "output recording, e.g. run.kbag")->required();
  record_cmd->add_option("-e,--endpoint", record.endpoints, "publisher endpoint (repeatable)");
  record_cmd->add_option("-t,--topic", record.topics, "topic prefix to record (repeatable)");
  record_cmd->add_option("-d,--duration", record.duration_s, "stop after this many seconds");
  record_cmd->add_option("-n,--count", record.max_messages, "stop after this many messages");

  kinema::msgs::PlayOptions play;
  CLI::App* play_cmd = app.add_subcommand("play", "publish a recording with its original timing");
  play_cmd->add_option("file", play.path, "recording to play")
      ->required()
      ->check(CLI::ExistingFile);
  play_cmd->add_option("--endpoint", play.endpoint, "endpoint to publish on (bind)");
  play_cmd->add_flag("--allow-remote", play.allow_remote, "allow a non-loopback tcp endpoint");
  play_cmd->add_option("-r,--rate", play.rate, "time scale (2 = twice as fast)");
  play_cmd->add_flag("--fast", play.fast, "as fast as possible");
  play_cmd->add_flag("-l,--loop", play.loop, "start over at the end");
  play_cmd->add_option("-t,--topic", play.topics, "topic prefix to play (repeatable)");
  play_cmd->add_option("--wait-subscribers", play.wait_subscribers,
                       "wait for this many subscribers first (0 = don't wait)");
  play_cmd->add_option("--wait-timeout", play.wait_timeout_s, "seconds to wait for them");
  play_cmd->add_flag("--force", play.force,
                     "play a damaged recording's intact records (refused otherwise)");

  kinema::msgs::InfoOptions info;
  CLI::App* info_cmd = app.add_subcommand(
      "info", "summarise a recording; exits 1 if it is damaged (records had to be skipped)");
  info_cmd->add_option("file", info.path, "recording")->required()->check(CLI::ExistingFile);
  info_cmd->add_flag("--force", info.force, "exit 0 for a damaged recording too");

  const auto stop = [&] { return shutdown.Requested(); };
  return kinema::msgs::RunProgram("kinema_bag", app, argc, argv, [&] {
    zmq::context_t context;
    if (*record_cmd) return kinema::msgs::RunRecord(context, record, stop, std::cout, std::cerr);
    if (*play_cmd) return kinema::msgs::RunPlay(context, play, stop, std::cout, std::cerr);
    return kinema::msgs::RunBagInfo(info, std::cout, std::cerr);
  });
}
