// Which BLAS library the process actually calls.
//
// LibTorch calls `sgemm_` from libblas.so.3, resolved at load time through Debian's
// alternatives. The answer is read from the loaded process (which shared object provides the
// symbol the dynamic linker binds), not from /etc/alternatives, so it is right even when
// LD_LIBRARY_PATH or LD_PRELOAD change the picture.
#pragma once

#include <string>

namespace kinema::model {

enum class BlasVendor {
  kOpenBlas,   // OpenBLAS (has openblas_get_config)
  kBlis,       // BLIS (has bli_info_get_version_str)
  kMkl,        // Intel MKL (has mkl_get_version_string)
  kReference,  // Netlib reference BLAS: correct but many times slower
  kNotLoaded,  // no sgemm_ in the process
};

// "OpenBLAS", "BLIS", "MKL", "reference BLAS", "not loaded".
const char* BlasVendorName(BlasVendor vendor);

struct BlasInfo {
  BlasVendor vendor = BlasVendor::kNotLoaded;
  std::string library_path;  // resolved path of the shared object that provides sgemm_
  std::string backend_path;  // OpenBLAS only: the libopenblas behind a libblas.so.3 shim
  std::string config;        // vendor's own description, e.g. "OpenBLAS 0.3.21 ... Haswell"
  std::string threading;     // OpenBLAS only: "OpenMP", "pthreads" or "sequential"
};

// Inspects the running process. Never throws.
BlasInfo QueryLoadedBlas();

}  // namespace kinema::model
