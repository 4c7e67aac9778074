#include "retarget/mapping_draft/config_text.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

namespace kinema::mapping_draft {
namespace {

constexpr double kDegree = M_PI / 180.0;
constexpr size_t kColumns = 100;
// Above this share of the mass in the legs (a person's is about a third) the zero-moment point
// a human motion needs may leave the feet (kinema_humanoid's legs: the reason for its balance
// filter).
constexpr double kHeavyLegs = 0.38;

// A number as YAML with at most `decimals` decimals and no trailing zeros ("0.1", "-0.035",
// "90").
std::string Num(double value, int decimals = 3) {
  const double scale = std::pow(10.0, decimals);
  double rounded = std::round(value * scale) / scale;
  if (rounded == 0.0) rounded = 0.0;  // no "-0"
  char text[64];
  std::snprintf(text, sizeof(text), "%.*f", decimals, rounded);
  std::string s = text;
  if (s.find('.') != std::string::npos) {
    s.erase(s.find_last_not_of('0') + 1);
    if (s.back() == '.') s.pop_back();
  }
  return s;
}

// A weight as the template writes them: "1.0", "0.05".
std::string Weight(double value) {
  std::string s = Num(value, 2);
  return s.find('.') == std::string::npos ? s + ".0" : s;
}

std::string Vec(const Eigen::Vector3d& v) {
  return "[" + Num(v.x()) + ", " + Num(v.y()) + ", " + Num(v.z()) + "]";
}

// A YAML string: quoted when it is not a plain name.
std::string Str(const std::string& s) {
  const bool plain = !s.empty() && std::all_of(s.begin(), s.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.' ||
           c == '/';
  });
  if (plain && !std::isdigit(static_cast<unsigned char>(s[0]))) return s;
  std::string quoted = "\"";
  for (char c : s) quoted += (c == '"' || c == '\\') ? std::string("\\") + c : std::string(1, c);
  return quoted + "\"";
}

// Text written line by line, comments wrapped at kColumns, UNSURE items at their keys.
class Yaml {
 public:
  Yaml(std::string file, std::vector<UnsureItem> items)
      : file_(std::move(file)), items_(std::move(items)), written_(items_.size(), false) {}

  void Line(const std::string& line = "") { out_ << line << "\n"; }
  void Comment(const std::string& text, int indent = 0) { Wrapped("# ", text, indent); }
  // The UNSURE items of `key` (all of them for a section key's children too, e.g. "feet"
  // covers "feet.left").
  void Unsure(const std::string& key, int indent = 0) {
    for (size_t i = 0; i < items_.size(); ++i) {
      const UnsureItem& item = items_[i];
      if (written_[i] || item.file != file_) continue;
      if (item.key == key) {
        Wrapped("# UNSURE: ", item.message, indent);
        written_[i] = true;
      }
    }
  }
  void Add(const std::string& key, const std::string& message) {
    items_.push_back({file_, key, message});
    written_.push_back(false);
  }
  // The text, with the items no key took in a block at the end.
  std::string Text() {
    bool first = true;
    for (size_t i = 0; i < items_.size(); ++i) {
      if (written_[i] || items_[i].file != file_) continue;
      if (first) Line();
      first = false;
      Wrapped("# UNSURE: ", items_[i].key + ": " + items_[i].message, 0);
      written_[i] = true;
    }
    return out_.str();
  }
  const std::vector<UnsureItem>& items() const { return items_; }

 private:
  void Wrapped(const std::string& lead, const std::string& text, int indent) {
    const std::string pad(static_cast<size_t>(indent), ' ');
    std::istringstream words(text);
    std::string word, line = pad + lead;
    const std::string next_lead = pad + "# " + std::string(lead.size() - 2, ' ');
    bool empty = true;
    while (words >> word) {
      if (!empty && line.size() + 1 + word.size() > kColumns) {
        out_ << line << "\n";
        line = next_lead;
        empty = true;
      }
      line += (empty ? "" : " ") + word;
      empty = false;
    }
    out_ << line << "\n";
  }

