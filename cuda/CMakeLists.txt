# retarget_cuda: the GPU backend. Its public header speaks plain buffers and std types only, so it
# configures, builds and tests on its own (no OpenCV): `cmake -S cuda -B build-cuda`.
cmake_minimum_required(VERSION 3.25)
if(CMAKE_SOURCE_DIR STREQUAL CMAKE_CURRENT_SOURCE_DIR)
  project(RetargetCuda LANGUAGES CXX CUDA)
  set(CMAKE_CXX_STANDARD 20)
  set(CMAKE_CXX_STANDARD_REQUIRED ON)
  if(NOT CMAKE_BUILD_TYPE)
    set(CMAKE_BUILD_TYPE Release)
  endif()
  set(RETARGET_WARNINGS -Wall -Wextra -Wpedantic)
  set(RETARGET_CUDA_STANDALONE ON)
  enable_testing()
endif()

# Turing, Ampere, Ada and Hopper.
if(NOT DEFINED CMAKE_CUDA_ARCHITECTURES OR CMAKE_CUDA_ARCHITECTURES STREQUAL "52")
  set(CMAKE_CUDA_ARCHITECTURES 75 86 89 90)
endif()
find_package(CUDAToolkit REQUIRED)

add_library(retarget_cuda STATIC src/device.cu)
target_include_directories(retarget_cuda PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
set_target_properties(retarget_cuda PROPERTIES CUDA_STANDARD 17 CUDA_ARCHITECTURES "${CMAKE_CUDA_ARCHITECTURES}"
                                               POSITION_INDEPENDENT_CODE ON)
# The static runtime keeps the binaries free of a libcudart.so dependency, so the CPU build runs on
# machines with no CUDA installed at all.
target_link_libraries(retarget_cuda PUBLIC CUDA::cudart_static)

if(RETARGET_CUDA_STANDALONE)
  find_package(GTest REQUIRED)
  include(GoogleTest)
  add_executable(retarget_cuda_tests ${CMAKE_CURRENT_SOURCE_DIR}/../tests/cuda/test_device.cpp)
  target_link_libraries(retarget_cuda_tests PRIVATE retarget_cuda GTest::gtest_main)
  gtest_discover_tests(retarget_cuda_tests DISCOVERY_MODE PRE_TEST)
endif()
