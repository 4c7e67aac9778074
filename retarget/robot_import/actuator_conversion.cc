#include "retarget/robot_import/actuator_conversion.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <set>

#include "retarget/robot_import/compiled_order.h"
#include "retarget/robot_import/import_error.h"
#include "retarget/robot_import/mjcf_values.h"

namespace kinema::robot_import {
namespace {

using tinyxml2::XMLElement;

// The element with all its attributes, as the report shows it before and after.
std::string ElementText(const XMLElement& e) {
  std::string text = "<" + std::string(e.Name());
  for (const tinyxml2::XMLAttribute* a = e.FirstAttribute(); a != nullptr; a = a->Next()) {
    text += " " + AttributeText(a->Name(), a->Value());
  }
  return text + ">";
}

std::string Short(double value) {
  char buffer[32];
  std::snprintf(buffer, sizeof(buffer), "%.6g", value);
  return buffer;
}

std::string Range(const std::vector<double>& range) {
  return FormatNumber(range[0]) + " " + FormatNumber(range[1]);
}

std::string Internal(const std::string& what) {
  return "internal error of the importer: " + what + "; please report it with the model";
}

std::string MujocoDyntype(const std::string& dyntype) {
  return dyntype == "filterexact" ? "filter" : dyntype;
}

// Rewrites `e` as the <general> element with `params`. A damping ratio (biasprm[2] > 0) becomes
// 0 until pass 2 knows kv; inheritrange is left out (pass 2 writes the range it gives).
void WriteGeneral(XMLElement* e, const ActuatorParams& params, const std::string& class_dyntype) {
  for (const char* attribute : {"kp", "kv", "dampratio", "inheritrange", "timeconst"}) {
    e->DeleteAttribute(attribute);
  }
  e->SetName("general");
  ActuatorParams p = params;
  if (p.HasDampratio()) p.biasprm[2] = 0;
  e->SetAttribute("gaintype", p.gaintype.c_str());
  e->SetAttribute("biastype", p.biastype.c_str());
  e->SetAttribute(
      "gainprm",
      FormatNumbers(SignificantPrefix(p.gainprm, p.gaintype == "affine" ? 3 : 1)).c_str());
  if (p.biastype != "none") {
    e->SetAttribute(
        "biasprm",
        FormatNumbers(SignificantPrefix(p.biasprm, p.biastype == "affine" ? 3 : 1)).c_str());
  } else {
    e->DeleteAttribute("biasprm");
  }
  const std::string dyntype = MujocoDyntype(p.dyntype);
  if (dyntype != "none" || class_dyntype != "none") {
    e->SetAttribute("dyntype", dyntype.c_str());
    if (dyntype != "none")
      e->SetAttribute("dynprm", FormatNumbers(SignificantPrefix(p.dynprm, 1)).c_str());
  }
  // With an inherited range, pass 2 writes actrange and actlimited together.
  if (p.actlimited && p.inheritrange <= 0) e->SetAttribute("actlimited", "true");
}

bool PositionLike(const std::string& kind) { return kind == "position" || kind == "intvelocity"; }

// What 2.2.2's own <position>/<intvelocity> cannot give: attributes it lacks, or bias terms kept
// from the class default (2.2.2's elements clear them, MuJoCo 3's keep them).
bool NeedsGeneral(const ActuatorParams& p) {
  return PositionLike(p.kind) &&
         (!p.new_attributes.empty() || p.biasprm[0] != 0 || p.biasprm[2] != 0 ||
          (p.kind == "position" && p.dyntype != "none"));
}

std::string Join(const std::vector<std::string>& parts, const char* separator) {
  std::string text;
  for (const std::string& part : parts) text += (text.empty() ? "" : separator) + part;
  return text;
}

void ConvertDefaults(const std::vector<ElementRef>& elements, const DefaultClasses& classes,
                     ChangeLog* log) {
  std::map<const XMLElement*, const ElementRef*> refs;
  for (const ElementRef& ref : elements) refs[ref.element] = &ref;
  // Every default setting's MuJoCo 3 state first, then the rewrites (which change the chain).
  std::vector<std::pair<const ElementRef*, ActuatorParams>> rewrites;
  std::set<std::string> done;
  for (const ElementRef& ref : elements) {
    if (ref.name() != "default" || ref.file->converted) continue;
    const char* attribute = ref.element->Attribute("class");
    const std::string cls =
        ref.parent_name() != "default" ? "main" : (attribute != nullptr ? attribute : "main");
    if (!done.insert(cls).second) continue;
    const std::vector<std::string> chain = classes.Chain(cls, ref);
    ActuatorParams state =
        chain.size() > 1 ? ClassActuatorParams(classes, elements, chain[1], ref) : ActuatorParams();
    for (XMLElement* setting : classes.Settings(cls, "actuator")) {
      const ElementRef& setting_ref = *refs.at(setting);
      ApplyActuatorElement(setting_ref, &state);
      if (!setting_ref.file->converted && NeedsGeneral(state)) {
        rewrites.emplace_back(&setting_ref, state);
      }
    }
  }
  for (const auto& [ref, state] : rewrites) {
    const std::string before = ElementText(*ref->element);
    const std::string described = Describe(*ref->element);
    WriteGeneral(ref->element, state, "none");
    std::string why = "2.2.2's <" + state.kind + "> lacks " +
                      (state.new_attributes.empty() ? std::string("MuJoCo 3's bias terms")
                                                    : Join(state.new_attributes, ", ")) +
                      "; the same servo as <general>";
    if (state.HasDampratio()) why += "; kv from the damping ratio is written on each actuator";
    if (state.inheritrange > 0) why += "; the inherited range is written on each actuator";
    log->Changed(*ref->file, ref->element->GetLineNum(), described,
                 before + " → " + ElementText(*ref->element), why);
  }
}

std::optional<std::vector<double>> Numbers(const ElementRef& ref, const std::string& text,
                                           const char* attribute) {
  std::optional<std::vector<double>> values = ParseNumbers(text);
  if (!values) {
    throw ImportError(ref.file->name + " line " + std::to_string(ref.element->GetLineNum()) + ": " +
                      Describe(*ref.element) + " " + attribute + "=\"" + text +
                      "\" is not a number list");
  }
  return values;
}

void TakeForceRanges(const std::vector<ElementRef>& elements, const DefaultClasses& classes,
                     ActuatorPlan* plan, ChangeLog* log) {
  std::vector<const ElementRef*> owners = JointElements(elements);
  const std::vector<const ElementRef*> tendons = TendonElements(elements);
  owners.insert(owners.end(), tendons.begin(), tendons.end());
  for (const ElementRef* ref : owners) {
    if (ref->file->converted) continue;
    const std::optional<std::string> range = classes.Resolve(*ref, "actuatorfrcrange");
    const std::optional<std::string> limited = classes.Resolve(*ref, "actuatorfrclimited");
    if (!range || limited == std::optional<std::string>("false")) continue;
    std::optional<std::vector<double>> values = Numbers(*ref, *range, "actuatorfrcrange");
    if (values->size() != 2) {
      throw ImportError(ref->file->name + " line " + std::to_string(ref->element->GetLineNum()) +
                        ": " + Describe(*ref->element) + " actuatorfrcrange needs 2 numbers");
    }
    plan->force_ranges.push_back({ref->file, ref->element, *values});
  }
  const auto drop = [&](MjcfFile& file, XMLElement* e) {
    for (const char* attribute : {"actuatorfrcrange", "actuatorfrclimited"}) {
      if (e->Attribute(attribute) == nullptr) continue;
      log->DropAttribute(file, e, attribute,
                         "not in MuJoCo 2.2.2: carried over as the forcerange of the actuator "
                         "acting on it",
                         "");
    }
  };
  for (const ElementRef& ref : elements) {
    if (ref.file->converted) continue;
    const std::string_view kind = DefaultKind(ref.name());
    if (kind == "joint" || kind == "tendon") drop(*ref.file, ref.element);
  }
}

// Dofs of compiled joint `j`.
std::vector<int> JointDofs(const mjModel& m, int j) {
  const int type = m.jnt_type[j];
  const int count = type == mjJNT_FREE ? 6 : type == mjJNT_BALL ? 3 : 1;
  std::vector<int> dofs;
  for (int k = 0; k < count; ++k) dofs.push_back(m.jnt_dofadr[j] + k);
  return dofs;
}

}  // namespace

ActuatorPlan PlanActuators(const std::vector<ElementRef>& elements, const DefaultClasses& classes,
                           ChangeLog* log) {
  ActuatorPlan plan;
  for (const ElementRef* ref : ActuatorElements(elements)) {
    if (ref->file->converted) continue;
    ActuatorParams params =
        ClassActuatorParams(classes, elements, DefaultClasses::ClassOf(*ref), *ref);
    const std::string class_dyntype = MujocoDyntype(params.dyntype);
    params.new_attributes.clear();  // the class defaults are rewritten on their own
    ApplyActuatorElement(*ref, &params);
    if (params.native) continue;
    ActuatorExpectation expectation;
    expectation.params = params;
    expectation.params.dyntype = MujocoDyntype(params.dyntype);
    const bool rewrite = NeedsGeneral(params) || params.HasDampratio() || params.inheritrange > 0;
    if (rewrite) {
      ActuatorRewrite rw;
      rw.file = ref->file;
      rw.element = ref->element;
      rw.before = ElementText(*ref->element);
      rw.described = Describe(*ref->element);
      rw.dampratio = params.HasDampratio() ? params.biasprm[2] : 0;
      rw.inheritrange = params.inheritrange;
      rw.why.push_back("the same gains and biases as MuJoCo 3 gives <" + params.kind + ">");
      if (params.dyntype == "filterexact") {
        log->Lost(*ref->file, *ref->element, "timeconst (exact filter)",
                  "the activation filter is integrated with Euler steps, not exactly (differs "
                  "by about timestep/timeconst)");
      }
      if (params.kind == "intvelocity" && ref->element->Attribute("timeconst") != nullptr) {
        log->Lost(*ref->file, *ref->element,
                  AttributeText("timeconst", ref->element->Attribute("timeconst")),
                  "ignored: an integrated-velocity actuator has no filter in 2.2.2");
      }
      expectation.kv_pending = rw.dampratio > 0;
      WriteGeneral(ref->element, params, class_dyntype);
      plan.rewrites.push_back(std::move(rw));
    }
    plan.expected[ref->element] = expectation;
  }
  ConvertDefaults(elements, classes, log);
  TakeForceRanges(elements, classes, &plan, log);
  return plan;
}

void CompleteActuators(ActuatorPlan* plan, const std::vector<ElementRef>& elements,
                       const mjModel& m, ChangeLog* log) {
  const std::vector<const ElementRef*> actuators = ActuatorElements(elements);
  if (static_cast<int>(actuators.size()) != m.nu) {
    throw ImportError(Internal(std::to_string(actuators.size()) +
                               " actuator elements but nu=" + std::to_string(m.nu)));
  }
  std::map<const XMLElement*, int> actuator_index;
  for (size_t i = 0; i < actuators.size(); ++i)
    actuator_index[actuators[i]->element] = static_cast<int>(i);
  const Qpos0Measurements at_qpos0 = MeasureAtQpos0(m);
  const auto moment = [&](int a, int dof) {
    return at_qpos0.moment[static_cast<size_t>(a) * m.nv + dof];
  };
  std::map<const XMLElement*, ActuatorRewrite*> rewrites;
  for (ActuatorRewrite& rw : plan->rewrites) rewrites[rw.element] = &rw;

  for (ActuatorRewrite& rw : plan->rewrites) {
    const int a = actuator_index.at(rw.element);
    ActuatorExpectation& expectation = plan->expected.at(rw.element);
    if (rw.dampratio > 0) {
      double mass = 0;
      for (int dof = 0; dof < m.nv; ++dof) {
        const double trn2 = moment(a, dof) * moment(a, dof);
        if (trn2 > mjMINVAL) mass += at_qpos0.inertia_diagonal[dof] / trn2;
      }
      const double kp = m.actuator_gainprm[a * mjNGAIN];
      const double kv = rw.dampratio * 2 * std::sqrt(std::max(0.0, kp * mass));
      expectation.params.biasprm[2] = -kv;
      expectation.kv_pending = false;
      rw.element->SetAttribute(
          "biasprm", FormatNumbers(SignificantPrefix(expectation.params.biasprm, 3)).c_str());
      rw.why.push_back("kv = dampratio·2·√(kp·m) = " + Short(rw.dampratio) + "·2·√(" + Short(kp) +
                       "·" + Short(mass) + ") = " + Short(kv) +
                       ", m = Σ M0_jj/moment² at qpos0 (MuJoCo 3's rule)");
    }
    if (rw.inheritrange > 0) {
      const int type = m.actuator_trntype[a];
      const int id = m.actuator_trnid[2 * a];
      const bool joint = type == mjTRN_JOINT || type == mjTRN_JOINTINPARENT;
      const bool limited =
          joint ? m.jnt_limited[id] != 0 : type == mjTRN_TENDON && m.tendon_limited[id] != 0;
      if (!limited) {
        log->Lost(*rw.file, *rw.element,
                  AttributeText("inheritrange", FormatNumber(rw.inheritrange).c_str()),
                  "the actuator's target is not a limited joint or tendon: no range to inherit");
      } else {
        const double* range = joint ? m.jnt_range + 2 * id : m.tendon_range + 2 * id;
        const double middle = (range[0] + range[1]) / 2;
        const double half = (range[1] - range[0]) / 2 * rw.inheritrange;
        // inheritrange 1 is the range itself, without the rounding of middle ± half.
        const std::vector<double> inherited =
            rw.inheritrange == 1 ? std::vector<double>{range[0], range[1]}
                                 : std::vector<double>{middle - half, middle + half};
        const bool integrated = expectation.params.dyntype == "integrator";
        rw.element->SetAttribute(integrated ? "actrange" : "ctrlrange", Range(inherited).c_str());
        rw.element->SetAttribute(integrated ? "actlimited" : "ctrllimited", "true");
        (integrated ? expectation.actrange : expectation.ctrlrange) = inherited;
        const std::string target = NameOf(m, joint ? mjOBJ_JOINT : mjOBJ_TENDON, id);
        rw.why.push_back(std::string(integrated ? "actrange" : "ctrlrange") + " = the range of " +
                         (joint ? "joint " : "tendon ") + target + " scaled by " +
                         Short(rw.inheritrange) + " about its middle (inheritrange)");
      }
    }
  }

  const std::vector<const ElementRef*> joints = JointElements(elements);
  const std::vector<const ElementRef*> tendons = TendonElements(elements);
  if (static_cast<int>(joints.size()) != m.njnt || static_cast<int>(tendons.size()) != m.ntendon) {
    throw ImportError(Internal("joint or tendon elements do not match the compiled model"));
  }
  for (const ForceRange& fr : plan->force_ranges) {
    const auto joint_it = std::find_if(joints.begin(), joints.end(), [&](const ElementRef* r) {
      return r->element == fr.element;
    });
    const bool is_joint = joint_it != joints.end();
    const int id = is_joint ? static_cast<int>(joint_it - joints.begin())
                            : static_cast<int>(std::find_if(tendons.begin(), tendons.end(),
                                                            [&](const ElementRef* r) {
                                                              return r->element == fr.element;
                                                            }) -
                                               tendons.begin());
    std::vector<int> acting;
    for (int a = 0; a < m.nu; ++a) {
      bool acts = false;
      if (is_joint) {
        for (int dof : JointDofs(m, id)) acts = acts || moment(a, dof) * moment(a, dof) > mjMINVAL;
      } else {
        acts = m.actuator_trntype[a] == mjTRN_TENDON && m.actuator_trnid[2 * a] == id;
      }
      if (acts) acting.push_back(a);
    }
    const std::string what = AttributeText("actuatorfrcrange", Range(fr.range).c_str());
    const char* owner = is_joint ? "joint" : "tendon";
    if (acting.empty()) {
      log->Changed(
          *fr.file, *fr.element, what + ": nothing to carry over",
          std::string("no actuator acts on this ") + owner + ", so there is nothing to clamp");
      continue;
    }
    const int a = acting.front();
    const int type = m.actuator_trntype[a];
    const bool direct =
        acting.size() == 1 &&
        (is_joint ? (type == mjTRN_JOINT || type == mjTRN_JOINTINPARENT) &&
                        m.actuator_trnid[2 * a] == id && JointDofs(m, id).size() == 1
                  : true);
    const double gear = m.actuator_gear[6 * a];
    if (!direct || gear == 0) {
      log->Lost(*fr.file, *fr.element, what,
                std::to_string(acting.size()) + " actuators act on this " + owner +
                    " (or one through a transmission 2.2.2 cannot clamp): 2.2.2 cannot clamp "
                    "their summed force; each keeps only its own forcerange");
      continue;
    }
    std::vector<double> range = {fr.range[0] / gear, fr.range[1] / gear};
    if (range[0] > range[1]) std::swap(range[0], range[1]);
    std::string why = std::string("the ") + owner + " " +
                      NameOf(m, is_joint ? mjOBJ_JOINT : mjOBJ_TENDON, id) + "'s " + what;
    if (gear != 1) why += " divided by the actuator's gear " + Short(gear);
    if (m.actuator_forcelimited[a]) {
      range[0] = std::max(range[0], m.actuator_forcerange[2 * a]);
      range[1] = std::min(range[1], m.actuator_forcerange[2 * a + 1]);
      why += ", within the actuator's own forcerange";
    }
    const ElementRef& actuator = *actuators[a];
    plan->expected[actuator.element].forcerange = range;
    if (ActuatorRewrite* rw =
            rewrites.count(actuator.element) ? rewrites.at(actuator.element) : nullptr) {
      actuator.element->SetAttribute("forcerange", Range(range).c_str());
      actuator.element->SetAttribute("forcelimited", "true");
      rw->why.push_back("forcerange = " + why);
    } else {
      log->SetAttribute(*actuator.file, actuator.element, "forcerange", Range(range), why);
      log->SetAttribute(*actuator.file, actuator.element, "forcelimited", "true",
                        "with forcerange");
    }
  }

  for (const ActuatorRewrite& rw : plan->rewrites) {
    log->Changed(*rw.file, rw.element->GetLineNum(), rw.described,
                 rw.before + " → " + ElementText(*rw.element), Join(rw.why, "; "));
  }
}

}  // namespace kinema::robot_import
