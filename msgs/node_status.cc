#include "msgs/node_status.h"

#include "msgs/limits.h"
#include "msgs/wire/reader.h"
#include "msgs/wire/writer.h"

namespace kinema::msgs {
namespace {

constexpr NodeState kStates[] = {NodeState::kStarting, NodeState::kRunning, NodeState::kDegraded,
                                 NodeState::kStopping, NodeState::kError};

}  // namespace

const char* NodeStateName(NodeState state) {
  switch (state) {
    case NodeState::kStarting:
      return "starting";
    case NodeState::kRunning:
      return "running";
    case NodeState::kDegraded:
      return "degraded";
    case NodeState::kStopping:
      return "stopping";
    case NodeState::kError:
      return "error";
  }
  return "unknown";
}

std::string Encode(const NodeStatus& s) {
  wire::Writer w(NodeStatus::kType, NodeStatus::kVersion);
  w.String("node", s.node);
  w.Uint("pid", s.pid);
  w.String("state", NodeStateName(s.state));
  w.Double("uptime", s.uptime_s);
  w.Uint("seq", s.seq);
  w.Int("t_wall", s.t_wall_ns);
  std::map<std::string, uint64_t> counters = s.counters.extra;
  counters["received"] = s.counters.received;
  counters["published"] = s.counters.published;
  counters["dropped"] = s.counters.dropped;
  counters["decode_errors"] = s.counters.decode_errors;
  w.UintMap("counters", counters);
  w.StringMap("errors", s.last_errors);
  w.String("endpoint", s.endpoint);
  w.StringArray("topics", s.topics);
  w.Uint("incarnation", s.incarnation);
  return w.Finish();
}

NodeStatus DecodeNodeStatus(std::string_view bytes) {
  const wire::Reader r(bytes, NodeStatus::kType, NodeStatus::kVersion);
  NodeStatus s;
  s.node = r.String("node", kMaxNameBytes);
  const uint64_t pid = r.Uint("pid");
  if (pid > UINT32_MAX) r.Fail("pid", "expected a process id, found " + std::to_string(pid));
  s.pid = static_cast<uint32_t>(pid);
  const std::string state = r.String("state", 32);
  bool known = false;
  for (NodeState candidate : kStates) {
    if (state == NodeStateName(candidate)) {
      s.state = candidate;
      known = true;
    }
  }
  if (!known) {
    r.Fail("state",
           "expected starting, running, degraded, stopping or error, found \"" + state + "\"");
  }
  s.uptime_s = r.Number("uptime", /*finite=*/true);
  s.seq = r.Uint("seq");
  s.t_wall_ns = r.Int("t_wall");
  std::map<std::string, uint64_t> counters = r.UintMap("counters", kMaxMapEntries);
  const auto counter = [&](const char* name) {
    const auto it = counters.find(name);
    if (it == counters.end()) r.Fail(std::string("counters.") + name, "missing required key");
    return it->second;
  };
  s.counters.received = counter("received");
  s.counters.published = counter("published");
  s.counters.dropped = counter("dropped");
  s.counters.decode_errors = counter("decode_errors");
  for (const char* standard : {"received", "published", "dropped", "decode_errors"}) {
    counters.erase(standard);
  }
  s.counters.extra = std::move(counters);
  s.last_errors = r.StringMap("errors", kMaxMapEntries, kMaxErrorTextBytes);
  s.endpoint = r.String("endpoint", kMaxNameBytes);
  s.topics = r.StringVector("topics", kMaxMapEntries, kMaxNameBytes);
  if (r.Find("incarnation") != nullptr) s.incarnation = r.Uint("incarnation");
  return s;
}

std::string Encode(const SimReport& report) {
  wire::Writer w(SimReport::kType, SimReport::kVersion);
  w.String("stream", report.stream);
  w.Uint("seq", report.seq);
  w.Int("t_wall", report.t_wall_ns);
  w.Uint("frames", report.frames);
  w.Bool("final", report.final);
  w.Bool("passed", report.passed);
  w.DoubleMap("metrics", report.metrics);
  w.BoolMap("checks", report.checks);
  if (!report.end_reason.empty()) w.String("end_reason", report.end_reason);
  if (!report.rules.empty()) {
    std::map<std::string, double> thresholds;
    std::map<std::string, std::string> metrics;
    std::vector<std::string> at_least, advisory;
    for (const auto& [check, rule] : report.rules) {
      thresholds[check] = rule.threshold;
      metrics[check] = rule.metric;
      if (!rule.at_most) at_least.push_back(check);
      if (rule.advisory) advisory.push_back(check);
    }
    w.DoubleMap("thresholds", thresholds);
    w.StringMap("threshold_metrics", metrics);
    w.StringArray("at_least", at_least);
    w.StringArray("advisory", advisory);
  }
  w.Uint("incarnation", report.incarnation);
  return w.Finish();
}

SimReport DecodeSimReport(std::string_view bytes) {
  const wire::Reader r(bytes, SimReport::kType, SimReport::kVersion);
  SimReport report;
  report.stream = r.StreamId("stream");
  report.seq = r.Uint("seq");
  report.t_wall_ns = r.Int("t_wall");
  report.frames = r.Uint("frames");
  report.final = r.Bool("final");
  report.passed = r.Bool("passed");
  report.metrics = r.DoubleMap("metrics", kMaxMapEntries);
  report.checks = r.BoolMap("checks", kMaxMapEntries);
  if (r.Find("end_reason") != nullptr) {
    report.end_reason = r.String("end_reason", kMaxEndReasonBytes);
  }
  if (r.Find("thresholds") != nullptr || r.Find("threshold_metrics") != nullptr) {
    const std::map<std::string, double> thresholds = r.DoubleMap("thresholds", kMaxMapEntries);
    const std::map<std::string, std::string> metrics =
        r.StringMap("threshold_metrics", kMaxMapEntries, kMaxKeyBytes);
    for (const auto& [check, threshold] : thresholds) {
      const auto metric = metrics.find(check);
      if (metric == metrics.end()) {
        r.Fail("threshold_metrics", "no metric for the check \"" + wire::Printable(check) + "\"");
      }
      report.rules[check] = CheckRule{metric->second, threshold, true, false};
    }
    for (const auto& [check, metric] : metrics) {
      if (thresholds.count(check) == 0) {
        r.Fail("thresholds", "no threshold for the check \"" + wire::Printable(check) + "\"");
      }
    }
    const auto flag = [&](std::string_view key, bool CheckRule::*field, bool value) {
      if (r.Find(key) == nullptr) return;
      for (const std::string& check : r.StringVector(key, kMaxMapEntries, kMaxKeyBytes)) {
        const auto rule = report.rules.find(check);
        if (rule == report.rules.end()) {
          r.Fail(key, "names \"" + wire::Printable(check) + "\", a check without a threshold");
        }
        rule->second.*field = value;
      }
    };
    flag("at_least", &CheckRule::at_most, false);
    flag("advisory", &CheckRule::advisory, true);
  }
  if (r.Find("incarnation") != nullptr) report.incarnation = r.Uint("incarnation");
  return report;
}

}  // namespace kinema::msgs
