// The wire contract's limits, in one place: the decoders (msgs/*.cc), the transport and the
// nodes use these constants, and msgs/README.md ("Limits") states each of them once; the test
// tests/msgs/messages_test.cc checks that table against this file.
//
// A stream id is also a file name on every node (the sim writes its report to a folder of that
// name): 1 to kMaxStreamIdBytes bytes of ASCII letters, digits, '_', '-' and '.', not starting
// with '.' or '-' (msgs/text_rules.h checks it).
#pragma once

#include <cstddef>
#include <cstdint>

namespace kinema::msgs {

// ---- motion_command ---------------------------------------------------------------------------
inline constexpr size_t kMaxPromptBytes = 1024;       // `text`: a prompt, UTF-8
inline constexpr size_t kMaxEmbeddingValues = 16384;  // `embedding`: values of a text feature
inline constexpr uint64_t kMaxSamplingSteps = 1000;   // `steps`: diffusion steps per latent, >= 1
inline constexpr size_t kMaxSamplerNameBytes = 32;    // `sampler`: its name, >= 1 byte
inline constexpr double kMaxGuidanceScale = 20;       // `guidance`: classifier-free scale, >= 0
inline constexpr double kMaxDurationSeconds = 600;    // `max_duration`: seconds of one prompt, > 0

// ---- command_reply ----------------------------------------------------------------------------
inline constexpr size_t kMaxReasonBytes = 4096;  // `reason`
// `unknown_words`: entries (each at most kMaxPromptBytes), as many as a prompt can hold.
inline constexpr size_t kMaxUnknownWords = kMaxPromptBytes / 2;

// ---- requests (motion/command) ----------------------------------------------------------------
// A request larger than this is answered with a rejection naming both sizes.
inline constexpr size_t kMaxRequestBytes = 1 << 20;
// The command socket's ZMQ_MAXMSGSIZE: ZeroMQ drops the connection of a client whose request
// is larger, before the node sees it, so such a request gets no reply; CommandClient refuses to
// send one.
inline constexpr size_t kMaxRequestFrameBytes = 64 << 20;

// ---- every message ----------------------------------------------------------------------------
inline constexpr size_t kMaxStreamIdBytes = 64;     // `stream`, in every message that has one
inline constexpr size_t kMaxNameBytes = 256;        // names: node, robot, joints, model_hash, ...
inline constexpr size_t kMaxRobotJoints = 256;      // joints of a robot_description / robot_frame
inline constexpr size_t kMaxErrorTextBytes = 4096;  // a node_status `errors` value
inline constexpr size_t kMaxEndReasonBytes = 1024;  // `end_reason`: why a stream ended
inline constexpr size_t kMaxMapEntries = 1024;      // counters, errors, metrics, checks, topics
inline constexpr size_t kMaxKeyBytes = 256;         // a map key
inline constexpr size_t kMaxNestingDepth = 8;       // maps and arrays inside each other
// A subscriber's ZMQ_MAXMSGSIZE (SubscriberOptions): ZeroMQ drops larger published frames.
inline constexpr size_t kMaxPublishedMessageBytes = 4 << 20;

}  // namespace kinema::msgs
