#include "model/dependency_check.h"

#include <unistd.h>
#include <zip.h>

#include <filesystem>
#include <sstream>
#include <thread>

#include "model/torch/blas_info.h"

namespace kinema::model {
namespace {

msgs::DependencyCheck CheckThreads(const TorchRuntimeConfig& config) {
  msgs::DependencyCheck check{"LibTorch", TorchVersion(), false, ""};
  const int requested = config.intra_op_threads > 0
                            ? config.intra_op_threads
                            : static_cast<int>(std::thread::hardware_concurrency());
  const int effective = ApplyTorchRuntime(config);
  const int workers = MeasureParallelWorkers();
  check.ok = effective == requested && workers == effective;
  std::ostringstream detail;
  detail << effective << " intra-op threads (requested " << requested
         << (config.intra_op_threads == 0 ? " = all cores" : "") << "), " << workers
         << " took part in a parallel loop";
  check.detail = detail.str();
  return check;
}

msgs::DependencyCheck CheckBlas() {
  const BlasInfo blas = QueryLoadedBlas();
  msgs::DependencyCheck check{"BLAS", BlasVendorName(blas.vendor), false, ""};
  const bool optimised = blas.vendor == BlasVendor::kOpenBlas || blas.vendor == BlasVendor::kBlis ||
                         blas.vendor == BlasVendor::kMkl;
  // OpenBLAS built for pthreads fights LibTorch's OpenMP pool for the same cores.
  check.ok = optimised && (blas.vendor != BlasVendor::kOpenBlas || blas.threading == "OpenMP");
  std::ostringstream detail;
  detail << blas.library_path;
  if (!blas.backend_path.empty() && blas.backend_path != blas.library_path) {
    detail << " -> " << blas.backend_path;
  }
  detail << ": " << blas.config;
  if (!blas.threading.empty()) detail << ", " << blas.threading << " threading";
  if (blas.vendor == BlasVendor::kReference) {
    detail << " -- select OpenBLAS: update-alternatives --set libblas.so.3-x86_64-linux-gnu "
              "/usr/lib/x86_64-linux-gnu/openblas-openmp/libblas.so.3";
  }
  check.detail = detail.str();
  return check;
}

msgs::DependencyCheck CheckLinearLayer() {
  msgs::DependencyCheck check{"LibTorch linear", TorchVersion(), false, ""};
  constexpr int kWidth = 1792;  // the published diffusion head's width
  const LinearLayerCheck r = RunLinearLayerCheck(kWidth, kWidth, /*batch=*/2, /*repeats=*/21);
  check.ok = r.max_abs_error < 1e-3;
  const double gigabytes = 4.0 * kWidth * kWidth / 1e9;
  std::ostringstream detail;
  detail << kWidth << "x" << kWidth << " at batch 2: " << r.milliseconds << " ms (median), "
         << gigabytes / (r.milliseconds / 1e3) << " GB/s of weights, max error " << r.max_abs_error
         << " vs double loop";
  check.detail = detail.str();
  return check;
}

msgs::DependencyCheck CheckZip() {
  msgs::DependencyCheck check{"libzip", zip_libzip_version(), false, ""};
  // Write a one-entry archive and read the entry back: what the .npz and .pth loaders do.
  const std::string path = (std::filesystem::temp_directory_path() /
                            ("kinema-doctor-" + std::to_string(::getpid()) + ".zip"))
                               .string();
  const std::string payload = "kinema";
  int error = 0;
  if (zip_t* out = zip_open(path.c_str(), ZIP_CREATE | ZIP_TRUNCATE, &error)) {
    zip_source_t* source = zip_source_buffer(out, payload.data(), payload.size(), 0);
    if (source == nullptr || zip_file_add(out, "entry.bin", source, ZIP_FL_OVERWRITE) < 0) {
      zip_source_free(source);
    }
    zip_close(out);
  }
  std::string read_back;
  if (zip_t* in = zip_open(path.c_str(), ZIP_RDONLY, &error)) {
    if (zip_file_t* file = zip_fopen(in, "entry.bin", 0)) {
      char buffer[16] = {};
      const zip_int64_t n = zip_fread(file, buffer, sizeof(buffer));
      if (n > 0) read_back.assign(buffer, static_cast<size_t>(n));
      zip_fclose(file);
    }
    zip_discard(in);
  }
  std::filesystem::remove(path);
  check.ok = read_back == payload;
  check.detail = check.ok ? "wrote and read back a one-entry archive"
                          : "could not write and read back " + path;
  return check;
}

}  // namespace

std::vector<msgs::DependencyCheck> CheckDependencies(const TorchRuntimeConfig& config) {
  return {CheckThreads(config), CheckBlas(), CheckLinearLayer(), CheckZip()};
}

}  // namespace kinema::model
