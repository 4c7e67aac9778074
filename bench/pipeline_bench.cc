// pipeline_bench: the whole pipeline end to end — kinema_launch runs the three nodes from a
// launch file (real processes, real sockets), and this program plays the user.
//
//  * prompt -> first robot frame applied in the simulation: a start command is sent at T on
//    the host's steady clock; the sim node's status (published when it applies a stream's
//    first frame) carries that moment. p50/p95 over --starts streams, and the split into
//    generation (T -> first SmplFrame published) and retarget + sim playout (the rest; the
//    sim's playout delay, stream.delay_s, is part of it).
//  * a soak: one stream at 30 fps for --soak-seconds, a new prompt appended every
//    --append-every seconds; the generation node's underruns and the sim's missing and late
//    frames over the whole stream.
// Writes JSON on stdout; the nodes' output goes to RUN_DIR/launch.log.
//
//   cmake --build build --target pipeline_bench
//   build/bench/pipeline_bench > pipeline_bench.json                   # ~6 minutes
//   build/bench/pipeline_bench --soak-seconds 30 --starts 10            # a quick look
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "bench/child_process.h"
#include "msgs/motion_command.h"
#include "msgs/node_status.h"
#include "msgs/smpl_frame.h"
#include "msgs/topics.h"
#include "msgs/transport.h"

namespace {

namespace msgs = kinema::msgs;
using Clock = std::chrono::steady_clock;
using std::chrono::milliseconds;
using std::chrono::seconds;

const std::vector<std::string> kPrompts = {
    "a person walks forward",  "a person turns left",     "a person waves with the right hand",
    "a person jumps in place", "a person walks backward", "a person squats down"};

uint64_t SteadyNs() {
  return static_cast<uint64_t>(
      std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now().time_since_epoch())
          .count());
}

double Percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const double rank = p * (v.size() - 1);
  const size_t lo = static_cast<size_t>(rank);
  const size_t hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (rank - lo) * (v[hi] - v[lo]);
}

struct Client {
  Client(zmq::context_t& context, const std::string& run_dir)
      : commands(context, "ipc://" + run_dir + "/generation.cmd"),
        topics(context, {{"ipc://" + run_dir + "/sim.pub", "ipc://" + run_dir + "/generation.pub"},
                         {"sim/", "generation/status", "motion/smpl"}}) {}

  msgs::CommandReply Send(const msgs::MotionCommand& command) {
    for (int attempt = 0; attempt < 50; ++attempt) {
      if (std::optional<std::string> reply =
              commands.Request(msgs::Encode(command), milliseconds(200))) {
        return msgs::DecodeCommandReply(*reply);
      }
    }
    throw std::runtime_error("the generation node does not answer commands");
  }

  // Receives until `accept` returns true or `timeout` passes.
  template <typename Accept>
  bool WaitFor(Clock::duration timeout, Accept&& accept) {
    const auto deadline = Clock::now() + timeout;
    while (Clock::now() < deadline) {
      std::optional<msgs::ReceivedMessage> m = topics.Receive(milliseconds(20));
      if (m && m->topic == msgs::kSmplFrameTopic) {
        ++smpl_frames[msgs::DecodeSmplFrame(m->body).stream];
        continue;
      }
      if (m && accept(*m)) return true;
    }
    return false;
  }

  msgs::CommandClient commands;
  msgs::Subscriber topics;
  std::map<std::string, uint64_t> smpl_frames;  // SmplFrames seen per stream
};

msgs::MotionCommand Command(const std::string& stream, msgs::CommandAction action,
                            const std::string& text, uint64_t seed) {
  msgs::MotionCommand c;
  c.stream = stream;
  c.action = action;
  c.text = text;
  if (action != msgs::CommandAction::kStop) c.seed = seed;
  return c;
}

bool FinalReport(const msgs::ReceivedMessage& m, const std::string& stream, msgs::SimReport* out) {
  if (m.topic != msgs::kSimReportTopic) return false;
  msgs::SimReport r = msgs::DecodeSimReport(m.body);
  if (r.stream != stream || !r.final) return false;
  *out = std::move(r);
  return true;
}

