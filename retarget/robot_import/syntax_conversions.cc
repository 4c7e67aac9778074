#include "retarget/robot_import/syntax_conversions.h"

#include <cmath>
#include <filesystem>
#include <optional>
#include <set>

#include "retarget/robot_import/import_error.h"
#include "retarget/robot_import/mjcf_values.h"

namespace kinema::robot_import {
namespace {

using tinyxml2::XMLElement;

constexpr char kVisualOnly[] = "visualisation only: rendering differs, the physics does not";

// An attribute MuJoCo 3.x has and 2.2.2 lacks, with no 2.2.2 equivalent: dropped.
struct Dropped {
  const char* element;  // element name; "@actuator": every actuator, "@sensor": every sensor
  const char* attribute;
  const char* why;       // what it is in MuJoCo 3
  const char* effect;    // what differs in 2.2.2 without it ("" when nothing does)
  const char* harmless;  // a value with which nothing differs (nullptr: none)
};

constexpr Dropped kDropped[] = {
    {"compiler", "saveinertial", "MuJoCo 3 saves compiled inertials when writing XML", "", nullptr},
    {"compiler", "alignfree", "MuJoCo 3 aligns free bodies with their inertial frame",
     "free bodies keep their body frame (frames differ, the motion of the mass does not)", "false"},
    {"option", "ls_iterations", "MuJoCo 3 solver line-search setting",
     "the solver's line search runs with 2.2.2's built-in settings", nullptr},
    {"option", "ls_tolerance", "MuJoCo 3 solver line-search setting",
     "the solver's line search runs with 2.2.2's built-in settings", nullptr},
    {"option", "sdf_iterations", "MuJoCo 3 SDF collision setting (2.2.2 has no SDF geoms)", "",
     nullptr},
    {"option", "sdf_initpoints", "MuJoCo 3 SDF collision setting (2.2.2 has no SDF geoms)", "",
     nullptr},
    {"option", "o_friction", "MuJoCo 3 contact override of friction",
     "with the override flag on, contacts keep their own friction", nullptr},
    {"option", "actuatorgroupdisable", "MuJoCo 3 disables actuator groups",
     "every actuator group acts", nullptr},
    {"flag", "midphase", "MuJoCo 3 bounding-volume midphase switch (speed only)", "", nullptr},
    {"flag", "island", "MuJoCo 3 constraint island switch (speed only)", "", nullptr},
    {"flag", "autoreset", "MuJoCo 3 viewer auto-reset switch", "", nullptr},
    {"flag", "eulerdamp", "MuJoCo 3 implicit damping in the Euler integrator",
     "2.2.2's Euler integrator always treats joint damping implicitly", "enable"},
    {"flag", "nativeccd", "MuJoCo 3 native convex collision",
     "convex collisions use 2.2.2's MPR (libccd)", "disable"},
    {"flag", "invdiscrete", "MuJoCo 3 discrete-time inverse dynamics",
     "inverse dynamics use the continuous-time form", "disable"},
    {"size", "memory", "MuJoCo 3 arena size",
     "2.2.2 sizes mjData from njmax, nconmax and nstack (defaults unless set)", nullptr},
    {"global", "realtime", "MuJoCo 3 viewer setting", kVisualOnly, nullptr},
    {"global", "ellipsoidinertia", "MuJoCo 3 viewer setting", kVisualOnly, nullptr},
    {"global", "bvactive", "MuJoCo 3 viewer setting", kVisualOnly, nullptr},
    {"global", "orthographic", "MuJoCo 3 free-camera projection", kVisualOnly, nullptr},
    {"global", "cameraid", "MuJoCo 3 viewer setting", kVisualOnly, nullptr},
    {"rgba", "bv", "MuJoCo 3 visual colour", kVisualOnly, nullptr},
    {"rgba", "bvactive", "MuJoCo 3 visual colour", kVisualOnly, nullptr},
    {"rgba", "frustum", "MuJoCo 3 visual colour", kVisualOnly, nullptr},
    {"scale", "frustum", "MuJoCo 3 visual size", kVisualOnly, nullptr},
    {"texture", "content_type", "MIME type of the file (2.2.2 goes by the file name)", "", nullptr},
    {"texture", "colorspace", "MuJoCo 3 texture colour space", kVisualOnly, nullptr},
    {"texture", "nchannel", "MuJoCo 3 texture channel count", kVisualOnly, nullptr},
    {"material", "metallic", "MuJoCo 3 physically based rendering", kVisualOnly, nullptr},
    {"material", "roughness", "MuJoCo 3 physically based rendering", kVisualOnly, nullptr},
    {"mesh", "content_type", "MIME type of the file (2.2.2 goes by the file name)", "", nullptr},
    {"mesh", "maxhullvert", "MuJoCo 3 limit on the collision hull's vertices",
     "the collision hull is built from every vertex (a slightly different hull)", nullptr},
    {"mesh", "material", "MuJoCo 3 default material of the mesh's geoms", kVisualOnly, nullptr},
    {"light", "bulbradius", "MuJoCo 3 soft shadows", kVisualOnly, nullptr},
    {"light", "intensity", "MuJoCo 3 physically based lighting", kVisualOnly, nullptr},
    {"light", "range", "MuJoCo 3 physically based lighting", kVisualOnly, nullptr},
    {"light", "texture", "MuJoCo 3 image light", kVisualOnly, nullptr},
    {"camera", "resolution", "MuJoCo 3 camera sensor size in pixels", kVisualOnly, nullptr},
    {"camera", "orthographic", "MuJoCo 3 orthographic camera",
     "visualisation only: the camera renders in perspective", "false"},
    {"camera", "principal", "MuJoCo 3 principal point",
     "visualisation only: the image is centred on the optical axis", nullptr},
    {"camera", "principalpixel", "MuJoCo 3 principal point",
     "visualisation only: the image is centred on the optical axis", nullptr},
    {"body", "gravcomp", "MuJoCo 3 gravity compensation of the body",
     "no gravity compensation: the body's weight acts on its joints and actuators", "0"},
    {"freejoint", "align", "MuJoCo 3 aligns the free body with its inertial frame",
     "the body keeps its body frame (frames differ, the motion of the mass does not)", "false"},
    {"joint", "actuatorgravcomp", "MuJoCo 3 gravity compensation through actuators",
     "gravity compensation is not applied through the actuators", "false"},
    {"fixed", "armature", "MuJoCo 3 tendon armature", "the tendon's armature inertia is missing",
     "0"},
    {"spatial", "armature", "MuJoCo 3 tendon armature", "the tendon's armature inertia is missing",
     "0"},
    {"tendon", "armature", "MuJoCo 3 tendon armature", "the tendons' armature inertia is missing",
     "0"},
    {"@actuator", "actearly", "MuJoCo 3 uses the next activation for the force",
     "the force uses the current activation (one step later for stateful actuators)", "false"},
    {"@actuator", "actdim", "MuJoCo 3 activation dimension",
     "2.2.2 gives every stateful actuator one activation", "1"},
    {"@actuator", "nsample", "MuJoCo 3 control history", "", nullptr},
    {"@actuator", "interp", "MuJoCo 3 control history", "", nullptr},
    {"@actuator", "delay", "MuJoCo 3 control delay", "the control acts without delay", "0"},
    {"@sensor", "nsample", "MuJoCo 3 sensor history", "", nullptr},
    {"@sensor", "interp", "MuJoCo 3 sensor history", "", nullptr},
    {"@sensor", "delay", "MuJoCo 3 sensor delay", "the sensor reads without delay", "0"},
    {"@sensor", "interval", "MuJoCo 3 sensor sampling interval", "the sensor reads every step",
     "0"},
    {"damper", "ctrllimited", "2.2.2's <damper> is always control-limited", "", nullptr},
};

// An element MuJoCo 3.x has and 2.2.2 lacks, with no effect on the body tree: dropped.
struct DroppedElement {
  const char* element;
  const char* parent;  // nullptr: anywhere
  const char* effect;
};
constexpr DroppedElement kDroppedElements[] = {
    {"extension", "mujoco", "engine plugins are not available in 2.2.2"},
    {"plugin", nullptr, "the plugin is not available in 2.2.2"},
    {"layer", "material", kVisualOnly},
    {"model", "asset", "a model asset only serves <attach>, which 2.2.2 lacks"},
};

// Elements that change the body tree: no 2.2.2 equivalent and not expanded by the import.
constexpr const char* kTreeElements[] = {"frame", "replicate", "attach", "flexcomp"};

std::string Line(const ElementRef& ref) {
  return ref.file->name + " line " + std::to_string(ref.element->GetLineNum());
}

bool Matches(const Dropped& rule, const ElementRef& ref) {
  const std::string_view element = rule.element;
  if (element == "@actuator") return IsActuatorKind(ref.name());
  if (element == "@sensor") return ref.parent_name() == "sensor";
  return element == ref.name();
}

void CheckTree(const ElementRef& ref) {
  for (const char* name : kTreeElements) {
    if (ref.name() == name) {
      throw ImportError(Line(ref) + ": <" + name +
                        "> (MuJoCo 3) changes the body tree and does not exist in MuJoCo "
                        "2.2.2; this importer does not expand it");
    }
  }
}

// Number lists ending in whitespace: MuJoCo 2.2.2 reads their last value twice.
void TrimNumberLists(const ElementRef& ref, ChangeLog* log) {
  if (ref.name() == "key") return;  // keyframes.h collapses those onto one line
  std::vector<std::pair<std::string, std::string>> trimmed;
  for (const tinyxml2::XMLAttribute* a = ref.element->FirstAttribute(); a != nullptr;
       a = a->Next()) {
    const std::string_view value = a->Value();
    if (!EndsInWhitespace(value) || !ParseNumbers(value)) continue;
    trimmed.emplace_back(a->Name(), std::string(TrimEnd(value)));
  }
  for (const auto& [name, value] : trimmed) {
    log->SetAttribute(*ref.file, ref.element, name.c_str(), value,
                      "whitespace after the last number: MuJoCo 2.2.2 reads the last value twice");
  }
}

void DropTable(const ElementRef& ref, ChangeLog* log) {
  for (const Dropped& rule : kDropped) {
    if (!Matches(rule, ref)) continue;
    const char* value = ref.element->Attribute(rule.attribute);
    if (value == nullptr) continue;
    const bool harmless = rule.harmless != nullptr && std::string_view(value) == rule.harmless;
    log->DropAttribute(*ref.file, ref.element, rule.attribute,
                       std::string("not in MuJoCo 2.2.2: ") + rule.why,
                       harmless ? "" : rule.effect);
  }
}

// Any <compiler> of the model that sets `attribute`.
bool ModelSets(const std::vector<ElementRef>& elements, const char* attribute) {
  for (const ElementRef& ref : elements) {
    if (ref.name() == "compiler" && ref.element->Attribute(attribute) != nullptr) return true;
  }
  return false;
}

// The model's first <compiler> in `root`, made when there is none.
XMLElement* RootCompiler(MjcfFile& root, ChangeLog* log, bool* created) {
  XMLElement* mujoco = root.doc.RootElement();
  XMLElement* compiler = mujoco->FirstChildElement("compiler");
  *created = compiler == nullptr;
  if (compiler == nullptr) {
    compiler = root.doc.NewElement("compiler");
    mujoco->InsertFirstChild(compiler);
    log->Changed(root, *compiler, "<compiler> added", "to hold the settings below");
  }
  return compiler;
}

void ConvertCompiler(MjcfFile& root, const std::vector<ElementRef>& elements,
                     const std::vector<const ElementRef*>& pending, ChangeLog* log) {
  for (const ElementRef* ref : pending) {
    if (ref->name() != "compiler") continue;
    const char* assetdir = ref->element->Attribute("assetdir");
    if (assetdir == nullptr) continue;
    const std::string dir = assetdir;
    for (const char* attribute : {"meshdir", "texturedir"}) {
      if (!ModelSets(elements, attribute)) {
        log->SetAttribute(*ref->file, ref->element, attribute, dir,
                          "assetdir (MuJoCo 3) sets both meshdir and texturedir");
      }
    }
    log->DropAttribute(*ref->file, ref->element, "assetdir",
                       "not in MuJoCo 2.2.2: carried over as meshdir and texturedir", "");
  }
  if (!root.converted && !ModelSets(elements, "autolimits")) {
    bool created = false;
    XMLElement* compiler = RootCompiler(root, log, &created);
    log->SetAttribute(root, compiler, "autolimits", "true",
                      "MuJoCo 3's default (a range implies limited); 2.2.2 defaults to false");
  }
}

void ConvertOption(const ElementRef& ref, ChangeLog* log) {
  XMLElement* e = ref.element;
  if (ref.name() == "option") {
    if (const char* integrator = e->Attribute("integrator");
        integrator != nullptr && std::string_view(integrator) == "implicitfast") {
      log->SetAttribute(*ref.file, e, "integrator", "implicit",
                        "implicitfast (MuJoCo 3) does not exist in 2.2.2; implicit is the same "
                        "integrator with the full velocity derivative");
    }
    for (auto [from, to] : {std::pair{"ccd_iterations", "mpr_iterations"},
                            std::pair{"ccd_tolerance", "mpr_tolerance"}}) {
      const char* value = e->Attribute(from);
      if (value == nullptr) continue;
      const std::string text = value;
      if (e->Attribute(to) == nullptr) {
        log->SetAttribute(*ref.file, e, to, text, std::string(from) + " is MuJoCo 3's name");
      }
      log->DropAttribute(*ref.file, e, from, std::string("carried over as ") + to, "");
    }
  }
  if (ref.name() == "general") {
    if (const char* dyntype = e->Attribute("dyntype");
        dyntype != nullptr && std::string_view(dyntype) == "filterexact") {
      log->SetAttribute(*ref.file, e, "dyntype", "filter",
                        "filterexact (MuJoCo 3) does not exist in 2.2.2");
      log->Lost(*ref.file, *e, AttributeText("dyntype", "filterexact"),
                "the activation filter is integrated with Euler steps, not exactly (differs by "
                "about timestep/timeconst)");
    }
  }
}

void ConvertLight(const ElementRef& ref, ChangeLog* log) {
  XMLElement* e = ref.element;
  const char* type = e->Attribute("type");
  if (ref.name() != "light" || type == nullptr) return;
  const std::string value = type;
  if (value == "directional") {
    if (e->Attribute("directional") == nullptr) {
      log->SetAttribute(*ref.file, e, "directional", "true", "type=\"directional\" (MuJoCo 3)");
    }
    log->DropAttribute(*ref.file, e, "type", "carried over as directional=\"true\"", "");
  } else if (value == "spot") {
    log->DropAttribute(*ref.file, e, "type", "a spotlight is 2.2.2's default light", "");
  } else {
    log->DropAttribute(*ref.file, e, "type", "not in MuJoCo 2.2.2: " + value + " light",
                       "visualisation only: 2.2.2 has only spot and directional lights; this one "
                       "is a spotlight");
  }
}

std::optional<std::vector<double>> Pair(const XMLElement& e, const char* attribute) {
  const char* text = e.Attribute(attribute);
  if (text == nullptr) return std::nullopt;
  std::optional<std::vector<double>> values = ParseNumbers(text);
  if (!values || values->size() != 2) return std::nullopt;
  return values;
}

// MuJoCo 3 camera intrinsics: the vertical field of view they give, in degrees.
void ConvertCamera(const ElementRef& ref, ChangeLog* log) {
  XMLElement* e = ref.element;
  if (ref.name() != "camera" || ref.Inside("default")) return;
  const std::optional<std::vector<double>> sensor = Pair(*e, "sensorsize");
  const std::optional<std::vector<double>> focal = Pair(*e, "focal");
  const std::optional<std::vector<double>> focalpixel = Pair(*e, "focalpixel");
  const std::optional<std::vector<double>> resolution = Pair(*e, "resolution");
  std::optional<double> focal_y;
  if (sensor && focal) focal_y = (*focal)[1];
  if (sensor && !focal && focalpixel && resolution && (*resolution)[1] > 0) {
    focal_y = (*focalpixel)[1] * (*sensor)[1] / (*resolution)[1];
  }
  const bool converted = focal_y && *focal_y > 0 && e->Attribute("fovy") == nullptr;
  if (converted) {
    const double fovy = 2 * std::atan((*sensor)[1] / (2 * *focal_y)) * 180 / M_PI;
    log->SetAttribute(*ref.file, e, "fovy", FormatNumber(fovy),
                      "the vertical field of view of MuJoCo 3's sensorsize and focal length: "
                      "2·atan(sensor height / (2·focal length))");
  }
  for (const char* attribute : {"sensorsize", "focal", "focalpixel"}) {
    if (e->Attribute(attribute) == nullptr) continue;
    log->DropAttribute(*ref.file, e, attribute,
                       converted ? "not in MuJoCo 2.2.2: carried over as fovy"
                                 : "not in MuJoCo 2.2.2: MuJoCo 3 camera intrinsics",
                       converted ? "" : kVisualOnly);
  }
}

std::string MeshName(const XMLElement& mesh) {
  if (const char* name = mesh.Attribute("name")) return name;
  const char* file = mesh.Attribute("file");
  return file != nullptr ? std::filesystem::path(file).stem().string() : "";
}

// MuJoCo 3's per-mesh inertia: "legacy" is 2.2.2's algorithm, "exact" its compiler switch,
// "shell" its geoms' shellinertia; "convex" has no equivalent.
void ConvertMeshInertia(MjcfFile& root, const std::vector<ElementRef>& elements,
                        const std::vector<const ElementRef*>& pending,
                        const DefaultClasses& classes, ChangeLog* log) {
  std::set<std::string> shell_meshes;
  bool exact = false;
  for (const ElementRef* ref : pending) {
    if (ref->name() != "mesh" || ref->Inside("default")) continue;
    const std::optional<std::string> inertia = classes.Resolve(*ref, "inertia");
    if (inertia == std::optional<std::string>("shell"))
      shell_meshes.insert(MeshName(*ref->element));
    if (inertia == std::optional<std::string>("exact")) exact = true;
  }
  for (const ElementRef& ref : elements) {
    if (ref.name() != "geom" || ref.Inside("default") || ref.file->converted) continue;
    const std::optional<std::string> mesh = classes.Resolve(ref, "mesh");
    if (mesh && shell_meshes.count(*mesh) != 0 &&
        ref.element->Attribute("shellinertia") == nullptr) {
      log->SetAttribute(*ref.file, ref.element, "shellinertia", "true",
                        "its mesh has inertia=\"shell\" (MuJoCo 3)");
    }
  }
  if (exact && !ModelSets(elements, "exactmeshinertia")) {
    bool created = false;
    XMLElement* compiler = RootCompiler(root, log, &created);
    log->SetAttribute(root, compiler, "exactmeshinertia", "true",
                      "a mesh has inertia=\"exact\" (MuJoCo 3); in 2.2.2 the switch applies to "
                      "every mesh");
  }
  for (const ElementRef* ref : pending) {
    const char* inertia = ref->element->Attribute("inertia");
    if (ref->name() != "mesh" || inertia == nullptr) continue;
    const std::string value = inertia;
    if (value == "convex") {
      log->DropAttribute(*ref->file, ref->element, "inertia",
                         "not in MuJoCo 2.2.2: the inertia of the mesh's convex hull",
                         "2.2.2 computes this mesh's inertia with its own (legacy) algorithm; it "
                         "matters only where the mesh's geoms give their body its mass");
    } else {
      log->DropAttribute(*ref->file, ref->element, "inertia",
                         value == "legacy"  ? "the legacy algorithm is 2.2.2's"
                         : value == "shell" ? "carried over as shellinertia on its geoms"
                                            : "carried over as exactmeshinertia",
                         "");
    }
  }
}

void DropElements(const std::vector<const ElementRef*>& pending, ChangeLog* log) {
  std::vector<const ElementRef*> doomed;
  for (const ElementRef* ref : pending) {
    for (const DroppedElement& rule : kDroppedElements) {
      if (ref->name() != rule.element) continue;
      if (rule.parent != nullptr && ref->parent_name() != rule.parent) continue;
      // Inside an element dropped already: goes with it.
      bool nested = false;
      for (const ElementRef* outer : doomed) {
        for (const XMLElement* a : ref->ancestors) nested = nested || a == outer->element;
      }
      if (nested) continue;
      log->Changed(*ref->file, *ref->element, "<" + std::string(rule.element) + "> dropped",
                   "not in MuJoCo 2.2.2");
      log->Lost(*ref->file, *ref->element, "<" + std::string(rule.element) + ">", rule.effect);
      doomed.push_back(ref);
    }
  }
  for (const ElementRef* ref : doomed) ref->element->Parent()->DeleteChild(ref->element);
}

}  // namespace

void ConvertSyntax(MjcfFile& root, const std::vector<ElementRef>& elements,
                   const DefaultClasses& classes, ChangeLog* log) {
  std::vector<const ElementRef*> pending;
  for (const ElementRef& ref : elements) {
    if (!ref.file->converted) pending.push_back(&ref);
  }
  for (const ElementRef* ref : pending) CheckTree(*ref);
  for (const ElementRef* ref : pending) TrimNumberLists(*ref, log);
  ConvertCompiler(root, elements, pending, log);
  ConvertMeshInertia(root, elements, pending, classes, log);
  for (const ElementRef* ref : pending) {
    ConvertOption(*ref, log);
    ConvertLight(*ref, log);
    ConvertCamera(*ref, log);
    DropTable(*ref, log);
  }
  DropElements(pending, log);
}

}  // namespace kinema::robot_import
