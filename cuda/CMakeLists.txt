# retarget_cuda: the GPU backend. Its public headers speak plain buffers and std types (plus core's
# OpenCV-free synthesis.hpp / pipeline.hpp for the adapter), so it configures, builds and tests on
# its own, without OpenCV: `cmake -S cuda -B build-cuda`. Standalone, the few core sources it needs
# (the CPU reference, Image, and — for tests and benchmarks — synthesize()) are compiled here.
cmake_minimum_required(VERSION 3.25)
if(CMAKE_SOURCE_DIR STREQUAL CMAKE_CURRENT_SOURCE_DIR)
  project(RetargetCuda LANGUAGES CXX CUDA)
  set(CMAKE_CXX_STANDARD 20)
  set(CMAKE_CXX_STANDARD_REQUIRED ON)
  set(CMAKE_CXX_EXTENSIONS OFF)
  if(NOT CMAKE_BUILD_TYPE)
    set(CMAKE_BUILD_TYPE Release)
  endif()
  set(RETARGET_WARNINGS -Wall -Wextra -Wpedantic)
  set(RETARGET_CUDA_STANDALONE ON)
  find_package(Threads REQUIRED)
  enable_testing()
endif()

# Turing, Ampere, Ada and Hopper. The tensor-core kernel exists in the 8.0+ images only; 7.5 runs
# the exact kernels.
# Our own variable: CMake fills CMAKE_CUDA_ARCHITECTURES with nvcc's default (7.5 alone for CUDA
# 13) when the language is enabled, which would silently leave out the tensor-core kernel.
set(RETARGET_CUDA_ARCHITECTURES "75;86;89;90" CACHE STRING "CUDA architectures of the GPU backend")
set(CMAKE_CUDA_ARCHITECTURES ${RETARGET_CUDA_ARCHITECTURES})
find_package(CUDAToolkit REQUIRED)

set(RETARGET_CORE_DIR ${CMAKE_CURRENT_SOURCE_DIR}/../core)
set(RETARGET_CUDA_TEST_DIR ${CMAKE_CURRENT_SOURCE_DIR}/../tests/cuda)

if(NOT TARGET retarget_core)
  # Standalone: core's synthesis without OpenCV. synthesis_steps.cpp's cv::resize calls are served
  # by a test-only stand-in (tests/cuda/support); the library itself needs only the CPU reference.
  add_library(retarget_core_synthesis STATIC ${RETARGET_CORE_DIR}/src/image.cpp
                                             ${RETARGET_CORE_DIR}/src/synthesis_cpu.cpp
                                             ${RETARGET_CORE_DIR}/src/synthesis.cpp
                                             ${RETARGET_CORE_DIR}/src/synthesis_steps.cpp)
  target_include_directories(retarget_core_synthesis PUBLIC ${RETARGET_CORE_DIR}/include
                                                     PRIVATE ${RETARGET_CORE_DIR}/src)
  target_include_directories(retarget_core_synthesis SYSTEM PRIVATE ${RETARGET_CUDA_TEST_DIR}/support)
  target_link_libraries(retarget_core_synthesis PUBLIC Threads::Threads)
  set(RETARGET_CUDA_CORE retarget_core_synthesis)
else()
  set(RETARGET_CUDA_CORE retarget_core)
endif()

add_library(retarget_cuda STATIC src/device.cu src/search_exact.cu src/search_tc.cu src/context.cpp src/path_choice.cpp
                          src/backend.cpp)
target_include_directories(retarget_cuda PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include ${RETARGET_CORE_DIR}/include)
set_target_properties(retarget_cuda PROPERTIES CUDA_STANDARD 17 CUDA_ARCHITECTURES "${CMAKE_CUDA_ARCHITECTURES}"
                                               POSITION_INDEPENDENT_CODE ON)
target_compile_options(retarget_cuda PRIVATE $<$<COMPILE_LANGUAGE:CXX>:${RETARGET_WARNINGS}>
                                             $<$<COMPILE_LANGUAGE:CUDA>:-Xcompiler=-Wall>)
# The static runtime keeps the binaries free of a libcudart.so dependency, so the CPU build runs on
# machines with no CUDA installed at all.
target_link_libraries(retarget_cuda PUBLIC CUDA::cudart_static ${RETARGET_CUDA_CORE})

if(RETARGET_CUDA_STANDALONE)
  find_package(GTest REQUIRED)
  include(GoogleTest)
  file(GLOB RETARGET_CUDA_TEST_SOURCES CONFIGURE_DEPENDS ${RETARGET_CUDA_TEST_DIR}/*.cpp)
  add_executable(retarget_cuda_tests ${RETARGET_CUDA_TEST_SOURCES})
  target_link_libraries(retarget_cuda_tests PRIVATE retarget_cuda GTest::gtest_main)
  target_include_directories(retarget_cuda_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)  # tests of cuda/ internals
  target_compile_options(retarget_cuda_tests PRIVATE ${RETARGET_WARNINGS})
  gtest_discover_tests(retarget_cuda_tests DISCOVERY_MODE PRE_TEST DISCOVERY_TIMEOUT 60)
endif()

# The synthesis benchmark (prints tables; never part of ctest; usage in its top comment).
if(RETARGET_CUDA_STANDALONE OR RETARGET_BUILD_BENCHMARKS)
  add_executable(bench_cuda_synthesis bench/bench_cuda_synthesis.cpp)
  target_link_libraries(bench_cuda_synthesis PRIVATE retarget_cuda)
  target_include_directories(bench_cuda_synthesis PRIVATE ${RETARGET_CUDA_TEST_DIR})
  target_compile_options(bench_cuda_synthesis PRIVATE ${RETARGET_WARNINGS})
endif()
