// The page's text messages (web/README.md, "Protocol"): JSON made from the topics' messages, and
// the requests a page sends, read with a clear reason for everything that is wrong with them.
#pragma once

#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "msgs/motion_command.h"
#include "msgs/node_status.h"

namespace kinema::web {

std::string HelloJson(bool read_only, const std::string& robot);
// A node's heartbeat as the page shows it; `restarts`: incarnations seen after the first.
std::string StatusJson(const msgs::NodeStatus& status, bool alive, double age_s, uint64_t restarts);
std::string ReportJson(const msgs::SimReport& report);
std::string SegmentJson(const std::string& stream, uint32_t segment, uint64_t first_frame,
                        const std::string& text);
std::string StreamEndJson(const std::string& stream, uint64_t frame, const std::string& reason);
std::string GapJson(const std::string& topic, const std::string& stream, uint64_t from_frame,
                    uint64_t to_frame);
std::string ReplyJson(double id, const msgs::CommandReply& reply);
std::string NoticeJson(const std::string& level, const std::string& text);
std::string ErrorJson(std::optional<double> id, const std::string& reason);
std::string PongJson(double id);

// A request the page sent.
struct PageRequest {
  enum class Kind { kCommand, kPing };
  Kind kind = Kind::kPing;
  double id = 0;                // the page's number, returned with the answer
  msgs::MotionCommand command;  // kCommand: checked against msgs' rules
};

// Why a request was refused, and its id when it had a readable one.
class PageRequestError : public std::runtime_error {
 public:
  PageRequestError(const std::string& reason, std::optional<double> id)
      : std::runtime_error(reason), id_(id) {}
  std::optional<double> id() const { return id_; }

 private:
  std::optional<double> id_;
};

// Reads one text message of a page. Throws PageRequestError naming what is wrong ("command.text:
// required for start", "not JSON: ...", "unknown type \"foo\"").
PageRequest ParsePageRequest(std::string_view text);

}  // namespace kinema::web
