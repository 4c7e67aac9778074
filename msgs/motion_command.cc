#include "msgs/motion_command.h"

#include <cmath>
#include <cstdio>

#include "msgs/limits.h"
#include "msgs/text_rules.h"
#include "msgs/wire/reader.h"
#include "msgs/wire/writer.h"

namespace kinema::msgs {
namespace {

constexpr size_t kMaxActionName = 16;

// A DecodeError for `key` of a motion_command.
[[noreturn]] void Fail(const std::string& key, const std::string& problem) {
  throw DecodeError(std::string(MotionCommand::kType) + "." + key, problem);
}

std::string Number(double value) {
  char text[32];
  std::snprintf(text, sizeof(text), "%g", value);
  return text;
}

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
  c.stream = r.String("stream", kMaxStreamIdBytes);
  const std::string action = r.String("action", kMaxActionName);
  if (action == "start") {
    c.action = CommandAction::kStart;
  } else if (action == "append") {
    c.action = CommandAction::kAppend;
  } else if (action == "stop") {
    c.action = CommandAction::kStop;
  } else {
    r.Fail("action",
           "expected \"start\", \"append\" or \"stop\", found \"" + wire::Printable(action) + "\"");
  }
  c.text = r.Find("text") != nullptr ? r.String("text", kMaxPromptBytes) : "";
  if (r.Find("embedding") != nullptr) {
    c.embedding = r.FloatVector("embedding", kMaxEmbeddingValues, /*finite=*/true);
  }
  if (r.Find("seed") != nullptr) c.seed = r.Uint("seed");
  if (r.Find("guidance") != nullptr) c.guidance_scale = r.Float("guidance", /*finite=*/true);
  if (r.Find("steps") != nullptr) {
    const uint64_t steps = r.Uint("steps");
    if (steps < 1 || steps > kMaxSamplingSteps) {
      r.Fail("steps", "expected 1 to " + std::to_string(kMaxSamplingSteps) + ", found " +
                          std::to_string(steps));
    }
    c.sampling_steps = static_cast<uint32_t>(steps);
  }
  if (r.Find("sampler") != nullptr) c.sampler = r.String("sampler", kMaxSamplerNameBytes);
  // Checked as float32: a positive float64 below its smallest value would arrive as 0.
  if (r.Find("max_duration") != nullptr) c.max_duration = r.Float("max_duration", true);
  if (const msgpack::object* options = r.Find("options")) {
    if (options->type != msgpack::type::MAP) {
      r.Fail("options", "expected a map, found " + wire::Describe(*options));
    }
    c.options_msgpack = r.RawValue(*options);
  }
  CheckMotionCommand(c);
  return c;
}

void CheckMotionCommand(const MotionCommand& c) {
  if (std::string problem = StreamIdProblem(c.stream); !problem.empty()) Fail("stream", problem);
  if (std::string problem = PromptProblem(c.text); !problem.empty()) Fail("text", problem);
  if (c.action != CommandAction::kStop && c.text.empty() && !c.embedding) {
    Fail("text",
         std::string("expected a prompt for \"") + CommandActionName(c.action) + "\", found none");
  }
  if (c.embedding) {
    if (c.embedding->empty()) Fail("embedding", "expected a non-empty array");
    if (c.embedding->size() > kMaxEmbeddingValues) {
      Fail("embedding", "expected at most " + std::to_string(kMaxEmbeddingValues) +
                            " values, found " + std::to_string(c.embedding->size()));
    }
    for (size_t i = 0; i < c.embedding->size(); ++i) {
      if (!std::isfinite((*c.embedding)[i])) {
        Fail("embedding", "element " + std::to_string(i) + ": expected a finite number, found " +
                              Number((*c.embedding)[i]));
      }
    }
  }
  if (c.guidance_scale && !(*c.guidance_scale >= 0 && *c.guidance_scale <= kMaxGuidanceScale)) {
    Fail("guidance", "expected a guidance scale from 0 to " + Number(kMaxGuidanceScale) +
                         ", found " + Number(*c.guidance_scale));
  }
  if (c.sampling_steps && (*c.sampling_steps < 1 || *c.sampling_steps > kMaxSamplingSteps)) {
    Fail("steps", "expected 1 to " + std::to_string(kMaxSamplingSteps) + ", found " +
                      std::to_string(*c.sampling_steps));
  }
  if (c.sampler) {
    if (c.sampler->empty()) Fail("sampler", "expected a sampler name, found an empty string");
    if (c.sampler->size() > kMaxSamplerNameBytes) {
      Fail("sampler", "expected at most " + std::to_string(kMaxSamplerNameBytes) +
                          " bytes, found " + std::to_string(c.sampler->size()));
    }
    if (std::string problem = Utf8Problem(*c.sampler); !problem.empty()) Fail("sampler", problem);
  }
  if (c.max_duration && !(*c.max_duration > 0 && *c.max_duration <= kMaxDurationSeconds)) {
    Fail("max_duration", "expected seconds > 0 and at most " + Number(kMaxDurationSeconds) +
                             ", found " + Number(*c.max_duration));
  }
}

std::string Encode(const CommandReply& reply) {
  wire::Writer w(CommandReply::kType, CommandReply::kVersion);
  w.Bool("accepted", reply.accepted);
  w.String("reason", reply.reason);
  w.String("stream", reply.stream);
  if (!reply.unknown_words.empty()) w.StringArray("unknown_words", reply.unknown_words);
  return w.Finish();
}

CommandReply DecodeCommandReply(std::string_view bytes) {
  const wire::Reader r(bytes, CommandReply::kType, CommandReply::kVersion);
  CommandReply reply;
  reply.accepted = r.Bool("accepted");
  reply.reason = r.String("reason", kMaxReasonBytes);
  reply.stream = r.String("stream", kMaxStreamIdBytes);
  // Empty when the command could not be decoded; else the command's stream id.
  if (std::string problem = StreamIdProblem(reply.stream);
      !reply.stream.empty() && !problem.empty()) {
    r.Fail("stream", problem);
  }
  if (r.Find("unknown_words") != nullptr) {
    reply.unknown_words = r.StringVector("unknown_words", kMaxUnknownWords, kMaxPromptBytes);
  }
  return reply;
}

}  // namespace kinema::msgs
