#include "retarget/robot_import/actuator_params.h"

#include <map>
#include <optional>

#include "retarget/robot_import/import_error.h"
#include "retarget/robot_import/mjcf_values.h"

namespace kinema::robot_import {
namespace {

using tinyxml2::XMLElement;

std::optional<std::vector<double>> Numbers(const ElementRef& ref, const char* attribute) {
  const char* text = ref.element->Attribute(attribute);
  if (text == nullptr) return std::nullopt;
  std::optional<std::vector<double>> values = ParseNumbers(text);
  if (!values || values->empty()) {
    throw ImportError(ref.file->name + " line " + std::to_string(ref.element->GetLineNum()) + ": " +
                      Describe(*ref.element) + " " + attribute + "=\"" + text +
                      "\" is not a number list");
  }
  return values;
}

std::optional<double> Number(const ElementRef& ref, const char* attribute) {
  std::optional<std::vector<double>> values = Numbers(ref, attribute);
  if (!values) return std::nullopt;
  return values->front();
}

void ReadPrm(const ElementRef& ref, const char* attribute, std::array<double, kPrmSize>* prm) {
  if (std::optional<std::vector<double>> values = Numbers(ref, attribute)) {
    for (size_t i = 0; i < values->size() && i < prm->size(); ++i) (*prm)[i] = (*values)[i];
  }
}

}  // namespace

void ApplyActuatorElement(const ElementRef& ref, ActuatorParams* p) {
  const std::string kind(ref.name());
  const auto note_new = [&](const char* attribute) {
    if (ref.element->Attribute(attribute) != nullptr) {
      p->new_attributes.push_back(kind + " " + attribute);
    }
  };
  p->kind = kind;
  if (kind == "general") {
    for (auto [attribute, field] :
         {std::pair{"gaintype", &p->gaintype}, std::pair{"biastype", &p->biastype},
          std::pair{"dyntype", &p->dyntype}}) {
      if (const char* value = ref.element->Attribute(attribute)) *field = value;
    }
    ReadPrm(ref, "gainprm", &p->gainprm);
    ReadPrm(ref, "biasprm", &p->biasprm);
    ReadPrm(ref, "dynprm", &p->dynprm);
  } else if (kind == "motor") {
    p->gainprm[0] = 1;
    p->gaintype = "fixed";
    p->biastype = "none";
    p->dyntype = "none";
  } else if (kind == "position" || kind == "intvelocity") {
    // MuJoCo 3 refuses these; so does the import, with the same reason.
    const auto refuse = [&](const std::string& why) {
      throw ImportError(ref.file->name + " line " + std::to_string(ref.element->GetLineNum()) +
                        ": " + Describe(*ref.element) + ": " + why + " (MuJoCo 3 refuses it too)");
    };
    if (ref.element->Attribute("kv") != nullptr && ref.element->Attribute("dampratio") != nullptr) {
      refuse("kv and dampratio cannot both be defined");
    }
    for (const char* attribute : {"kv", "dampratio", "timeconst"}) {
      if (std::optional<double> value = Number(ref, attribute); value && *value < 0) {
        refuse(std::string(attribute) + " cannot be negative");
      }
    }
    const double kp = Number(ref, "kp").value_or(p->gainprm[0]);
    p->gainprm[0] = kp;
    p->biasprm[1] = -kp;
    if (std::optional<double> kv = Number(ref, "kv")) p->biasprm[2] = -*kv;
    if (std::optional<double> dampratio = Number(ref, "dampratio")) p->biasprm[2] = *dampratio;
    if (kind == "position") {
      if (std::optional<double> timeconst = Number(ref, "timeconst")) {
        p->dynprm[0] = *timeconst;
        p->dyntype = *timeconst > 0 ? "filterexact" : "none";
      }
      note_new("timeconst");
    }
    if (std::optional<double> inheritrange = Number(ref, "inheritrange")) {
      p->inheritrange = *inheritrange;
    }
    for (const char* attribute : {"kv", "dampratio", "inheritrange"}) note_new(attribute);
    p->gaintype = "fixed";
    p->biastype = "affine";
    if (kind == "intvelocity") {
      p->dyntype = "integrator";
      p->actlimited = true;
    }
  } else if (kind == "velocity") {
    const double kv = Number(ref, "kv").value_or(p->gainprm[0]);
    p->biasprm = {};
    p->gainprm[0] = kv;
    p->biasprm[2] = -kv;
    p->gaintype = "fixed";
    p->biastype = "affine";
  } else if (kind == "damper") {
    const double kv = Number(ref, "kv").value_or(0);
    p->gainprm = {};
    p->gainprm[2] = -kv;
    p->gaintype = "affine";
    p->biastype = "none";
    p->dyntype = "none";
  } else {
    p->native = true;
  }
}

ActuatorParams ClassActuatorParams(const DefaultClasses& classes,
                                   const std::vector<ElementRef>& elements, const std::string& cls,
                                   const ElementRef& user) {
  std::map<const XMLElement*, const ElementRef*> refs;
  for (const ElementRef& ref : elements) refs[ref.element] = &ref;
  std::vector<std::string> chain = classes.Chain(cls, user);
  ActuatorParams params;
  for (auto it = chain.rbegin(); it != chain.rend(); ++it) {
    for (XMLElement* setting : classes.Settings(*it, "actuator")) {
      ApplyActuatorElement(*refs.at(setting), &params);
    }
  }
  return params;
}

std::vector<double> SignificantPrefix(const std::array<double, kPrmSize>& prm, size_t minimum) {
  size_t n = minimum;
  for (size_t i = 0; i < prm.size(); ++i) {
    if (prm[i] != 0 && i + 1 > n) n = i + 1;
  }
  return std::vector<double>(prm.begin(), prm.begin() + n);
}

}  // namespace kinema::robot_import
