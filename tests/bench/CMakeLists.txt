# Benchmarks print figures; they are never part of ctest. Run them from the build tree, e.g.
# `build/tests/bench/bench_seams` or `tests/bench/seams_vs_liblqr.sh build`.
find_package(benchmark REQUIRED)
file(GLOB RETARGET_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
foreach(src ${RETARGET_BENCH_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE retarget_core benchmark::benchmark)
  target_compile_definitions(${name} PRIVATE ${RETARGET_TEST_DEFINITIONS})
  target_compile_options(${name} PRIVATE ${RETARGET_WARNINGS})
endforeach()
