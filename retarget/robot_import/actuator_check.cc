#include "retarget/robot_import/actuator_check.h"

#include <algorithm>
#include <cmath>

#include "retarget/robot_import/compiled_order.h"
#include "retarget/robot_import/mjcf_values.h"

namespace kinema::robot_import {
namespace {

using tinyxml2::XMLElement;

bool Close(double a, double b) {
  return std::abs(a - b) <= 1e-12 * std::max({1.0, std::abs(a), std::abs(b)});
}

std::string Range(const std::vector<double>& range) {
  return FormatNumber(range[0]) + " " + FormatNumber(range[1]);
}

std::string Join(const std::vector<std::string>& parts, const char* separator) {
  std::string text;
  for (const std::string& part : parts) text += (text.empty() ? "" : separator) + part;
  return text;
}

}  // namespace

ActuatorCheck CheckActuators(const std::map<const XMLElement*, ActuatorExpectation>& expected,
                             const std::vector<ElementRef>& elements, const mjModel& m,
                             ChangeLog* log) {
  static const std::map<std::string, int> kGain = {{"fixed", mjGAIN_FIXED},
                                                   {"affine", mjGAIN_AFFINE},
                                                   {"muscle", mjGAIN_MUSCLE},
                                                   {"user", mjGAIN_USER}};
  static const std::map<std::string, int> kBias = {{"none", mjBIAS_NONE},
                                                   {"affine", mjBIAS_AFFINE},
                                                   {"muscle", mjBIAS_MUSCLE},
                                                   {"user", mjBIAS_USER}};
  static const std::map<std::string, int> kDyn = {{"none", mjDYN_NONE},
                                                  {"integrator", mjDYN_INTEGRATOR},
                                                  {"filter", mjDYN_FILTER},
                                                  {"muscle", mjDYN_MUSCLE},
                                                  {"user", mjDYN_USER}};
  ActuatorCheck check;
  const std::vector<const ElementRef*> actuators = ActuatorElements(elements);
  for (size_t i = 0; i < actuators.size() && static_cast<int>(i) < m.nu; ++i) {
    const auto it = expected.find(actuators[i]->element);
    if (it == expected.end()) continue;
    const ActuatorExpectation& e = it->second;
    const ActuatorParams& p = e.params;
    const int a = static_cast<int>(i);
    ++check.checked;
    std::vector<std::string> differences;
    const auto compare_type = [&](const char* what, const std::map<std::string, int>& names,
                                  const std::string& want, int got) {
      const auto name = names.find(want);
      if (name == names.end() || name->second != got) {
        differences.push_back(std::string(what) + " " + want + " vs " + std::to_string(got));
      }
    };
    compare_type("gaintype", kGain, p.gaintype, m.actuator_gaintype[a]);
    compare_type("biastype", kBias, p.biastype, m.actuator_biastype[a]);
    compare_type("dyntype", kDyn, p.dyntype, m.actuator_dyntype[a]);
    const auto compare_prm = [&](const char* what, const std::array<double, kPrmSize>& want,
                                 const mjtNum* got, int count) {
      for (int k = 0; k < count; ++k) {
        if (!Close(want[k], got[k])) {
          differences.push_back(std::string(what) + "[" + std::to_string(k) + "] " +
                                FormatNumber(want[k]) + " vs " + FormatNumber(got[k]));
        }
      }
    };
    const int gain_count = p.gaintype == "fixed" ? 1 : p.gaintype == "affine" ? 3 : kPrmSize;
    const int bias_count = p.biastype == "none" ? 0 : p.biastype == "affine" ? 3 : kPrmSize;
    const int dyn_count = p.dyntype == "filter"                                ? 1
                          : (p.dyntype == "none" || p.dyntype == "integrator") ? 0
                                                                               : kPrmSize;
    compare_prm("gainprm", p.gainprm, m.actuator_gainprm + a * mjNGAIN, gain_count);
    if (!e.kv_pending)
      compare_prm("biasprm", p.biasprm, m.actuator_biasprm + a * mjNBIAS, bias_count);
    compare_prm("dynprm", p.dynprm, m.actuator_dynprm + a * mjNDYN, dyn_count);
    const auto compare_range = [&](const char* what, const std::optional<std::vector<double>>& want,
                                   const mjtNum* got, int limited) {
      if (!want) return;
      if (!limited || !Close((*want)[0], got[0]) || !Close((*want)[1], got[1])) {
        differences.push_back(
            std::string(what) + " " + Range(*want) + " vs " +
            (limited ? FormatNumber(got[0]) + " " + FormatNumber(got[1]) : "unlimited"));
      }
    };
    compare_range("ctrlrange", e.ctrlrange, m.actuator_ctrlrange + 2 * a,
                  m.actuator_ctrllimited[a]);
    compare_range("actrange", e.actrange, m.actuator_actrange + 2 * a, m.actuator_actlimited[a]);
    compare_range("forcerange", e.forcerange, m.actuator_forcerange + 2 * a,
                  m.actuator_forcelimited[a]);
    if (differences.empty()) {
      ++check.matching;
    } else {
      log->Lost(*actuators[i]->file, *actuators[i]->element,
                "the actuator's gains, biases or ranges",
                "MuJoCo 3 gives vs 2.2.2 compiles: " + Join(differences, ", "));
    }
  }
  return check;
}

}  // namespace kinema::robot_import
