// Upper-body posing: trunk bend over the three spine joints, head, and arms by direction or by
// two-bone IK toward a wrist target. Writes local rotations into BodyFrame::upper.
//
// Arm frames: an ArmPose is expressed in its collar's frame (which follows the trunk). With no
// rotation the SMPL arms point sideways (T-pose): +X for the left arm, -X for the right.
// Elbow flexion is a hinge about the elbow's -Y (left) / +Y (right) axis, angle >= 0.
#pragma once

#include <Eigen/Core>

#include "model/dataset/body_plan.h"
#include "model/dataset/clip.h"

namespace kinema::model::synthesis {

// Trunk posture, rad, split over spine1/spine2/spine3 as 0.4/0.35/0.25.
struct TrunkPose {
  double flex = 0.0;   // + forward
  double bend = 0.0;   // + toward the left side
  double twist = 0.0;  // + shoulders turned to the left
};
void SetTrunk(const TrunkPose& trunk, JointQuaternions* upper);

// Head and neck, rad, split 0.4 neck / 0.6 head.
struct HeadPose {
  double pitch = 0.0;  // + looking down
  double yaw = 0.0;    // + looking to the left
  double roll = 0.0;   // + tilted toward the left shoulder
};
void SetHead(const HeadPose& head, JointQuaternions* upper);

struct ArmPose {
  Eigen::Vector3d upper_dir = -Eigen::Vector3d::UnitY();  // shoulder -> elbow, collar frame
  Eigen::Vector3d bend_dir = Eigen::Vector3d::UnitZ();    // where the forearm bends toward
  double elbow = 0.0;                                     // rad, flexion in [0, 2.6]
  double wrist = 0.0;                                     // rad, wrist flexion
};
void SetArm(const BodyGeometry& geometry, int side, const ArmPose& arm, JointQuaternions* upper);

// The relaxed arm of a style: hanging, abducted by style.arm_abduction, elbow at elbow_rest.
ArmPose RestArm(const BodyStyle& style, int side);
// An arm flexed forward at the shoulder by `flexion` (rad, + = forward, - = backward) and
// abducted by `abduction` (rad, away from the body), the forearm bending forward.
ArmPose SwingArm(int side, double flexion, double abduction, double elbow);

// Two-bone IK of one arm toward `wrist` (pelvis frame, m), the elbow pointing toward `pole`
// (pelvis frame, unit). Uses the trunk and collar rotations already in `upper`; writes the
// shoulder and elbow. Returns false if the target was out of reach (the arm points at it).
bool ReachArm(const BodyGeometry& geometry, int side, const Eigen::Vector3d& wrist,
              const Eigen::Vector3d& pole, JointQuaternions* upper);

// The wrist joint's position in the pelvis frame from the rotations in `upper`, m.
Eigen::Vector3d WristPosition(const BodyGeometry& geometry, int side,
                              const JointQuaternions& upper);

// Base posture of a style: trunk lean, head, relaxed arms.
void SetRestUpperBody(const BodyGeometry& geometry, const BodyStyle& style,
                      JointQuaternions* upper);

// Slerp of every upper-body joint from `a` toward `b` by w in [0, 1].
void BlendUpper(const JointQuaternions& a, const JointQuaternions& b, double w,
                JointQuaternions* out);

// Blends one arm (collar, shoulder, elbow, wrist of `side`) from `a` toward `b` by w.
void BlendArm(int side, const JointQuaternions& b, double w, JointQuaternions* a);

}  // namespace kinema::model::synthesis
