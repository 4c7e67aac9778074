#include "model/torch/blas_info.h"

#include <dlfcn.h>

#include <climits>
#include <cstdlib>

namespace kinema::model {
namespace {

// Resolved path of the shared object that defines `address`, or "" if none does.
std::string PathOf(void* address) {
  Dl_info info{};
  if (address == nullptr || dladdr(address, &info) == 0 || info.dli_fname == nullptr) return "";
  char resolved[PATH_MAX];
  return realpath(info.dli_fname, resolved) != nullptr ? resolved : info.dli_fname;
}

// A handle on the shared object that provides `symbol` in the global lookup scope (the object
// the dynamic linker binds LibTorch's calls to), or nullptr. RTLD_NOLOAD: nothing new is loaded;
// the caller dlcloses the handle to drop the extra reference.
void* ProviderHandle(const char* symbol, std::string* path) {
  void* address = dlsym(RTLD_DEFAULT, symbol);
  Dl_info info{};
  if (address == nullptr || dladdr(address, &info) == 0 || info.dli_fname == nullptr) {
    return nullptr;
  }
  *path = PathOf(address);
  return dlopen(info.dli_fname, RTLD_LAZY | RTLD_NOLOAD);
}

}  // namespace

const char* BlasVendorName(BlasVendor vendor) {
  switch (vendor) {
    case BlasVendor::kOpenBlas:
      return "OpenBLAS";
    case BlasVendor::kBlis:
      return "BLIS";
    case BlasVendor::kMkl:
      return "MKL";
    case BlasVendor::kReference:
      return "reference BLAS";
    case BlasVendor::kNotLoaded:
      return "not loaded";
  }
  return "unknown";
}

BlasInfo QueryLoadedBlas() {
  BlasInfo info;
  void* handle = ProviderHandle("sgemm_", &info.library_path);
  if (handle == nullptr) return info;

  // Vendor symbols are looked up in that object and its dependencies only: Debian's OpenBLAS
  // libblas.so.3 is a thin Fortran-interface shim over libopenblas.so.0, while the reference
  // libblas.so.3 depends on nothing that identifies a vendor. Another BLAS that merely happens
  // to be loaded elsewhere in the process (some libraries link libopenblas.so.0) is not seen.

  if (void* fn = dlsym(handle, "openblas_get_config")) {
    info.vendor = BlasVendor::kOpenBlas;
    info.config = reinterpret_cast<char* (*)()>(fn)();
    info.backend_path = PathOf(fn);
    if (void* par = dlsym(handle, "openblas_get_parallel")) {
      switch (reinterpret_cast<int (*)()>(par)()) {
        case 0:
          info.threading = "sequential";
          break;
        case 1:
          info.threading = "pthreads";
          break;
        case 2:
          info.threading = "OpenMP";
          break;
        default:
          info.threading = "unknown";
      }
    }
  } else if (void* fn = dlsym(handle, "bli_info_get_version_str")) {
    info.vendor = BlasVendor::kBlis;
    info.config = std::string("BLIS ") + reinterpret_cast<const char* (*)()>(fn)();
  } else if (dlsym(handle, "mkl_get_version_string") != nullptr) {
    info.vendor = BlasVendor::kMkl;
    info.config = "Intel MKL";
  } else {
    // Netlib's libblas exports the BLAS routines and nothing that identifies it.
    info.vendor = BlasVendor::kReference;
    info.config = "Netlib reference implementation (unoptimised)";
  }
  dlclose(handle);  // drops only the reference RTLD_NOLOAD added
  return info;
}

}  // namespace kinema::model
