#Test suites(GoogleTest, one ctest entry per test case) and benchmarks.
find_package(GTest REQUIRED)
include(GoogleTest)

#Where tests find the bundled samples and, when present, the shared evaluation photos.
set(RETARGET_TEST_DEFINITIONS
    RETARGET_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    RETARGET_SAMPLES_DIR="${PROJECT_SOURCE_DIR}/resources/samples"
    RETARGET_SHARED_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data")

file(GLOB RETARGET_CORE_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/core/*.cpp)
add_executable(retarget_core_tests ${RETARGET_CORE_TEST_SOURCES})
target_link_libraries(retarget_core_tests PRIVATE retarget_core retarget_core_private GTest::gtest_main)
pkg_check_modules(TEST_EXIF REQUIRED IMPORTED_TARGET libexif)
target_link_libraries(retarget_core_tests PRIVATE PkgConfig::TEST_EXIF)
target_compile_definitions(retarget_core_tests PRIVATE ${RETARGET_TEST_DEFINITIONS})
target_include_directories(retarget_core_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})  # support/
target_compile_options(retarget_core_tests PRIVATE ${RETARGET_WARNINGS})
gtest_discover_tests(retarget_core_tests DISCOVERY_MODE PRE_TEST DISCOVERY_TIMEOUT 60)

file(GLOB RETARGET_CLI_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/*.cpp)
add_executable(retarget_cli_tests ${RETARGET_CLI_TEST_SOURCES})
target_link_libraries(retarget_cli_tests PRIVATE retarget_core GTest::gtest_main PkgConfig::TEST_EXIF nlohmann_json::nlohmann_json)
# A library that starts a thread before main(), preloaded into the CLI by the signal tests.
add_library(retarget_early_thread_preload MODULE support/early_thread_preload.cpp)
target_link_libraries(retarget_early_thread_preload PRIVATE Threads::Threads)
target_compile_definitions(retarget_cli_tests PRIVATE ${RETARGET_TEST_DEFINITIONS}
                                                      RETARGET_CLI_PATH="$<TARGET_FILE:retarget>"
                                                      RETARGET_EARLY_THREAD_PRELOAD="$<TARGET_FILE:retarget_early_thread_preload>")
target_compile_options(retarget_cli_tests PRIVATE ${RETARGET_WARNINGS})
target_include_directories(retarget_cli_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})  # support/
add_dependencies(retarget_cli_tests retarget retarget_early_thread_preload)
if(RETARGET_CUDA_ENABLED)
  target_compile_definitions(retarget_cli_tests PRIVATE RETARGET_HAVE_CUDA=1)
endif()
gtest_discover_tests(retarget_cli_tests DISCOVERY_MODE PRE_TEST DISCOVERY_TIMEOUT 60)

# CUDA backend: device probe, CPU-vs-CUDA parity, factory and fallback. Every GPU test skips
# (GTEST_SKIP) where no device or driver is usable.
if(RETARGET_CUDA_ENABLED)
  file(GLOB RETARGET_CUDA_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cuda/*.cpp)
  add_executable(retarget_cuda_tests ${RETARGET_CUDA_TEST_SOURCES})
  target_link_libraries(retarget_cuda_tests PRIVATE retarget_cuda retarget_core GTest::gtest_main)
  target_include_directories(retarget_cuda_tests PRIVATE ${PROJECT_SOURCE_DIR}/cuda/src)  # tests of cuda/ internals
  target_compile_definitions(retarget_cuda_tests PRIVATE ${RETARGET_TEST_DEFINITIONS} RETARGET_CUDA_FULL_BUILD=1)
  target_compile_options(retarget_cuda_tests PRIVATE ${RETARGET_WARNINGS})
  gtest_discover_tests(retarget_cuda_tests DISCOVERY_MODE PRE_TEST DISCOVERY_TIMEOUT 60)

  # cuda/ must configure, build and run its tests on its own, with no OpenCV (the GPU machine has
  # none): an OpenCV include slipping into what it compiles fails here, since Debian keeps OpenCV's
  # headers off the default include path. One architecture (7.5, no tensor-core image) keeps it
  # ~30 s; its CUDA tests skip where no GPU is usable, as the full build's do.
  set(RETARGET_CUDA_STANDALONE_DIR ${CMAKE_BINARY_DIR}/cuda-standalone)
  add_test(NAME CudaStandaloneBuildWithoutOpenCV
           COMMAND ${CMAKE_CTEST_COMMAND} --build-and-test ${PROJECT_SOURCE_DIR}/cuda ${RETARGET_CUDA_STANDALONE_DIR}
                   --build-generator ${CMAKE_GENERATOR} --build-noclean --build-target retarget_cuda_tests
                   --build-target bench_cuda_synthesis --build-options -DRETARGET_CUDA_ARCHITECTURES=75
                   --test-command ${RETARGET_CUDA_STANDALONE_DIR}/retarget_cuda_tests --gtest_brief=1)
  set_tests_properties(CudaStandaloneBuildWithoutOpenCV PROPERTIES TIMEOUT 600 RUN_SERIAL TRUE)
endif()

if(RETARGET_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()

# The editor's tests (unit tests without a display, and an end-to-end run under Xvfb).
if(RETARGET_GUI_ENABLED)
  add_subdirectory(gui)
endif()

add_subdirectory(fuzz)
