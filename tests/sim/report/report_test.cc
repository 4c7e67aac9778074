#include "sim/report/report.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>

#include "msgs/node_status.h"
#include "tests/sim/g1_motions.h"

namespace kinema::sim {
namespace {

class ReportTest : public ::testing::Test {
 protected:
  ReportTest()
      : robot_(testing::LoadG1()),
        result_(testing::ValidateFrames(robot_, testing::SunkMotion(robot_, 0.05))),
        verdict_(Judge(result_, robot_.settings().checks)) {}
  SimRobot robot_;
  ValidationResult result_;
  Verdict verdict_;
};

TEST_F(ReportTest, ChecksCarryTheirValueThresholdAndDirection) {
  ASSERT_FALSE(verdict_.passed);
  bool found = false;
  for (const CheckResult& c : verdict_.checks) {
    if (c.name != "penetration") continue;
    found = true;
    EXPECT_EQ(c.metric, "max_penetration_m");
    EXPECT_EQ(c.threshold, 0.02);
    EXPECT_TRUE(c.at_most);
    EXPECT_EQ(c.value, verdict_.metrics.at("max_penetration_m"));
    EXPECT_FALSE(c.description.empty());
  }
  EXPECT_TRUE(found);
}

TEST_F(ReportTest, ANanMetricFailsItsCheck) {
  ValidationResult r = result_;
  r.kinematic.max_penetration_m = NAN;
  const Verdict v = Judge(r, robot_.settings().checks);
  for (const CheckResult& c : v.checks) {
    if (c.name == "penetration") {
      EXPECT_FALSE(c.passed);
    }
  }
}

TEST_F(ReportTest, SimReportSurvivesTheWire) {
  const msgs::SimReport report = MakeSimReport(result_, verdict_, true, 7, 123);
  const msgs::SimReport back = msgs::DecodeSimReport(msgs::Encode(report));
  EXPECT_EQ(back.stream, "test");
  EXPECT_EQ(back.seq, 7u);
  EXPECT_TRUE(back.final);
  EXPECT_FALSE(back.passed);
  EXPECT_EQ(back.frames, result_.input.accepted);
  EXPECT_FALSE(back.checks.at("penetration"));
  EXPECT_TRUE(back.checks.at("joint_limits"));
  EXPECT_EQ(back.metrics.size(), verdict_.metrics.size());
  EXPECT_TRUE(std::isnan(back.metrics.at("physics_first_fall_time_s")));  // no fall: NaN
  // Each check's rule travels with it: a reader plots the metric against its threshold.
  for (const CheckResult& c : verdict_.checks) {
    if (c.metric.empty()) continue;
    const msgs::CheckRule& rule = back.rules.at(c.name);
    EXPECT_EQ(rule.metric, c.metric);
    EXPECT_EQ(rule.threshold, c.threshold);
    EXPECT_EQ(rule.at_most, c.at_most);
    EXPECT_EQ(rule.advisory, c.advisory);
  }
  EXPECT_FALSE(back.rules.at("joint_limits").at_most);
}

TEST_F(ReportTest, JsonIsCompleteAndDeterministic) {
  ReportFiles files;
  files.plots = {"plot_kinematics.png"};
  const std::string text = ReportJson(result_, verdict_, robot_.settings(), files);
  EXPECT_EQ(text, ReportJson(result_, verdict_, robot_.settings(), files));
  const nlohmann::json j = nlohmann::json::parse(text);
  EXPECT_EQ(j["robot"], "g1_29dof_rev_1_0");
  EXPECT_EQ(j["passed"], false);
  EXPECT_EQ(j["checks"].size(), verdict_.checks.size());
  EXPECT_EQ(j["checks"][0]["op"], ">=");
  EXPECT_TRUE(j["metrics"]["physics_first_fall_time_s"].is_null());
  EXPECT_NE(j["details"]["penetration_body"].get<std::string>().find("ankle"), std::string::npos);
  EXPECT_EQ(j["files"]["plots"][0], "plot_kinematics.png");
}

TEST_F(ReportTest, MarkdownHasTheVerdictAndATableOfChecks) {
  ReportFiles files;
  files.contact_sheet = "contact_sheet.png";
  const std::string md = ReportMarkdown(result_, verdict_, robot_.settings(), files);
  EXPECT_NE(md.find("**Verdict: FAIL**"), std::string::npos);
  EXPECT_NE(md.find("| penetration | `max_penetration_m` |"), std::string::npos);
  EXPECT_NE(md.find("**FAIL**"), std::string::npos);
  EXPECT_NE(md.find("![contact sheet](contact_sheet.png)"), std::string::npos);
}

TEST_F(ReportTest, EveryCheckJudgeMakesIsNamedInCheckNamesInTheSameOrder) {
  const std::vector<std::string> names = CheckNames();
  size_t next = 0;
  for (const CheckResult& c : verdict_.checks) {
    const auto it = std::find(names.begin() + next, names.end(), c.name);
    ASSERT_NE(it, names.end()) << c.name << " missing from CheckNames(), or out of order";
    next = static_cast<size_t>(it - names.begin()) + 1;
  }
  EXPECT_EQ(verdict_.checks.size(), names.size()) << "the G1 config enables every stage";
}

// A floating motion fails the open-loop physics checks and support_force. With the defaults
// the physics ones are advisory: reported, failing, yet not what fails the verdict.
TEST_F(ReportTest, AdvisoryChecksAreReportedButLeftOutOfTheVerdict) {
  const ValidationResult floating =
      testing::ValidateFrames(robot_, testing::FloatingMotion(robot_));
  CheckThresholds t = robot_.settings().checks;
  const auto find = [](const Verdict& v, const std::string& name) {
    for (const CheckResult& c : v.checks) {
      if (c.name == name) return c;
    }
    return CheckResult{};
  };
  const auto md_failed = [](const Verdict& v) {
    std::string names;
    for (const CheckResult& c : v.checks) {
      if (!c.passed && !c.advisory) names += c.name + " ";
    }
    return names;
  };
  const Verdict v = Judge(floating, t);
  EXPECT_TRUE(find(v, "no_fall").advisory);
  EXPECT_FALSE(find(v, "no_fall").passed);
  EXPECT_FALSE(find(v, "support_force").advisory);
  EXPECT_FALSE(v.passed);

  // Without the failures of support_force, zmp and foot_sliding (the folding feet slide) the
  // advisory ones alone do not fail it...
  t.max_foot_slide_mps = INFINITY;
  t.max_unsupported_force_ratio = INFINITY;
  t.max_zmp_outside_fraction = INFINITY;
  const Verdict advisory_only = Judge(floating, t);
  EXPECT_FALSE(find(advisory_only, "no_fall").passed);
  EXPECT_TRUE(advisory_only.passed) << md_failed(advisory_only);
  const std::string md = ReportMarkdown(floating, advisory_only, robot_.settings(), {});
  EXPECT_NE(md.find("**Verdict: PASS**"), std::string::npos);
  EXPECT_NE(md.find("fail (advisory)"), std::string::npos);
  const nlohmann::json j =
      nlohmann::json::parse(ReportJson(floating, advisory_only, robot_.settings(), {}));
  bool advisory_in_json = false;
  for (const auto& c : j["checks"]) advisory_in_json |= c["name"] == "no_fall" && c["advisory"];
  EXPECT_TRUE(advisory_in_json);
  // ...and with none advisory they do.
  t.advisory.clear();
  EXPECT_FALSE(Judge(floating, t).passed);
}

}  // namespace
}  // namespace kinema::sim
