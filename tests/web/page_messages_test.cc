// The page's text messages (web/README.md, "Protocol"): the JSON made from the topics'
// messages, and the requests a page sends, read with a reason that names what is wrong.
#include "web/page_messages.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>

namespace kinema::web {
namespace {

using nlohmann::json;

// The PageRequestError that reading `text` throws; fails the test when there is none.
PageRequestError RefusalOf(const std::string& text) {
  try {
    ParsePageRequest(text);
  } catch (const PageRequestError& e) {
    return e;
  }
  ADD_FAILURE() << "accepted: " << text;
  return PageRequestError("", std::nullopt);
}

bool Contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

TEST(WebPageMessagesTest, CommandsOfEachActionAreRead) {
  const PageRequest start = ParsePageRequest(
      R"({"type": "command", "id": 3, "action": "start", "stream": "walk_1", "text": "walk"})");
  EXPECT_EQ(start.kind, PageRequest::Kind::kCommand);
  EXPECT_EQ(start.id, 3);
  EXPECT_EQ(start.command.action, msgs::CommandAction::kStart);
  EXPECT_EQ(start.command.stream, "walk_1");
  EXPECT_EQ(start.command.text, "walk");

  const PageRequest append = ParsePageRequest(
      R"({"type": "command", "id": 4.5, "action": "append", "stream": "walk_1",
          "text": "then turn left"})");
  EXPECT_EQ(append.command.action, msgs::CommandAction::kAppend);
  EXPECT_EQ(append.id, 4.5);
  EXPECT_EQ(append.command.text, "then turn left");

  const PageRequest stop =
      ParsePageRequest(R"({"type": "command", "id": 5, "action": "stop", "stream": "walk_1"})");
  EXPECT_EQ(stop.command.action, msgs::CommandAction::kStop);
  EXPECT_EQ(stop.command.text, "");

