// Measures of generated (and real) motion: kinematic quality checks for the procedural data set
// (foot sliding during contact, floor penetration, joint speeds and accelerations, joint
// ranges), and realism statistics to compare with real motion and published gait data (jumps:
// height, flight time, crouch depth, hop length and direction, landing knee flexion; walking:
// cadence, stride length, speed, pelvis vertical oscillation).
//
// Positions are SmplPose::positions (world, Y up, floor at y = 0 for generated clips), frames
// evenly spaced at `fps`. Every function is pure and thread-compatible.
#pragma once

#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "model/dataset/clip.h"
#include "model/motion/smpl_body.h"

namespace kinema::model {

// Joint range limits of the checks, rad. Knees and elbows are hinges: their local rotation must
// be a flexion about the hinge axis (knee +X, left elbow -Y, right elbow +Y) within [0, max].
struct JointLimits {
  double knee_max = 2.62;         // 150 deg
  double elbow_max = 2.71;        // 155 deg
  double hinge_tolerance = 0.02;  // rad of backward bend or off-axis rotation allowed
  double hip_max = 2.27;          // 130 deg, magnitude of the hip's local rotation
  double ankle_max = 1.13;        // 65 deg
  double spine_max = 0.7;         // 40 deg, each of spine1/2/3
  double neck_head_max = 0.87;    // 50 deg, neck and head each
  double collar_max = 0.61;       // 35 deg
  double wrist_max = 1.05;        // 60 deg
};

// Accumulated over one or more clips (Merge).
struct KinematicQuality {
  int64_t clips = 0;
  int64_t frames = 0;
  // Foot sliding during contact: per foot and frame pair both labelled with a fixed joint (flat:
  // ankle and toe; on the ball: toe), the largest horizontal speed of the fixed joints.
  int64_t contact_samples = 0;
  double sliding_sum = 0.0;         // m/s, sum over samples
  double max_sliding = 0.0;         // m/s
  double max_contact_height = 0.0;  // m, highest fixed toe joint while in contact (IK reached?)
  // Label-free foot skating: toe joints within 2 cm of the floor in two consecutive frames.
  int64_t near_floor_samples = 0;
  double near_floor_sliding_sum = 0.0;                                // m/s
  double min_joint_height = std::numeric_limits<double>::infinity();  // m
  double max_joint_speed = 0.0;         // m/s, any joint, finite differences
  double max_joint_acceleration = 0.0;  // m/s^2
  double max_angular_speed = 0.0;       // rad/s, any local rotation
  int64_t knee_violations = 0;   // knee-frames bending backwards, off-axis or beyond knee_max
  int64_t elbow_violations = 0;  // elbow-frames likewise
  int64_t range_violations = 0;  // other joint-frames beyond their limit
  // Pelvis height / the skeleton's straight-leg standing pelvis height, over frames with a foot
  // in contact.
  double min_pelvis_ratio = std::numeric_limits<double>::infinity();
  double max_pelvis_ratio = 0.0;

  double mean_sliding() const { return contact_samples ? sliding_sum / contact_samples : 0.0; }
  double mean_near_floor_sliding() const {
    return near_floor_samples ? near_floor_sliding_sum / near_floor_samples : 0.0;
  }
  void Merge(const KinematicQuality& other);
};

// Measures one clip. `contacts` may be empty (then the contact measures stay empty).
KinematicQuality MeasureKinematics(const std::vector<SmplPose>& poses,
                                   const std::vector<FrameContacts>& contacts,
                                   const Skeleton& skeleton, double fps,
                                   const JointLimits& limits = {});

// Knee flexion from joint positions, rad: the angle between thigh (hip -> knee) and shank
// (knee -> ankle). side 0 = left.
double KneeFlexion(const SmplPose& pose, int side);

// One jump found in a motion: both feet off the floor for at least 2 frames at 30 fps.
struct JumpEvent {
  int takeoff_frame = 0;              // last frame with a foot on the floor
  int landing_frame = 0;              // first frame with a foot on the floor again
  double flight_time = 0.0;           // s, airborne frames / fps
  double pelvis_rise = 0.0;           // m, apex of the pelvis above its standing height
  double foot_clearance = 0.0;        // m, the lower foot's highest rise above its contact level
  double crouch_depth = 0.0;          // m, standing pelvis height minus its lowest point in the
                                      // second before take-off (since the previous landing)
  double hop_length = 0.0;            // m, horizontal displacement of the feet
  double hop_direction = 0.0;         // rad, relative to facing: 0 forward, +pi/2 left
  double landing_knee_flexion = 0.0;  // rad, largest mean knee flexion in 0.5 s after landing
};

struct JumpAnalysis {
  double standing_pelvis_height = 0.0;  // m, median over standing frames
  std::vector<JumpEvent> jumps;
};

// Finds and measures the jumps of a motion (positions only, so real and generated data are
// measured the same way). A foot is off the floor when its lowest joint (ankle or toe) is more
// than 3 cm above that foot's contact level (the 10th percentile of its lowest joint's height).
JumpAnalysis AnalyzeJumps(const std::vector<SmplPose>& poses, double fps);

// Walking statistics from foot-contact onsets.
struct GaitStats {
  int strides = 0;
  double cadence = 0.0;             // steps/min
  double stride_length = 0.0;       // m, same foot, onset to onset
  double speed = 0.0;               // m/s, net pelvis displacement, first to last onset
  double pelvis_oscillation = 0.0;  // m, mean peak-to-peak pelvis height per stride
  double duty_factor = 0.0;         // stance fraction of a stride
};

// Gait statistics of a clip from its contact labels (onset = a foot goes from kNone to any
// contact). Returns strides = 0 if fewer than two strides are found.
GaitStats MeasureGait(const std::vector<SmplPose>& poses,
                      const std::vector<FrameContacts>& contacts, double fps);

}  // namespace kinema::model
