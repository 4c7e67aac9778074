// The generation node: the GenerationService behind its sockets.
//
//   motion/command (REP, MotionCommand -> CommandReply) ──▶ [GenerationService]
//                                                             └──▶ motion/smpl (SmplFrame)
//                                                             └──▶ generation/status (NodeStatus)
//
// One thread serves commands (a prompt's encoding takes as long as it takes there), another
// publishes frames when due and sends the 1 Hz heartbeat; the service's own thread generates.
// NodeStatus carries the standard counters (received = commands, published = frames sent on
// motion/smpl, decode_errors = malformed commands, dropped = malformed commands and frames the
// publisher refused) plus, under counters, the node's own: underruns, late_publishes,
// frames_discarded (generated ahead, not needed at a stop, a stream's end or its replacement),
// streams_active, streams_started, streams_failed, latents, frames_published, commands_rejected
// (every rejected request, those below included), requests_oversized (over msgs::kMaxRequestBytes)
// and requests_malformed (not one frame), both answered by the transport, capacity (the streams a
// start may bring it to) and streams_refused_capacity (msgs/README.md says what each counts). The
// state is "degraded" while underruns grow (generation behind real time) or a stream failed in the
// last heartbeat period.
#pragma once

#include <string>

#include "model/generation/generation_service.h"
#include "msgs/runtime/config.h"
#include "msgs/runtime/node_context.h"
#include "msgs/runtime/node_security.h"
#include "msgs/topics.h"

namespace kinema::model {

struct GenerationNodeConfig {
  std::string model;  // the model config file (model/README.md); empty: the shipped default
  int threads = 0;    // LibTorch intra-op threads; 0 = all cores
  // An offered sampling preset applied to the model (model/sampling/sampling_presets.h); empty:
  // none (the model config's sampler, steps and precision).
  std::string preset;
  std::string pub_endpoint = msgs::kGenerationPubEndpoint;          // bind: motion/smpl, status
  std::string command_endpoint = msgs::kGenerationCommandEndpoint;  // bind: motion/command
  bool allow_remote = false;  // permit binding non-loopback tcp addresses
  int send_hwm = 10000;       // messages queued per subscriber (batch pacing sends bursts)
  double heartbeat_period_s = 1.0;
  GenerationSettings generation;
  msgs::NodeSecurity security = {};  // CURVE on both sockets (msgs/runtime/node_security.h)
};

// Reads the sections "node" (model, preset, threads, pub_endpoint, command_endpoint, allow_remote,
// send_hwm, heartbeat_period_s) and "generation" (pacing: realtime|batch, buffer_frames,
// publish_lead_frames, max_streams, max_batch, default_duration_s, on_motion_end: idle|end,
// idle_prompt, capacity_margin; each key's meaning and default: GenerationSettings in
// model/generation/generation_service.h; a command's limits are the wire's, msgs/limits.h) and
// "security" (msgs/runtime/node_security.h).
// Throws msgs::ConfigError for unknown keys, wrong types and out-of-range values, naming them.
GenerationNodeConfig ParseGenerationNodeConfig(const msgs::Config& config,
                                               const std::string& source);

// Serves until node.shutdown is requested, then publishes a final "stopping" status. Returns
// the process exit status (0). Throws std::runtime_error / std::invalid_argument when an
// endpoint cannot be bound or is not allowed.
int RunGenerationNode(const msgs::NodeContext& node, GenerationService& service,
                      const GenerationNodeConfig& config);

}  // namespace kinema::model
