// Importing AMASS motion (.npz with SMPL-H `poses`, `trans`, `mocap_framerate`, as AMASS ships
// it: Z up) into SMPL poses in the codec's convention (Y up, facing +Z), at a chosen frame rate.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "model/motion/npz.h"
#include "model/motion/smpl_body.h"

namespace kinema::model {

// The archive lacks an array, or an array has the wrong shape or non-finite values.
class AmassError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct AmassImportOptions {
  double target_fps = 30.0;  // Hz, the output rate; <= 0 keeps the source rate
  // Rotate the whole motion about Y so that frame 0 has heading 0 (faces +Z), as the 272 data
  // set's face_z_transform step does.
  bool face_z = true;
  // Places the pelvis from `trans` (offsets[0]: pelvis relative to the body-model origin) and
  // gives the joint positions by forward kinematics. The body model itself (and so the true
  // shape from `betas`) is not available here: the neutral skeleton is an approximation of the
  // positions, a few centimetres off; the rotations are exact.
  Skeleton skeleton = NeutralSkeleton();
};

struct AmassMotion {
  double source_fps = 0.0;    // mocap_framerate (or mocap_frame_rate) of the file, Hz
  int64_t source_frames = 0;  // frames in the file
  double fps = 0.0;           // rate of `poses`, Hz
  std::vector<double> betas;  // body shape as stored (informational; empty if absent)
  // Y up. local_rotations from poses[:, 0:66] (root + 21 body joints; hands ignored), the root
  // turned from Z up to Y up (x, y, z) -> (x, z, -y) and, with face_z, about Y; root_position =
  // the same turn of (trans + skeleton.offsets[0]); positions = fk_positions = forward
  // kinematics with `skeleton`. Resampled (model/motion/resample.h) to `fps`.
  std::vector<SmplPose> poses;
};

// Reads an AMASS archive. Throws NpzError/NpyError (unreadable archive or member) or AmassError
// (missing key, `poses` not [T, >= 66], `trans` not [T, 3], T = 0, a non-finite value, a frame
// rate that is not > 0), naming the source.
AmassMotion ImportAmass(const NpzArchive& archive, const AmassImportOptions& options = {});
AmassMotion ImportAmass(const std::string& npz_path, const AmassImportOptions& options = {});

// The Z-up -> Y-up change of axes used above: (x, y, z) -> (x, z, -y), a rotation of -90 deg
// about X.
Eigen::Matrix3d ZUpToYUp();

}  // namespace kinema::model
