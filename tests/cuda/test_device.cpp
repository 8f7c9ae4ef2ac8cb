// The CUDA probe answers on every machine: a usable device with sane properties, or a reason.
#include <gtest/gtest.h>

#include "retarget_cuda/device.hpp"

TEST(CudaDevice, ProbeReportsDeviceOrReason) {
  const retarget_cuda::DeviceInfo info = retarget_cuda::probe_device();
  if (!info.available) {
    EXPECT_FALSE(info.reason.empty());
    GTEST_SKIP() << "no usable CUDA device: " << info.reason;
  }
  EXPECT_FALSE(info.name.empty());
  EXPECT_GE(info.compute_major, 7);  // the build targets Turing (7.5) and newer
  EXPECT_GT(info.memory_bytes, 0u);
}