  std::string file_;
  std::vector<UnsureItem> items_;
  std::vector<bool> written_;
  std::ostringstream out_;
};

std::string BodyName(const mjModel& m, int body) { return m.names + m.name_bodyadr[body]; }
std::string JointName(const mjModel& m, int joint) { return m.names + m.name_jntadr[joint]; }

// "{body: b, position_offset: [...], position_weight: w, orientation_weight: o}" as the two
// halves of a target's line: up to the offset, and the weights.
std::pair<std::string, std::string> TargetLine(const mjModel& m, const std::string& key,
                                               const BodyPoint& point, double position_weight,
                                               double orientation_weight) {
  std::string head = "  " + key + ":";
  head += std::string(std::max<size_t>(1, 18 - head.size()), ' ');
  std::string first = head + "{body: " + Str(BodyName(m, point.body));
  if (point.offset.norm() > 5e-4) first += ", position_offset: " + Vec(point.offset);
  std::string rest = "position_weight: " + Weight(position_weight);
  if (orientation_weight > 0) rest += ", orientation_weight: " + Weight(orientation_weight);
  return {first, rest + "}"};
}

bool Fits(const std::pair<std::string, std::string>& line) {
  return line.first.size() + 2 + line.second.size() <= kColumns;
}

void WriteTarget(Yaml* y, const std::string& key, const std::pair<std::string, std::string>& line,
                 bool one_line) {
  y->Unsure("targets." + key, 2);
  if (one_line) {
    y->Line(line.first + ", " + line.second);
  } else {
    y->Line(line.first + ",");
    y->Line(std::string(19, ' ') + line.second);
  }
}

void Target(Yaml* y, const mjModel& m, const std::string& key, const BodyPoint& point,
            double position_weight, double orientation_weight) {
  const auto line = TargetLine(m, key, point, position_weight, orientation_weight);
  WriteTarget(y, key, line, Fits(line));
}

// A left and a right target, laid out alike.
void Targets(Yaml* y, const mjModel& m, const std::string& joint, const BodyPoint& left,
             const BodyPoint& right, double position_weight, double orientation_weight) {
  const auto l = TargetLine(m, "left_" + joint, left, position_weight, orientation_weight);
  const auto r = TargetLine(m, "right_" + joint, right, position_weight, orientation_weight);
  const bool one_line = Fits(l) && Fits(r);
  WriteTarget(y, "left_" + joint, l, one_line);
  WriteTarget(y, "right_" + joint, r, one_line);
}

void AllTargets(Yaml* y, const mjModel& m, const HumanoidStructure& h) {
  const auto& [left_leg, right_leg] = h.legs;
  const auto& [left_arm, right_arm] = h.arms;
  y->Comment(
      "Which robot body follows which SMPL joint. The legs are the chains of the kinematic tree "
      "that end lowest, the arms those reaching out sideways from the upper body; left is the "
      "floating base's +y side.");
  y->Line("targets:");
  y->Comment("At SMPL's pelvis height above the hips, for this robot's leg length.", 2);
  Target(y, m, "pelvis", h.pelvis, 1.0, 0.5);
  y->Comment("Hips: where the axes of the hip joints meet, on the body above the knee.", 2);
  Targets(y, m, "hip", left_leg.hip, right_leg.hip, 0.5, 0);
  y->Comment("Knees: the hinge half-way down each leg whose axis crosses it (" +
                 JointName(m, left_leg.knee_joint) + ", " + JointName(m, right_leg.knee_joint) +
                 ").",
             2);
  Targets(y, m, "knee", left_leg.knee, right_leg.knee, 1.0, 0.1);
  y->Comment("Ankles: the last joint above the sole, on the foot.", 2);
  Targets(y, m, "ankle", left_leg.ankle, right_leg.ankle, 1.0, 0.2);
  if (left_leg.toe_body < 0) {
    y->Comment(
        "No toe body: the ball of the foot, a fifth of the sole's length behind its front and a "
        "quarter of the way up to the ankle.",
        2);
  } else {
    y->Comment("Toes: the joint of the body below the foot.", 2);
  }
  Targets(y, m, "foot", left_leg.toe, right_leg.toe, 0.3, 0);
  y->Comment("Near the top of the chest (" + BodyName(m, h.chest) +
                 ", the body both arms hang from): four fifths of the way up from the pelvis to "
                 "the shoulders.",
             2);
  Target(y, m, "spine3", h.spine3, 0.3, 0.5);
  if (h.head_point.body >= 0) {
    if (h.head >= 0) {
      y->Comment("The head body, four tenths of the way down from its top to the shoulders.", 2);
    } else {
      y->Comment(
          "No head body: a point of the chest four tenths of the way down from the top of its "
          "highest geometry to the shoulders.",
          2);
    }
    Target(y, m, "head", h.head_point, 0.3, h.neck_joint ? 0.1 : 0.0);
  } else {
    y->Unsure("targets.head", 2);
  }
  y->Comment("Shoulders: where the axes of the shoulder joints meet, on the upper arm.", 2);
  Targets(y, m, "shoulder", left_arm.shoulder, right_arm.shoulder, 0.5, 0);
  y->Comment("Elbows: the hinge half-way along each arm whose axis crosses it (" +
                 JointName(m, left_arm.elbow_joint) + ", " + JointName(m, right_arm.elbow_joint) +
                 ").",
             2);
  Targets(y, m, "elbow", left_arm.elbow, right_arm.elbow, 1.0, 0.05);
  if (left_arm.hand == m.jnt_bodyid[left_arm.elbow_joint]) {
    y->Comment("No wrist body: the centre of the far end of the forearm's geometry.", 2);
  } else {
    y->Comment("Wrists: the last body of each arm.", 2);
  }
  Targets(y, m, "wrist", left_arm.wrist, right_arm.wrist, 1.0, 0.05);
}

void Feet(Yaml* y, const mjModel& m, const HumanoidStructure& h) {
  y->Line();
  y->Comment(
      "The soles: the rectangle round the lowest points of each foot's collision geometry (the "
      "points the sim's contacts touch), world axes in the rest pose, relative to the foot "
      "body's origin.");
  y->Unsure("feet");
  y->Line("feet:");
  for (int side = 0; side < 2; ++side) {
    const LegStructure& leg = h.legs[side];
    const Sole& s = leg.sole;
    const std::string key = side == 0 ? "left" : "right";
    y->Unsure("feet." + key, 2);
    const std::string head = "  " + key + ":" + (side == 0 ? "  " : " ") + "{";
    const std::string first = head + "body: " + Str(BodyName(m, leg.foot)) + ",";
    std::string rest = "heel_x: " + Num(s.heel_x) + ", toe_x: " + Num(s.toe_x) +
                       ", half_width: " + Num(s.half_width);
    if (std::abs(s.sole_y) >= 5e-4) rest += ", sole_y: " + Num(s.sole_y);
    rest += ", bottom_z: " + Num(s.bottom_z) + "}";
    if (first.size() + 1 + rest.size() <= kColumns) {
      y->Line(first + " " + rest);
    } else {
      y->Line(first);
      y->Line(std::string(head.size(), ' ') + rest);
    }
  }
}

// One "name: degrees" line per joint, indented by `indent`.
void Angles(Yaml* y, const mjModel& m, const std::map<int, double>& angles, int indent) {
  for (const auto& [joint, value] : angles) {
    const bool hinge = m.jnt_type[joint] == mjJNT_HINGE;
    // The config reads degrees and turns them into radians, also for a slide joint's metres.
    y->Line(std::string(static_cast<size_t>(indent), ' ') + Str(JointName(m, joint)) + ": " +
            Num(value / kDegree, hinge ? 1 : 4));
  }
}

void Poses(Yaml* y, const mjModel& m, const HumanoidStructure& h, const DraftOptions& options) {
  y->Line();
  y->Comment(
      "SMPL's rest pose is a T-pose: arms out sideways and straight, legs sloping back a little "
      "(the ankles behind the hips). The joint values that bring this robot there, searched "
      "joint by joint within the limits; joints left out are at 0.");
  y->Unsure("rest_pose");
  if (h.rest_pose.empty()) {
    y->Comment("The zero pose is that already.");
  } else {
    y->Line("rest_pose:");
    Angles(y, m, h.rest_pose, 2);
  }

  y->Line();
  std::string how = h.keyframe.empty() ? std::string("the zero pose")
                                       : "the joint values of keyframe \"" + h.keyframe + "\"";
  if (h.bent_knees) {
    how += ", with the knees bent " + Num(options.knee_bend_deg, 1) +
           " degrees (straight legs are a singular start for the IK) and the soles kept level";
  }
  if (h.bent_elbows) how += ", the elbows bent a little from straight";
  y->Comment("Where a stream starts (and what the posture term pulls towards): " + how +
             "; the feet on the ground (the root height is measured).");
  y->Unsure("initial_pose");
  if (!h.initial_pose.empty()) {
    y->Line("initial_pose:");
    y->Line("  joints:");
    Angles(y, m, h.initial_pose, 4);
  }
}

}  // namespace

