// The engine's backend selection with CUDA built in: auto takes the GPU when there is one and
// otherwise falls back to the CPU with a note; cuda without a device is a usage error. These run
// (and pass) on machines without a GPU too.
#include <gtest/gtest.h>

#include "retarget/error.hpp"
#include "retarget_cuda/backend.hpp"
#include "retarget_cuda/device.hpp"

namespace {

using retarget::BackendChoice;

TEST(CudaFactory, CpuChoiceIsTheCpu) {
  std::string note;
  auto b = retarget_cuda::backend_factory()(BackendChoice::cpu, note);
  ASSERT_NE(b, nullptr);
  EXPECT_STREQ(b->name(), "cpu");
  EXPECT_TRUE(note.empty());
}

TEST(CudaFactory, AutomaticTakesCudaOrSaysWhy) {
  const retarget_cuda::DeviceInfo info = retarget_cuda::probe_device();
  std::string note;
  auto b = retarget_cuda::backend_factory()(BackendChoice::automatic, note);
  ASSERT_NE(b, nullptr);
  if (info.available) {
    EXPECT_STREQ(b->name(), "cuda");
    EXPECT_TRUE(note.empty()) << note;
  } else {
    EXPECT_STREQ(b->name(), "cpu");
    EXPECT_EQ(note.rfind("no CUDA device (", 0), 0u) << note;
    EXPECT_NE(note.find("): using the CPU"), std::string::npos) << note;
    EXPECT_NE(note.find(info.reason), std::string::npos) << note;
  }
}

TEST(CudaFactory, CudaChoiceWithoutDeviceIsUsageError) {
  const retarget_cuda::DeviceInfo info = retarget_cuda::probe_device();
  std::string note;
  if (info.available) {
    auto b = retarget_cuda::backend_factory()(BackendChoice::cuda, note);
    ASSERT_NE(b, nullptr);
    EXPECT_STREQ(b->name(), "cuda");
    return;
  }
  try {
    retarget_cuda::backend_factory()(BackendChoice::cuda, note);
    ADD_FAILURE() << "expected Error(usage)";
  } catch (const retarget::Error& e) {
    EXPECT_EQ(e.kind(), retarget::ErrorKind::usage);
    EXPECT_NE(std::string(e.what()).find("CUDA backend is not available"), std::string::npos) << e.what();
  }
}

TEST(CudaFactory, MakeCudaBackendGivesReason) {
  std::string why;
  auto b = retarget_cuda::make_cuda_backend(&why);
  if (b) {
    EXPECT_STREQ(b->name(), "cuda");
    ASSERT_NE(retarget_cuda::backend_stats(*b), nullptr);
    EXPECT_FALSE(retarget_cuda::backend_stats(*b)->device.empty());
  } else {
    EXPECT_FALSE(why.empty());
  }
}

}  // namespace
