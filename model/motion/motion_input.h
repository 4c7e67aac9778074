// Motion files as SmplFrame sequences (kinema_retarget's batch and metrics modes, the tests), and
// robot motion out as .npz. The retarget library never sees these formats (it does not depend on
// the model library): they are decoded here with the codec and handed over as SmplFrames, the
// retarget node's input on the wire.
//
//   .npy   272-dim features [T, 272] (de-normalised), at `npy_fps` (the data set's clips: 60)
//   .npz   AMASS (SMPL-H poses/trans/mocap_framerate, Z up), turned to face +Z
//   .kbag  a recording; its motion/smpl messages, in order (other topics are skipped)
//
// .npy and .npz motions are resampled to `fps` (rotations slerped; an integer ratio copies
// frames), never decimated by dropping feature rows. Their frames carry the motion's own body:
// joint_positions are the forward kinematics of the rotations on the skeleton measured from the
// first frame (MeasureSkeleton: a real clip's subject, a few centimetres off the neutral body;
// an AMASS import's is the neutral one), so each frame is that rigid body, as a generated
// stream's frames are the neutral one.
#pragma once

#include <string>
#include <vector>

#include "model/motion/smpl_body.h"
#include "msgs/recording.h"
#include "msgs/robot_description.h"
#include "msgs/smpl_frame.h"

namespace kinema::model {

struct MotionInput {
  std::vector<msgs::SmplFrame> frames;  // frame = 0..T-1, seq = 0..T-1, last one eos
  double fps = 30.0;                    // Hz
  std::string description;              // e.g. "clip.npy: 1287 frames at 60 fps -> 644 at 30 fps"
  int skipped_records = 0;              // .kbag: records of other topics or undecodable ones
  msgs::RecordingDamage damage;         // .kbag: damage skipped (the frames are the intact ones)
};

struct MotionInputOptions {
  double npy_fps = 60.0;         // Hz, frame rate of a .npy feature file
  double fps = 30.0;             // Hz, output rate for .npy and .npz (a .kbag keeps its frames)
  bool mirror = false;           // mirror left/right (x -> -x), as the data set's "M" clips
  std::string stream = "batch";  // stream id of the frames (a .kbag keeps its own)
};

// Throws std::runtime_error (the codec's, .npz or recording errors) naming the file.
MotionInput LoadMotion(const std::string& path, const MotionInputOptions& options = {});

// One decoded pose as a wire frame (PoseToSmplFrame: rotations as quaternions w x y z,
// positions by forward kinematics on `skeleton`).
msgs::SmplFrame ToSmplFrame(const SmplPose& pose, const Skeleton& skeleton, uint64_t index,
                            double fps, const std::string& stream);

// Writes robot frames as an uncompressed .npz (np.load reads it):
//   time [T] s (frame index / fps), root_pos [T, 3] m (world, Z up), root_quat [T, 4] (w x y z),
//   joint_pos [T, n] rad (m for slide joints), joint_vel [T, n] rad/s, fps [] Hz,
//   joint_names [bytes] UTF-8, the n names in column order separated by '\n'
//     (names = bytes(npz["joint_names"]).decode().split("\n")),
//   model_hash [bytes] UTF-8.
// Throws NpzError / NpyError naming the path.
void WriteRobotNpz(const std::string& path, const std::vector<std::string>& joint_names,
                   const std::string& model_hash, const std::vector<msgs::RobotFrame>& frames,
                   double fps);

}  // namespace kinema::model
