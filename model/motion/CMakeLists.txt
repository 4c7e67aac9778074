# The 272-dim motion codec, the SMPL body, resampling and motion files (.npy, .npz, BVH, AMASS,
# SmplFrame recordings): plain C++ with Eigen and libzip.
kinema_library(motion
  SOURCES amass.cc bvh.cc conversions.cc features.cc motion_codec.cc motion_input.cc
          normalizer.cc npy.cc npz.cc resample.cc rotation.cc smpl_body.cc
          smpl_frame_conversion.cc
  PUBLIC_DEPS kinema::msgs Eigen3::Eigen
  PRIVATE_DEPS PkgConfig::LIBZIP)