std::string RetargetYaml(const retarget::RobotModel& robot, const HumanoidStructure& h,
                         const std::string& file_name, const DraftOptions& options,
                         std::vector<UnsureItem>* unsure) {
  const mjModel& m = robot.model();
  Yaml y("retarget.yaml", h.unsure);
  const bool heavy_legs = h.leg_mass_fraction > kHeavyLegs;
  if (heavy_legs) {
    y.Add("balance",
          "the legs are " + Num(100 * h.leg_mass_fraction, 0) +
              " % of the mass (a person's: about a third), which can put the zero-moment point "
              "a motion needs outside the feet; if kinema_sim validate fails zmp, set "
              "balance.enabled: true");
  }
  y.Comment("Retargeting config of " + robot.name() + ", drafted by kinema_robot suggest from " +
            "the structure and geometry of " + file_name +
            " (never from its names). The keys are documented in "
            "assets/robots/kinema_humanoid/retarget.yaml; this file sets only what differs from "
            "the defaults. Lines marked UNSURE are guesses to check: retarget a clip with "
            "`kinema_retarget --config retarget.yaml --robot " +
            file_name + " metrics CLIP` and validate the motion with kinema_sim and sim.yaml.");
  y.Line();
  y.Line("robot:");
  if (!options.robot_mjcf.empty()) y.Line("  mjcf: " + Str(options.robot_mjcf));
  y.Line("  root_body: " + Str(BodyName(m, h.root)) + "  # the free joint's body");
  y.Line();
  AllTargets(&y, m, h);
  Feet(&y, m, h);
  Poses(&y, m, h, options);
  y.Line();
  y.Comment(
      "A foot in swing keeps its sole this high (m): a swing skimming the floor counts as a foot "
      "sliding in contact in the sim's check.");
  y.Line("contact:");
  y.Line("  swing_clearance: 0.03");
  if (heavy_legs) {
    y.Line();
    y.Unsure("balance");
    y.Line("balance:");
    y.Line("  enabled: false");
  }
  std::string text = y.Text();
  for (const UnsureItem& item : y.items()) {
    if (item.file == "retarget.yaml") unsure->push_back(item);
  }
  return text;
}

