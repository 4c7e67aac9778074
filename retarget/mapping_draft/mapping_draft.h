// kinema_robot suggest: a first retarget.yaml and sim.yaml for a humanoid, drafted from the
// structure and geometry of its MJCF, never from its names.
//
// What is found and how (humanoid_structure.h has the details):
//   - the limbs: the kinematic tree below the floating base (the free joint's body) is cut into
//     chains ending in leaf bodies; the legs are the two that end lowest, one on each side of the
//     sagittal plane (left is +y of the floating base, the side MuJoCo humanoids put on the
//     left); the arms the two that reach out sideways from the rest; the body both arms hang
//     from is the chest, and a leaf rising above it in the middle the head;
//   - forward is +x (the retargeter's convention), checked against the feet: each foot must
//     reach further ahead of its ankle than behind it;
//   - the knee and the elbow: the hinge in the middle of the limb whose axis is most nearly
//     perpendicular to the limb and to the forward direction; hip and shoulder: where the axes
//     of the joints above it (the first bodies of the chain) meet, at the origin of the body
//     nearest that point;
//   - the soles: the bottom of each foot's collision geometry; toes and wrists the robot has no
//     body for: points on the foot and at the end of the forearm;
//   - the rest pose (SMPL's T-pose with straight arms, its legs sloping back a little): the
//     joint angles that bring the robot's arms out sideways and straight, searched joint by
//     joint within the limits;
//   - the initial pose: the first keyframe, with bent knees (and bent elbows where the zero pose
//     has them at right angles) where they would be straight;
//   - sim.yaml: the feet, PD gains for joints without a position servo (from their torque
//     limits), the fall height from the standing pelvis height, the camera from the robot's
//     height.
// Every choice the drafter is unsure of is marked in the YAML with a comment "# UNSURE: ..."
// saying what to check, and listed in RobotConfigDraft::unsure.
#pragma once

#include <stdexcept>
#include <string>
#include <vector>

namespace kinema::mapping_draft {

// The robot file cannot be drafted for: it does not load, has no floating base, or is not a
// humanoid (no two legs and two arms). what() is one line naming the file and what is missing.
class DraftError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct DraftOptions {
  // Written as robot.mjcf of both drafts (a path relative to where they are written, or
  // absolute); empty: the drafts name no robot file and the commands take --robot.
  std::string robot_mjcf;
  // Written as the sim draft's robot.scene (an MJCF that includes the robot and adds a floor);
  // empty: none (give --scene).
  std::string robot_scene;
  // Knee flexion of the initial pose where the keyframe (or the zero pose) has straight legs,
  // degrees; straight legs are a singular start for the IK.
  double knee_bend_deg = 23.0;
};

// One choice the drafter is unsure of: where it is and what to check.
struct UnsureItem {
  std::string file;     // "retarget.yaml" or "sim.yaml"
  std::string key;      // dotted key, e.g. "targets.head"
  std::string message;  // what was guessed and what to check
};

struct RobotConfigDraft {
  std::string robot_name;     // the MJCF model name
  std::string retarget_yaml;  // text of retarget.yaml (loads with retarget::LoadMappingConfig)
  std::string sim_yaml;       // text of sim.yaml (loads with sim::LoadSimSettings)
  std::vector<UnsureItem> unsure;
};

// Drafts both configs for the robot in `mjcf_path`. The retarget draft is checked before it is
// returned: it parses and fits the robot (retarget::RetargetModel::Create). Throws DraftError.
// Compiles the MJCF once (meshes included); thread-compatible.
RobotConfigDraft DraftRobotConfigs(const std::string& mjcf_path, const DraftOptions& options = {});

// Writes `draft` as DIRECTORY/retarget.yaml and DIRECTORY/sim.yaml (creating the directory).
// Throws DraftError naming the file if one exists and `overwrite` is false, or if a file cannot
// be written. Returns the two paths written.
std::vector<std::string> WriteRobotConfigDraft(const RobotConfigDraft& draft,
                                               const std::string& directory,
                                               bool overwrite = false);

// "<file> <key>: <message>" per item, one line each: what `kinema_robot suggest` prints.
std::string UnsureList(const RobotConfigDraft& draft);

}  // namespace kinema::mapping_draft
