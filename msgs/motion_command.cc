#include "msgs/motion_command.h"

#include "msgs/wire/reader.h"
#include "msgs/wire/writer.h"

namespace kinema::msgs {
namespace {

constexpr size_t kMaxStreamId = 256;
constexpr size_t kMaxText = 4096;
constexpr size_t kMaxEmbedding = 16384;
constexpr uint64_t kMaxSteps = 1000;
constexpr size_t kMaxSamplerName = 32;

}  // namespace

const char* CommandActionName(CommandAction action) {
  switch (action) {
    case CommandAction::kStart:
      return "start";
    case CommandAction::kAppend:
      return "append";
    case CommandAction::kStop:
      return "stop";
  }
  return "unknown";
}

std::string Encode(const MotionCommand& c) {
  wire::Writer w(MotionCommand::kType, MotionCommand::kVersion);
  w.String("stream", c.stream);
  w.String("action", CommandActionName(c.action));
  w.String("text", c.text);
  if (c.embedding) w.FloatArray("embedding", c.embedding->data(), c.embedding->size());
  if (c.seed) w.Uint("seed", *c.seed);
  if (c.guidance_scale) w.Float("guidance", *c.guidance_scale);
  if (c.sampling_steps) w.Uint("steps", *c.sampling_steps);
  if (c.sampler) w.String("sampler", *c.sampler);
  if (c.max_duration) w.Float("max_duration", *c.max_duration);
  if (!c.options_msgpack.empty()) w.Raw("options", c.options_msgpack);
  return w.Finish();
}

MotionCommand DecodeMotionCommand(std::string_view bytes) {
  const wire::Reader r(bytes, MotionCommand::kType, MotionCommand::kVersion);
  MotionCommand c;
  c.stream = r.String("stream", kMaxStreamId);
  if (c.stream.empty()) r.Fail("stream", "expected a non-empty stream id");
  const std::string action = r.String("action", 16);
  if (action == "start") {
    c.action = CommandAction::kStart;
  } else if (action == "append") {
    c.action = CommandAction::kAppend;
  } else if (action == "stop") {
    c.action = CommandAction::kStop;
  } else {
    r.Fail("action", "expected \"start\", \"append\" or \"stop\", found \"" + action + "\"");
  }
  c.text = r.Find("text") != nullptr ? r.String("text", kMaxText) : "";
  if (c.action != CommandAction::kStop && c.text.empty() && r.Find("embedding") == nullptr) {
    r.Fail("text", std::string("expected a prompt for \"") + action + "\", found none");
  }
  if (r.Find("embedding") != nullptr) {
    c.embedding = r.FloatVector("embedding", kMaxEmbedding, /*finite=*/true);
    if (c.embedding->empty()) r.Fail("embedding", "expected a non-empty array");
  }
  if (r.Find("seed") != nullptr) c.seed = r.Uint("seed");
  if (r.Find("guidance") != nullptr) {
    const float g = r.Float("guidance", /*finite=*/true);
    if (g < 0) r.Fail("guidance", "expected a scale >= 0, found " + std::to_string(g));
    c.guidance_scale = g;
  }
  if (r.Find("steps") != nullptr) {
    const uint64_t steps = r.Uint("steps");
    if (steps < 1 || steps > kMaxSteps) {
      r.Fail("steps",
             "expected 1 to " + std::to_string(kMaxSteps) + ", found " + std::to_string(steps));
    }
    c.sampling_steps = static_cast<uint32_t>(steps);
  }
  if (r.Find("sampler") != nullptr) {
    c.sampler = r.String("sampler", kMaxSamplerName);
    if (c.sampler->empty()) r.Fail("sampler", "expected a sampler name, found an empty string");
  }
  if (r.Find("max_duration") != nullptr) {
    // Checked as float32: a positive float64 below its smallest value would arrive as 0.
    const float d = r.Float("max_duration", /*finite=*/true);
    if (!(d > 0)) r.Fail("max_duration", "expected seconds > 0, found " + std::to_string(d));
    c.max_duration = d;
  }
  if (const msgpack::object* options = r.Find("options")) {
    if (options->type != msgpack::type::MAP) {
      r.Fail("options", "expected a map, found " + wire::Describe(*options));
    }
    c.options_msgpack = r.RawValue(*options);
  }
  return c;
}

std::string Encode(const CommandReply& reply) {
  wire::Writer w(CommandReply::kType, CommandReply::kVersion);
  w.Bool("accepted", reply.accepted);
  w.String("reason", reply.reason);
  w.String("stream", reply.stream);
  return w.Finish();
}

CommandReply DecodeCommandReply(std::string_view bytes) {
  const wire::Reader r(bytes, CommandReply::kType, CommandReply::kVersion);
  CommandReply reply;
  reply.accepted = r.Bool("accepted");
  reply.reason = r.String("reason", kMaxText);
  reply.stream = r.String("stream", kMaxStreamId);
  return reply;
}

}  // namespace kinema::msgs
