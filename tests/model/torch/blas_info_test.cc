#include "model/torch/blas_info.h"

#include <gtest/gtest.h>

#include <ostream>

#include "model/torch/torch_runtime.h"

namespace kinema::model {

// Readable failure messages ("reference BLAS" instead of a byte dump); found by GoogleTest via ADL.
void PrintTo(BlasVendor vendor, std::ostream* out) { *out << BlasVendorName(vendor); }

namespace {

// Fails when LibTorch calls the reference BLAS, as it does when the alternatives system points
// libblas.so.3 at /usr/lib/x86_64-linux-gnu/blas/ (many times slower than OpenBLAS).
TEST(BlasInfoTest, LoadedBlasIsNotTheReferenceOne) {
  // Run a linear layer first so the BLAS is the one LibTorch itself has been calling.
  ASSERT_LT(RunLinearLayerCheck(64, 64, 2, 1).max_abs_error, 1e-4);
  const BlasInfo blas = QueryLoadedBlas();
  ASSERT_NE(blas.vendor, BlasVendor::kNotLoaded) << "no sgemm_ in the process";
  EXPECT_NE(blas.vendor, BlasVendor::kReference)
      << "LibTorch calls the reference BLAS at " << blas.library_path
      << "; run launch/setup.sh (it selects OpenBLAS) or: update-alternatives --set "
         "libblas.so.3-x86_64-linux-gnu /usr/lib/x86_64-linux-gnu/openblas-openmp/libblas.so.3";
  EXPECT_FALSE(blas.library_path.empty());
}

TEST(BlasInfoTest, OpenBlasUsesOpenMpLikeLibTorch) {
  RunLinearLayerCheck(8, 8, 1, 1);
  const BlasInfo blas = QueryLoadedBlas();
  if (blas.vendor == BlasVendor::kOpenBlas) {
    EXPECT_EQ(blas.threading, "OpenMP")
        << blas.config << ": install libopenblas0-openmp (pthreads OpenBLAS oversubscribes "
        << "the cores LibTorch's OpenMP pool already uses)";
    EXPECT_NE(blas.config.find("OpenBLAS"), std::string::npos) << blas.config;
  } else {
    EXPECT_NE(blas.vendor, BlasVendor::kReference);
  }
}

TEST(BlasInfoTest, VendorNamesAreReadable) {
  EXPECT_STREQ(BlasVendorName(BlasVendor::kReference), "reference BLAS");
  EXPECT_STREQ(BlasVendorName(BlasVendor::kOpenBlas), "OpenBLAS");
}

}  // namespace
}  // namespace kinema::model
