// Which M-step path each kind of device gets (cuda/src/path_choice.hpp), checked on the CPU from
// the devices' limits, since this project can run only on Hopper: the tensor-core tiles need
// compute capability 8.0+ and 108–210 KB of shared memory per block (cuda/DESIGN.md), which every
// patch size finds on Hopper's 227 KB and none on the 99 KB of Ampere and Ada consumer cards.
// Those devices run the exact kernel alone, and `auto` then takes the CPU (backend.cpp).
#include <gtest/gtest.h>

#include <cstdio>
#include <string>

#include "kernels.hpp"
#include "path_choice.hpp"

namespace {

using retarget_cuda::SearchPath;
using retarget_cuda::detail::DeviceLimits;
using retarget_cuda::detail::tensor_path_for;

// cudaDeviceProp::sharedMemPerBlockOptin of each generation.
const DeviceLimits kHopper{9, 0, true, 232448};  // H100, H200: 227 KB
const DeviceLimits kA100{8, 0, true, 166912};    // 163 KB
const DeviceLimits kAda{8, 9, true, 101376};     // RTX 4090, L4, L40: 99 KB (RTX 30xx, A10 alike)
const DeviceLimits kTuring{7, 5, false, 65536};  // T4, RTX 20xx: no tensor-core kernel is built

bool tensor(const DeviceLimits& d, int patch, SearchPath path, std::string* why = nullptr,
            bool* f16 = nullptr) {
  bool half = false;
  const bool tc = tensor_path_for(d, patch, path, half, why);
  if (!tc || path == SearchPath::tensor_tf32) {
    EXPECT_FALSE(half) << "patch " << patch;
  }
  if (tc && path == SearchPath::tensor_f16) {
    EXPECT_TRUE(half) << "patch " << patch;
  }
  if (f16) *f16 = half;
  return tc;
}

TEST(CudaPathChoice, HopperRanksEveryTensorPatchOnTheTensorCores) {
  for (int patch = 3; patch <= retarget_cuda::detail::kMaxTcPatch; patch += 2)
    for (SearchPath path : {SearchPath::automatic, SearchPath::tensor_f16, SearchPath::tensor_tf32}) {
      std::string why;
      EXPECT_TRUE(tensor(kHopper, patch, path, &why)) << "patch " << patch << ": " << why;
      EXPECT_TRUE(why.empty());
    }
  std::string why;
  EXPECT_FALSE(tensor(kHopper, 9, SearchPath::automatic, &why));
  EXPECT_NE(why.find("9x9 patches exceed"), std::string::npos) << why;
  EXPECT_FALSE(tensor(kHopper, 7, SearchPath::exact_simt, &why));
  EXPECT_NE(why.find("exact path was asked for"), std::string::npos) << why;
}

TEST(CudaPathChoice, ConsumerAmpereAndAdaCardsHaveNoTile) {
  for (int patch = 3; patch <= retarget_cuda::detail::kMaxTcPatch; patch += 2)
    for (SearchPath path : {SearchPath::automatic, SearchPath::tensor_tf32}) {
      std::string why;
      EXPECT_FALSE(tensor(kAda, patch, path, &why)) << "patch " << patch;
      EXPECT_NE(why.find("of shared memory per block, the device allows 99 KB"), std::string::npos) << why;
      if (patch == 7 && path == SearchPath::automatic) std::printf("[ 99 KB, 7x7 ] %s\n", why.c_str());
    }
}

TEST(CudaPathChoice, TuringHasNoTensorKernel) {
  std::string why;
  EXPECT_FALSE(tensor(kTuring, 7, SearchPath::automatic, &why));
  EXPECT_NE(why.find("compute capability 7.5 (it needs 8.0 or newer)"), std::string::npos) << why;
}

TEST(CudaPathChoice, A100FitsOnlyTheSmallerTiles) {
  // 163 KB: the 7x7 tiles (FP16 210 KB, TF32 195 KB) do not fit, the 3x3 ones (139 / 108 KB) do,
  // and of the 5x5 ones (171 / 145 KB) only TF32's, which `automatic` then takes.
  EXPECT_FALSE(tensor(kA100, 7, SearchPath::automatic));
  EXPECT_FALSE(tensor(kA100, 7, SearchPath::tensor_tf32));
  bool f16 = false;
  EXPECT_TRUE(tensor(kA100, 3, SearchPath::automatic, nullptr, &f16));
  EXPECT_TRUE(f16);
  EXPECT_TRUE(tensor(kA100, 3, SearchPath::tensor_tf32));
  EXPECT_TRUE(tensor(kA100, 5, SearchPath::automatic, nullptr, &f16));
  EXPECT_FALSE(f16);
  EXPECT_FALSE(tensor(kA100, 5, SearchPath::tensor_f16));
  EXPECT_TRUE(tensor(kHopper, 5, SearchPath::automatic, nullptr, &f16));
  EXPECT_TRUE(f16);
  for (int patch = 3; patch <= 7; patch += 2)
    std::printf("[ tile bytes ] %dx%d: FP16 %zu, TF32 %zu\n", patch, patch,
                retarget_cuda::detail::tc_shared_bytes(patch, true),
                retarget_cuda::detail::tc_shared_bytes(patch, false));
}

}  // namespace
