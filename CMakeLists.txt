# Retarget Studio: content-aware image retargeting (Dong et al., TVCG 2014).
cmake_minimum_required(VERSION 3.25)
project(RetargetStudio VERSION 0.1.0 DESCRIPTION "Content-aware image retargeting" LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

# AUTO turns a component on when its toolchain or libraries are found.
set(RETARGET_WITH_CUDA AUTO CACHE STRING "Build the CUDA backend (ON, OFF, AUTO)")
set(RETARGET_WITH_GUI AUTO CACHE STRING "Build the retarget-studio editor (ON, OFF, AUTO)")
set_property(CACHE RETARGET_WITH_CUDA PROPERTY STRINGS ON OFF AUTO)
set_property(CACHE RETARGET_WITH_GUI PROPERTY STRINGS ON OFF AUTO)
option(RETARGET_BUILD_TESTS "Build the GoogleTest suites" ON)
option(RETARGET_BUILD_BENCHMARKS "Build the Google Benchmark programs" ON)
option(RETARGET_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(RETARGET_FUZZ "Build the libFuzzer programs of tests/fuzz (needs clang)" OFF)
option(RETARGET_WERROR "Treat compiler warnings in our C++ code as errors (CI's second build)" OFF)

set(RETARGET_WARNINGS -Wall -Wextra -Wpedantic)
if(RETARGET_WERROR)
  list(APPEND RETARGET_WARNINGS -Werror)
endif()
if(RETARGET_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
if(RETARGET_FUZZ)
  # Coverage instrumentation everywhere; only the fuzz programs link libFuzzer's main().
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

find_package(Threads REQUIRED)
find_package(PkgConfig REQUIRED)
find_package(nlohmann_json 3 REQUIRED)

# --- CUDA -------------------------------------------------------------------------------------
set(RETARGET_CUDA_ENABLED OFF)
if(NOT RETARGET_WITH_CUDA STREQUAL "OFF")
  include(CheckLanguage)
  check_language(CUDA)
  if(CMAKE_CUDA_COMPILER)
    enable_language(CUDA)
    set(RETARGET_CUDA_ENABLED ON)
  elseif(RETARGET_WITH_CUDA STREQUAL "ON")
    message(FATAL_ERROR "RETARGET_WITH_CUDA=ON but no CUDA compiler (nvcc) was found")
  endif()
endif()

enable_testing()

add_subdirectory(core)
if(RETARGET_CUDA_ENABLED)
  add_subdirectory(cuda)
endif()
add_subdirectory(gui)
add_subdirectory(core/cli)
if(RETARGET_BUILD_TESTS)
  add_subdirectory(tests)
endif()
add_subdirectory(packaging)

message(STATUS "Retarget Studio ${PROJECT_VERSION}: CUDA=${RETARGET_CUDA_ENABLED} GUI=${RETARGET_GUI_ENABLED}"
               " tests=${RETARGET_BUILD_TESTS} sanitize=${RETARGET_SANITIZE} werror=${RETARGET_WERROR}")
