// The sim node's two ways of running, behind the thin main nodes/sim_main.cc:
//
//  * RunSimNode (streaming): subscribes to robot/frame and the latched robot/description on the
//    retarget endpoint, plays each stream (up to stream.max_streams at once) in real time
//    (StreamPlayer) through a Validation of its own, and publishes SimReport on sim/report
//    (rolling every stream.report_period_s, and one final report per stream at its end: its eos
//    frame, stream.idle_timeout_s without frames ("producer lost"), or shutdown), plus the
//    NodeStatus heartbeat on sim/status, all on network.pub_endpoint. A stream ends once: later
//    frames of it are dropped and counted unless they start it again at frame 0 (a new stream).
//    A malformed message or a frame for another robot is counted (NodeStatus counters, the
//    report's input metrics) and dropped, never fatal. With output_dir set, each finished
//    stream's report files go to a folder of its own, <output_dir>/<stream>/ (then <stream>+2,
//    ... : never overwritten), written by a helper thread (with its own renderer) so the node
//    keeps receiving.
//
//  * RunValidate (batch): validates a recording (.kbag) or a CSV file as fast as possible,
//    stages in parallel on up to `threads` threads, and writes the report files.
//
// Exit statuses: 0 success (batch: the motion passed), 1 error, 3 batch: validated, and the
// verdict is FAIL.
#pragma once

#include <spdlog/logger.h>

#include <ostream>
#include <string>
#include <zmq.hpp>

#include "msgs/runtime/node_context.h"
#include "sim/sim_robot.h"

namespace kinema::sim {

inline constexpr int kExitVerdictFailed = 3;

struct ValidateOptions {
  std::string path;     // .kbag recording or .csv
  std::string out_dir;  // report folder; empty: print only
  std::string stream;   // recording: the stream to validate; empty: the first one
};
// Prints a one-line verdict and the failed checks to `out`, problems to `err`.
int RunValidate(const SimRobot& robot, const ValidateOptions& options, std::ostream& out,
                std::ostream& err, spdlog::logger& log);

// Runs until node.shutdown is requested. Returns 0 after a clean stop, 1 if the endpoints
// cannot be bound or connected.
int RunSimNode(const msgs::NodeContext& node, const SimRobot& robot);

}  // namespace kinema::sim