  const PageRequest ping = ParsePageRequest(R"({"type": "ping", "id": 9})");
  EXPECT_EQ(ping.kind, PageRequest::Kind::kPing);
  EXPECT_EQ(ping.id, 9);
}

TEST(WebPageMessagesTest, WhatIsNotAnObjectHasNoId) {
  const PageRequestError not_json = RefusalOf("{\"type\": \"ping\", \"id\": 1");
  EXPECT_TRUE(Contains(not_json.what(), "not JSON")) << not_json.what();
  EXPECT_FALSE(not_json.id().has_value());
  const PageRequestError array = RefusalOf("[1, 2]");
  EXPECT_TRUE(Contains(array.what(), "object")) << array.what();
  EXPECT_FALSE(array.id().has_value());
  EXPECT_FALSE(RefusalOf("\"ping\"").id().has_value());
}

TEST(WebPageMessagesTest, TheIdIsRequiredAndANumber) {
  const PageRequestError missing = RefusalOf(R"({"type": "ping"})");
  EXPECT_TRUE(Contains(missing.what(), "id")) << missing.what();
  EXPECT_TRUE(Contains(missing.what(), "required")) << missing.what();
  EXPECT_FALSE(missing.id().has_value());
  const PageRequestError text = RefusalOf(R"({"type": "ping", "id": "seven"})");
  EXPECT_TRUE(Contains(text.what(), "id")) << text.what();
  EXPECT_FALSE(text.id().has_value());
}

TEST(WebPageMessagesTest, RefusalsNameTheFieldAndKeepTheId) {
  const PageRequestError type = RefusalOf(R"({"type": "dance", "id": 4})");
  EXPECT_TRUE(Contains(type.what(), "unknown type \"dance\"")) << type.what();
  ASSERT_TRUE(type.id().has_value());
  EXPECT_EQ(*type.id(), 4);

  const PageRequestError no_type = RefusalOf(R"({"id": 2})");
  EXPECT_TRUE(Contains(no_type.what(), "type")) << no_type.what();
  EXPECT_EQ(no_type.id(), std::optional<double>(2));

  const PageRequestError action =
      RefusalOf(R"({"type": "command", "id": 5, "action": "jump", "stream": "s"})");
  EXPECT_TRUE(Contains(action.what(), "action")) << action.what();
  EXPECT_TRUE(Contains(action.what(), "jump")) << action.what();
  EXPECT_EQ(action.id(), std::optional<double>(5));

  const PageRequestError no_text =
      RefusalOf(R"({"type": "command", "id": 6, "action": "start", "stream": "s"})");
  EXPECT_TRUE(Contains(no_text.what(), "text")) << no_text.what();
  EXPECT_EQ(no_text.id(), std::optional<double>(6));

  const PageRequestError empty_text =
      RefusalOf(R"({"type": "command", "id": 7, "action": "append", "stream": "s", "text": ""})");
  EXPECT_TRUE(Contains(empty_text.what(), "text")) << empty_text.what();
  EXPECT_EQ(empty_text.id(), std::optional<double>(7));

  const PageRequestError no_stream = RefusalOf(R"({"type": "command", "id": 8, "action": "stop"})");
  EXPECT_TRUE(Contains(no_stream.what(), "stream")) << no_stream.what();

  const PageRequestError number_text =
      RefusalOf(R"({"type": "command", "id": 9, "action": "start", "stream": "s", "text": 12})");
  EXPECT_TRUE(Contains(number_text.what(), "text: expected a string")) << number_text.what();
}

TEST(WebPageMessagesTest, AStreamIdBreakingMsgsRulesIsRefusedNamingTheField) {
  const PageRequestError bad = RefusalOf(
      R"({"type": "command", "id": 10, "action": "start", "stream": "bad id!", "text": "walk"})");
  EXPECT_TRUE(Contains(bad.what(), "stream")) << bad.what();
  EXPECT_EQ(bad.id(), std::optional<double>(10));
  const PageRequestError dot = RefusalOf(
      R"({"type": "command", "id": 11, "action": "start", "stream": ".hidden", "text": "walk"})");
  EXPECT_TRUE(Contains(dot.what(), "stream")) << dot.what();
  const PageRequestError control = RefusalOf(
      R"({"type": "command", "id": 12, "action": "start", "stream": "s", "text": "wa\u0007lk"})");
  EXPECT_TRUE(Contains(control.what(), "text")) << control.what();
}

TEST(WebPageMessagesTest, ReportHasNullForNanMetricsAndTheLimitsWithTheirOps) {
  msgs::SimReport report;
  report.stream = "walk_1";
  report.seq = 4;
  report.frames = 120;
  report.final = true;
  report.passed = false;
  report.end_reason = "end of stream";
  report.metrics = {{"max_penetration_m", 0.004},
                    {"min_support_ratio", 0.2},
                    {"jerk", std::numeric_limits<double>::quiet_NaN()},
                    {"far", std::numeric_limits<double>::infinity()}};
  report.checks = {{"penetration", true}, {"support", false}};
  report.rules = {{"penetration", {"max_penetration_m", 0.01, true, false}},
                  {"support", {"min_support_ratio", 0.5, false, true}}};
  const json j = json::parse(ReportJson(report));
  EXPECT_EQ(j["type"], "report");
  EXPECT_EQ(j["stream"], "walk_1");
  EXPECT_EQ(j["seq"], 4);
  EXPECT_EQ(j["frames"], 120);
  EXPECT_EQ(j["final"], true);
  EXPECT_EQ(j["passed"], false);
  EXPECT_EQ(j["end_reason"], "end of stream");
  EXPECT_TRUE(j["metrics"]["jerk"].is_null());
  EXPECT_TRUE(j["metrics"]["far"].is_null());
  EXPECT_DOUBLE_EQ(j["metrics"]["max_penetration_m"].get<double>(), 0.004);
  EXPECT_EQ(j["checks"]["penetration"], true);
  EXPECT_EQ(j["checks"]["support"], false);
  EXPECT_EQ(j["limits"]["penetration"]["metric"], "max_penetration_m");
  EXPECT_DOUBLE_EQ(j["limits"]["penetration"]["threshold"].get<double>(), 0.01);
  EXPECT_EQ(j["limits"]["penetration"]["op"], "<=");
  EXPECT_EQ(j["limits"]["penetration"]["advisory"], false);
  EXPECT_EQ(j["limits"]["support"]["op"], ">=");
  EXPECT_EQ(j["limits"]["support"]["advisory"], true);
}

TEST(WebPageMessagesTest, StatusOfALostNodeSaysLost) {
  msgs::NodeStatus s;
  s.node = "generation";
  s.pid = 1234;
  s.state = msgs::NodeState::kRunning;
  s.uptime_s = 12.5;
  s.counters.received = 3;
  s.counters.dropped = 1;
  s.counters.extra["underruns"] = 2;
  s.last_errors["decode"] = "bad bytes";
  const json alive = json::parse(StatusJson(s, true, 0.25, 2));
  EXPECT_EQ(alive["type"], "status");
  EXPECT_EQ(alive["node"], "generation");
  EXPECT_EQ(alive["state"], "running");
  EXPECT_EQ(alive["alive"], true);
  EXPECT_DOUBLE_EQ(alive["age_s"].get<double>(), 0.25);
  EXPECT_DOUBLE_EQ(alive["uptime_s"].get<double>(), 12.5);
  EXPECT_EQ(alive["pid"], 1234);
  EXPECT_EQ(alive["restarts"], 2);
  EXPECT_EQ(alive["counters"]["received"], 3);
  EXPECT_EQ(alive["counters"]["dropped"], 1);
  EXPECT_EQ(alive["counters"]["underruns"], 2);
  EXPECT_EQ(alive["errors"]["decode"], "bad bytes");

  const json lost = json::parse(StatusJson(s, false, 4.0, 0));
  EXPECT_EQ(lost["state"], "lost");
  EXPECT_EQ(lost["alive"], false);
  EXPECT_DOUBLE_EQ(lost["age_s"].get<double>(), 4.0);
}

TEST(WebPageMessagesTest, TheOtherMessagesCarryTheirFields) {
  const json hello = json::parse(HelloJson(true, "unitree_g1"));
  EXPECT_EQ(
      hello,
      json({{"type", "hello"}, {"version", 1}, {"read_only", true}, {"robot", "unitree_g1"}}));
  const json segment = json::parse(SegmentJson("s", 2, 40, "turn left"));
  EXPECT_EQ(segment, json({{"type", "segment"},
                           {"stream", "s"},
                           {"segment", 2},
                           {"first_frame", 40},
                           {"text", "turn left"}}));
  const json end = json::parse(StreamEndJson("s", 99, "replaced"));
  EXPECT_EQ(end,
            json({{"type", "stream_end"}, {"stream", "s"}, {"frame", 99}, {"reason", "replaced"}}));
  const json gap = json::parse(GapJson("robot/frame", "s", 3, 5));
  EXPECT_EQ(gap, json({{"type", "gap"},
                       {"topic", "robot/frame"},
                       {"stream", "s"},
                       {"from_frame", 3},
                       {"to_frame", 5}}));
  const json reply = json::parse(ReplyJson(7, {true, "note", "s", {"zorp", "blick"}}));
  EXPECT_EQ(reply["type"], "reply");
  EXPECT_EQ(reply["id"], 7);
  EXPECT_EQ(reply["accepted"], true);
  EXPECT_EQ(reply["reason"], "note");
  EXPECT_EQ(reply["stream"], "s");
  EXPECT_EQ(reply["unknown_words"], json({"zorp", "blick"}));
  EXPECT_EQ(json::parse(ReplyJson(1, {}))["unknown_words"], json::array());
  EXPECT_EQ(json::parse(NoticeJson("warn", "careful")),
            json({{"type", "notice"}, {"level", "warn"}, {"text", "careful"}}));
  EXPECT_EQ(json::parse(ErrorJson(3, "bad")),
            json({{"type", "error"}, {"id", 3}, {"reason", "bad"}}));
  EXPECT_FALSE(json::parse(ErrorJson(std::nullopt, "bad")).contains("id"));
  EXPECT_EQ(json::parse(PongJson(8)), json({{"type", "pong"}, {"id", 8}}));
}

TEST(WebPageMessagesTest, InvalidUtf8FromATopicIsReplacedNotThrown) {
  const json notice = json::parse(NoticeJson("error", std::string("bad \xff byte")));
  EXPECT_EQ(notice["text"], "bad \xEF\xBF\xBD byte");
}

}  // namespace
}  // namespace kinema::web