std::string SimYaml(const retarget::RobotModel& robot, const HumanoidStructure& h,
                    const std::string& file_name, const DraftOptions& options,
                    std::vector<UnsureItem>* unsure) {
  const mjModel& m = robot.model();
  Yaml y("sim.yaml", h.unsure);
  bool estimated = false;
  for (const JointDrive& d : h.drives) estimated = estimated || (!d.servo && d.estimated);
  if (estimated) {
    y.Add("physics.pd_gains",
          "some joints have no actuator force range to scale their gains from: their torque "
          "limits are estimates from the mass they move; check the tracking and torque in "
          "kinema_sim validate's report");
  }
  y.Comment("Sim node configuration of " + robot.name() + ", drafted by kinema_robot suggest " +
            "from " + file_name +
            ". The keys are documented in assets/robots/unitree_g1/sim.yaml; this file sets only "
            "what differs from the defaults.");
  y.Line();
  y.Line("robot:");
  if (!options.robot_mjcf.empty()) y.Line("  mjcf: " + Str(options.robot_mjcf));
  if (!options.robot_scene.empty()) y.Line("  scene: " + Str(options.robot_scene));
  y.Unsure("robot.feet", 2);
  y.Line("  feet: [" + Str(BodyName(m, h.legs[0].foot)) + ", " + Str(BodyName(m, h.legs[1].foot)) +
         "]  # the bodies that stand on the ground");
  y.Line();
  y.Line("physics:");
  y.Comment("A fall: the pelvis below 0.57 of its standing height (" +
                Num(h.standing_root_height, 2) + " m).",
            2);
  y.Line("  fall_min_root_height_m: " + Num(0.57 * h.standing_root_height, 2));
  std::vector<const JointDrive*> pd;
  for (const JointDrive& d : h.drives) {
    if (!d.servo) pd.push_back(&d);
  }
  if (!pd.empty()) {
    y.Comment(
        "These joints have no position servo, so the physics tracking needs PD gains, [kp "
        "N·m/rad, kd N·m·s/rad]: kp reaches the joint's torque limit at 2/3 rad of error, kd = "
        "kp / 40 s.",
        2);
    y.Unsure("physics.pd_gains", 2);
    y.Line("  pd_gains:");
    for (const JointDrive* d : pd) {
      const PdGains g = GainsForTorqueLimit(d->torque_limit);
      std::string line =
          "    " + Str(JointName(m, d->joint)) + ": [" + Num(g.kp, 1) + ", " + Num(g.kd, 2) + "]";
      line += std::string(std::max<size_t>(1, 40 - line.size()), ' ') + "# " +
              Num(d->torque_limit, 1) + " N·m" + (d->estimated ? ", estimated" : "");
      y.Line(line);
    }
  }
  y.Line();
  y.Line("render:");
  const auto round = [](double v) { return std::round(v / 0.05) * 0.05; };
  y.Comment("The camera framed for a robot " + Num(h.height, 2) + " m tall.", 2);
  y.Line("  camera_distance_m: " + Num(round(2.0 * h.height), 2));
  y.Line("  camera_height_m: " + Num(round(0.57 * h.height), 2));
  y.Line("  physics_offset_m: " + Num(round(0.7 * h.height), 2));
  std::string text = y.Text();
  for (const UnsureItem& item : y.items()) {
    if (item.file == "sim.yaml") unsure->push_back(item);
  }
  return text;
}

}  // namespace kinema::mapping_draft
