# retarget_core: the engine. OpenCV and the codec libraries are private dependencies; the public
# headers in include/retarget/ expose only our own types.

# Debian's libopencv-core-dev/-imgproc-dev ship no CMake config (that comes with the full
# libopencv-dev), so find the two modules by hand.
find_path(OpenCV_INCLUDE_DIR opencv2/core.hpp PATH_SUFFIXES opencv4 REQUIRED)
find_library(OpenCV_CORE_LIBRARY opencv_core REQUIRED)
find_library(OpenCV_IMGPROC_LIBRARY opencv_imgproc REQUIRED)

find_package(JPEG REQUIRED)
find_package(PNG REQUIRED)
find_package(TIFF REQUIRED)
pkg_check_modules(WEBP REQUIRED IMPORTED_TARGET libwebp libwebpmux libwebpdemux)
pkg_check_modules(EXIF REQUIRED IMPORTED_TARGET libexif)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Boost 1.74 REQUIRED)  # Boost.Graph is header-only for the max-flow we use


file(GLOB RETARGET_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(retarget_core STATIC ${RETARGET_CORE_SOURCES})
target_include_directories(retarget_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                                         PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_include_directories(retarget_core SYSTEM PRIVATE ${OpenCV_INCLUDE_DIR})
target_link_libraries(retarget_core
  PRIVATE ${OpenCV_IMGPROC_LIBRARY} ${OpenCV_CORE_LIBRARY} JPEG::JPEG PNG::PNG TIFF::TIFF
          PkgConfig::WEBP PkgConfig::EXIF nlohmann_json::nlohmann_json Eigen3::Eigen Boost::headers
  PUBLIC Threads::Threads)
target_compile_options(retarget_core PRIVATE ${RETARGET_WARNINGS})
target_compile_definitions(retarget_core PUBLIC RETARGET_VERSION="${PROJECT_VERSION}")

# Tests reach into core's private helpers (the OpenCV bridge) through this interface target.
add_library(retarget_core_private INTERFACE)
target_include_directories(retarget_core_private INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_include_directories(retarget_core_private SYSTEM INTERFACE ${OpenCV_INCLUDE_DIR})
target_link_libraries(retarget_core_private INTERFACE retarget_core ${OpenCV_IMGPROC_LIBRARY} ${OpenCV_CORE_LIBRARY}
                                                Eigen3::Eigen Boost::headers)
