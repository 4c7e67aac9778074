// The humanoid found in a MuJoCo model: its limbs, the joints that flex them, the points the
// SMPL joints map to, its soles, rest pose and initial pose. What DraftRobotConfigs writes out,
// found from the kinematic tree, the hinge axes and the collision geometry at qpos0, never from
// names.
//
// Frames: world axes of the model at qpos0 (MuJoCo: z up); forward is +x and left is +y of the
// floating base, checked against the feet (a robot facing elsewhere gets an UNSURE item).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <map>
#include <string>
#include <vector>

#include "retarget/mapping_draft/mapping_draft.h"
#include "retarget/robot_model.h"

namespace kinema::mapping_draft {

// A point fixed to a robot body.
struct BodyPoint {
  int body = -1;                                     // MuJoCo body id
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();  // in the body's frame, m
};

// A sole rectangle as retarget.yaml's feet section takes it: axes parallel to the world's in
// the rest pose, relative to the foot body's origin, m.
struct Sole {
  double heel_x = 0.0, toe_x = 0.0, half_width = 0.0, sole_y = 0.0, bottom_z = 0.0;
};

struct LegStructure {
  std::vector<int> bodies;       // MuJoCo body ids from the first body below the root to the last
  int knee_joint = -1;           // MuJoCo joint id of the knee (flexes the leg)
  int hip_flexion_joint = -1;    // the hip hinge whose axis is nearest the knee's, -1 if none
  int ankle_flexion_joint = -1;  // the same below the knee, -1 if none
  int foot = -1;                 // MuJoCo body id of the body that stands on the ground
  int toe_body = -1;             // a body below the foot (a toe), -1 if none
  // The SMPL joints' points: where the hip joints' axes meet (at a body origin within 3 cm of
  // it), the knee's anchor, the last joint above the sole (on the foot), the toe body's joint or
  // the ball of the foot.
  BodyPoint hip, knee, ankle, toe;
  Sole sole;            // the rectangle round the foot's lowest collision geometry points
  double length = 0.0;  // m: hip -> knee -> ankle
};

struct ArmStructure {
  std::vector<int> bodies;  // MuJoCo body ids from the first body off the chest to the hand
  int elbow_joint = -1;     // MuJoCo joint id of the elbow (flexes the arm)
  int hand = -1;            // the last body of the arm (the wrist's), the elbow's body if none
  // Where the shoulder joints' axes meet (as the hip), the elbow's anchor, and the hand's first
  // joint (or origin), or without a hand body the far end of the forearm's geometry.
  BodyPoint shoulder, elbow, wrist;
};

// How the physics tracking can drive a joint (what sim.yaml must say about it).
struct JointDrive {
  int joint = -1;      // MuJoCo joint id (hinge or slide)
  bool servo = false;  // a position servo drives it (no PD gains needed)
  // N·m: the most its actuator gives (force range, or a motor's control range times its
  // gain), or an estimate from the mass it moves when it has none.
  double torque_limit = 0.0;
  bool estimated = false;  // torque_limit is the estimate
};

struct HumanoidStructure {
  int root = -1;            // MuJoCo body id of the floating base
  int chest = -1;           // the body both arms hang from
  int head = -1;            // a head body above the chest, -1 if the robot has none
  bool neck_joint = false;  // a joint between the chest and the head body
  // The pelvis at SMPL's height above the hips (per metre of leg), spine3 on the chest four
  // fifths of the way up from it to the shoulders, the head; head_point.body is -1 when nothing
  // rises above the shoulders.
  BodyPoint pelvis, spine3, head_point;
  std::array<LegStructure, 2> legs;  // [left, right]
  std::array<ArmStructure, 2> arms;  // [left, right]
  // Joint values, MuJoCo joint id -> rad (metres for a slide joint), where they differ from
  // qpos0: the rest pose (SMPL's T-pose) and the initial pose.
  std::map<int, double> rest_pose, initial_pose;
  std::string keyframe;               // the keyframe the initial pose starts from, "" if none
  bool bent_knees = false;            // the initial pose's knees were bent by the drafter
  bool bent_elbows = false;           // ... and its elbows
  double leg_mass_fraction = 0.0;     // the two legs' mass over the robot's
  std::vector<JointDrive> drives;     // every hinge and slide joint, in joint order
  double height = 0.0;                // m: top of the robot above its soles, initial pose
  double standing_root_height = 0.0;  // m: the root body origin above the soles, initial pose
  std::vector<UnsureItem> unsure;     // choices to check (file "retarget.yaml" or "sim.yaml")
};

// Finds the humanoid in `robot`. Throws DraftError (one line naming `source`) when it has no
// two legs and two arms, or a foot without collision geometry to stand on.
HumanoidStructure FindHumanoidStructure(const retarget::RobotModel& robot,
                                        const std::string& source, const DraftOptions& options);

// PD gains for a joint without a position servo: kp reaches the joint's torque limit at 2/3 rad
// of error, kd = kp / 40 s. `torque_limit` is in N·m; kp N·m/rad, kd N·m·s/rad.
struct PdGains {
  double kp = 0.0, kd = 0.0;
};
PdGains GainsForTorqueLimit(double torque_limit);

}  // namespace kinema::mapping_draft