double Metric(const msgs::SimReport& r, const std::string& name) {
  const auto it = r.metrics.find(name);
  return it == r.metrics.end() ? 0.0 : it->second;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app(
      "End-to-end pipeline benchmark: prompt -> first robot frame in the sim; 30 fps soak.");
  std::string launch_file = std::string(KINEMA_SOURCE_DIR) + "/launch/pipeline.yaml";
  std::string model, run_dir = "/tmp/kinema-pipeline-bench-" + std::to_string(getpid());
  int starts = 20;
  double soak_seconds = 300.0, append_every = 5.0, prompt_seconds = 1.0;
  app.add_option("--launch", launch_file, "launch file (default launch/pipeline.yaml)")
      ->check(CLI::ExistingFile);
  app.add_option("--model", model, "model config for the generation node (default: the file's)");
  app.add_option("--run-dir", run_dir, "sockets and the nodes' log");
  app.add_option("--starts", starts, "latency trials (default 20)")->check(CLI::PositiveNumber);
  app.add_option("--prompt-seconds", prompt_seconds, "motion per latency trial, s (default 1)")
      ->check(CLI::PositiveNumber);
  app.add_option("--soak-seconds", soak_seconds, "soak length, s (default 300; 0: none)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--append-every", append_every, "soak: a new prompt every N s (default 5)")
      ->check(CLI::PositiveNumber);
  CLI11_PARSE(app, argc, argv);

  std::filesystem::create_directories(run_dir);
  std::vector<std::string> launch = {std::string(KINEMA_NODES_DIR) + "/kinema_launch",
                                     launch_file,
                                     "--set",
                                     "run_dir=" + run_dir,
                                     "--set",
                                     "render=false",
                                     "--set",
                                     "report_dir=" + run_dir + "/reports"};
  if (!model.empty()) {
    launch.push_back("--set");
    launch.push_back("model=" + model);
  }
  nlohmann::json out;
  out["launch"] = launch;
  out["log"] = run_dir + "/launch.log";
  try {
    kinema::bench::ChildProcess pipeline(launch, run_dir + "/launch.log");
    zmq::context_t context;
    Client client(context, run_dir);
    // Up: both nodes' heartbeats seen (the retarget node sits between them).
    bool sim_up = false, generation_up = false;
    client.WaitFor(seconds(180), [&](const msgs::ReceivedMessage& m) {
      sim_up = sim_up || m.topic == "sim/status";
      generation_up = generation_up || m.topic == "generation/status";
      return sim_up && generation_up;
    });
    if (!sim_up || !generation_up) throw std::runtime_error("the pipeline did not come up");

    uint64_t applied_streams = 0;
    std::vector<double> total_ms, generation_ms, downstream_ms;
    for (int i = 0; i < starts; ++i) {
      const std::string stream = "latency-" + std::to_string(i);
      msgs::MotionCommand start =
          Command(stream, msgs::CommandAction::kStart, kPrompts[i % kPrompts.size()], i + 1);
      start.max_duration = static_cast<float>(prompt_seconds);
      const uint64_t sent = SteadyNs();
      const msgs::CommandReply reply = client.Send(start);
      if (!reply.accepted) throw std::runtime_error("start rejected: " + reply.reason);
      uint64_t applied = 0, source = 0;
      const bool seen = client.WaitFor(seconds(30), [&](const msgs::ReceivedMessage& m) {
        if (m.topic != "sim/status") return false;
        const auto extra = msgs::DecodeNodeStatus(m.body).counters.extra;
        const auto it = extra.find("streams_applied");
        if (it == extra.end() || it->second <= applied_streams) return false;
        applied_streams = it->second;
        applied = extra.at("first_frame_applied_t_mono_ns");
        source = extra.at("first_frame_source_t_mono_ns");
        return applied >= sent;
      });
      if (!seen) throw std::runtime_error(stream + ": no frame reached the sim in 30 s");
      total_ms.push_back((applied - sent) / 1e6);
      generation_ms.push_back((static_cast<double>(source) - sent) / 1e6);
      downstream_ms.push_back((static_cast<double>(applied) - source) / 1e6);
      client.Send(Command(stream, msgs::CommandAction::kStop, "", 0));
      msgs::SimReport report;
      client.WaitFor(seconds(30), [&](const msgs::ReceivedMessage& m) {
        return FinalReport(m, stream, &report);
      });
    }
    out["prompt_to_first_sim_frame_ms"] = {{"trials", total_ms.size()},
                                           {"p50", Percentile(total_ms, 0.5)},
                                           {"p95", Percentile(total_ms, 0.95)},
                                           {"max", Percentile(total_ms, 1.0)},
                                           {"target_p95", 250.0}};
    out["command_to_first_smpl_frame_ms"] = {{"p50", Percentile(generation_ms, 0.5)},
                                             {"p95", Percentile(generation_ms, 0.95)}};
    out["smpl_frame_to_sim_applied_ms"] = {{"p50", Percentile(downstream_ms, 0.5)},
                                           {"p95", Percentile(downstream_ms, 0.95)}};

    if (soak_seconds > 0) {
      // {underruns, late publishes} of the generation node.
      std::pair<uint64_t, uint64_t> lateness_before{0, 0}, lateness_after{0, 0};
      const auto read_lateness = [&](std::pair<uint64_t, uint64_t>* value) {
        return client.WaitFor(seconds(5), [&](const msgs::ReceivedMessage& m) {
          if (m.topic != "generation/status") return false;
          const auto extra = msgs::DecodeNodeStatus(m.body).counters.extra;
          value->first = extra.count("underruns") ? extra.at("underruns") : 0;
          value->second = extra.count("late_publishes") ? extra.at("late_publishes") : 0;
          return true;
        });
      };
      read_lateness(&lateness_before);
      const std::string stream = "soak";
      const auto begin = Clock::now();
      client.Send(Command(stream, msgs::CommandAction::kStart, kPrompts[0], 7));
      size_t next_prompt = 1;
      while (Clock::now() - begin < std::chrono::duration<double>(soak_seconds)) {
        client.WaitFor(std::chrono::duration_cast<Clock::duration>(
                           std::chrono::duration<double>(append_every)),
                       [](const msgs::ReceivedMessage&) { return false; });
        if (Clock::now() - begin >= std::chrono::duration<double>(soak_seconds)) break;
        const std::string& text = kPrompts[next_prompt % kPrompts.size()];
        client.Send(Command(stream, msgs::CommandAction::kAppend, text, 7 + next_prompt));
        ++next_prompt;
        std::fprintf(stderr, "[pipeline_bench] soak %.0f / %.0f s\n",
                     std::chrono::duration<double>(Clock::now() - begin).count(), soak_seconds);
      }
      client.Send(Command(stream, msgs::CommandAction::kStop, "", 0));
      msgs::SimReport report;
      const bool reported = client.WaitFor(seconds(60), [&](const msgs::ReceivedMessage& m) {
        return FinalReport(m, stream, &report);
      });
      read_lateness(&lateness_after);
      const double seconds_run = std::chrono::duration<double>(Clock::now() - begin).count();
      out["soak"] = {{"seconds", soak_seconds},
                     {"appended_prompts", next_prompt - 1},
                     {"final_report", reported},
                     {"wall_seconds", seconds_run},
                     {"smpl_frames_published", client.smpl_frames[stream]},
                     {"frames_validated_by_sim", report.frames},
                     {"generation_underruns", lateness_after.first - lateness_before.first},
                     {"generation_late_publishes", lateness_after.second - lateness_before.second},
                     {"sim_frames_missing", Metric(report, "input_frames_missing")},
                     {"sim_frames_late", Metric(report, "input_frames_late")},
                     {"sim_buffer_overflow", Metric(report, "input_buffer_overflow")},
                     {"sim_input_loss_fraction", Metric(report, "input_loss_fraction")}};
    }
    out["launcher_exit_status"] = pipeline.Stop();
  } catch (const std::exception& e) {
    out["error"] = e.what();
    std::printf("%s\n", out.dump(2).c_str());
    std::fprintf(stderr, "pipeline_bench: error: %s (the nodes' output: %s/launch.log)\n", e.what(),
                 run_dir.c_str());
    return 1;
  }
  std::printf("%s\n", out.dump(2).c_str());
  return 0;
}
