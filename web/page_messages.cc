#include "web/page_messages.h"

#include <cmath>
#include <nlohmann/json.hpp>

#include "msgs/decode_error.h"

namespace kinema::web {
namespace {

using nlohmann::json;

std::string Dump(const json& j) {
  // Strings come from decoded messages (valid UTF-8), but a replacement is safer than a throw.
  return j.dump(-1, ' ', false, json::error_handler_t::replace);
}

json Number(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

}  // namespace

std::string HelloJson(bool read_only, const std::string& robot) {
  return Dump({{"type", "hello"}, {"version", 1}, {"read_only", read_only}, {"robot", robot}});
}

std::string StatusJson(const msgs::NodeStatus& status, bool alive, double age_s,
                       uint64_t restarts) {
  json counters = {{"received", status.counters.received},
                   {"published", status.counters.published},
                   {"dropped", status.counters.dropped},
                   {"decode_errors", status.counters.decode_errors}};
  for (const auto& [name, value] : status.counters.extra) counters[name] = value;
  json errors = json::object();
  for (const auto& [kind, text] : status.last_errors) errors[kind] = text;
  return Dump({{"type", "status"},
               {"node", status.node},
               {"state", alive ? msgs::NodeStateName(status.state) : "lost"},
               {"alive", alive},
               {"age_s", Number(age_s)},
               {"uptime_s", Number(status.uptime_s)},
               {"pid", status.pid},
               {"restarts", restarts},
               {"counters", counters},
               {"errors", errors}});
}

std::string ReportJson(const msgs::SimReport& report) {
  json metrics = json::object();
  for (const auto& [name, value] : report.metrics) metrics[name] = Number(value);
  json checks = json::object();
  for (const auto& [name, passed] : report.checks) checks[name] = passed;
  json limits = json::object();
  for (const auto& [name, rule] : report.rules) {
    limits[name] = {{"metric", rule.metric},
                    {"threshold", Number(rule.threshold)},
                    {"op", rule.at_most ? "<=" : ">="},
                    {"advisory", rule.advisory}};
  }
  return Dump({{"type", "report"},
               {"stream", report.stream},
               {"seq", report.seq},
               {"frames", report.frames},
               {"final", report.final},
               {"passed", report.passed},
               {"end_reason", report.end_reason},
               {"metrics", metrics},
               {"checks", checks},
               {"limits", limits}});
}

std::string SegmentJson(const std::string& stream, uint32_t segment, uint64_t first_frame,
                        const std::string& text) {
  return Dump({{"type", "segment"},
               {"stream", stream},
               {"segment", segment},
               {"first_frame", first_frame},
               {"text", text}});
}

std::string StreamEndJson(const std::string& stream, uint64_t frame, const std::string& reason) {
  return Dump({{"type", "stream_end"}, {"stream", stream}, {"frame", frame}, {"reason", reason}});
}

std::string GapJson(const std::string& topic, const std::string& stream, uint64_t from_frame,
                    uint64_t to_frame) {
  return Dump({{"type", "gap"},
               {"topic", topic},
               {"stream", stream},
               {"from_frame", from_frame},
               {"to_frame", to_frame}});
}

std::string ReplyJson(double id, const msgs::CommandReply& reply) {
  return Dump({{"type", "reply"},
               {"id", id},
               {"accepted", reply.accepted},
               {"reason", reply.reason},
               {"stream", reply.stream},
               {"unknown_words", reply.unknown_words}});
}

std::string NoticeJson(const std::string& level, const std::string& text) {
  return Dump({{"type", "notice"}, {"level", level}, {"text", text}});
}

std::string ErrorJson(std::optional<double> id, const std::string& reason) {
  json j = {{"type", "error"}, {"reason", reason}};
  if (id) j["id"] = *id;
  return Dump(j);
}

std::string PongJson(double id) { return Dump({{"type", "pong"}, {"id", id}}); }

PageRequest ParsePageRequest(std::string_view text) {
  json j;
  try {
    j = json::parse(text);
  } catch (const json::parse_error& e) {
    throw PageRequestError(std::string("not JSON: ") + e.what(), std::nullopt);
  }
  if (!j.is_object()) throw PageRequestError("expected a JSON object", std::nullopt);
  std::optional<double> id;
  if (j.contains("id")) {
    if (!j["id"].is_number() || !std::isfinite(j["id"].get<double>())) {
      throw PageRequestError("id: expected a number", std::nullopt);
    }
    id = j["id"].get<double>();
  }
  const auto string_field = [&](const char* key, bool required) -> std::string {
    if (!j.contains(key)) {
      if (required) throw PageRequestError(std::string(key) + ": required", id);
      return "";
    }
    if (!j[key].is_string()) throw PageRequestError(std::string(key) + ": expected a string", id);
    return j[key].get<std::string>();
  };
  const std::string type = string_field("type", true);
  if (!id) throw PageRequestError("id: required", std::nullopt);
  PageRequest request;
  request.id = *id;
  if (type == "ping") {
    request.kind = PageRequest::Kind::kPing;
    return request;
  }
  if (type != "command") {
    throw PageRequestError("unknown type \"" + type + "\" (expected command or ping)", id);
  }
  request.kind = PageRequest::Kind::kCommand;
  msgs::MotionCommand& c = request.command;
  const std::string action = string_field("action", true);
  if (action == "start") {
    c.action = msgs::CommandAction::kStart;
  } else if (action == "append") {
    c.action = msgs::CommandAction::kAppend;
  } else if (action == "stop") {
    c.action = msgs::CommandAction::kStop;
  } else {
    throw PageRequestError("action: expected start, append or stop, found \"" + action + "\"", id);
  }
  c.stream = string_field("stream", true);
  c.text = string_field("text", c.action != msgs::CommandAction::kStop);
  try {
    msgs::CheckMotionCommand(c);
  } catch (const msgs::DecodeError& e) {
    throw PageRequestError(e.what(), id);
  }
  return request;
}

}  // namespace kinema::web
