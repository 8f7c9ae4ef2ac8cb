# Fuzz targets of the decoders and parsers. Every build replays each target's seed corpus and its
# committed regression inputs (ctest Fuzz.*); with RETARGET_FUZZ=ON (clang, with
# RETARGET_SANITIZE=ON for ASan+UBSan) it also builds the libFuzzer programs fuzz_<target>.
set(RETARGET_FUZZ_TARGETS photo map session plan)
foreach(target IN LISTS RETARGET_FUZZ_TARGETS)
  add_executable(fuzz_replay_${target} fuzz_${target}.cpp replay_main.cpp)
  target_link_libraries(fuzz_replay_${target} PRIVATE retarget_core)
  target_compile_options(fuzz_replay_${target} PRIVATE ${RETARGET_WARNINGS})
  add_test(NAME Fuzz.${target}.ReplaysCorpusAndRegressions
           COMMAND fuzz_replay_${target} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${target}
                   ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${target})
  if(RETARGET_FUZZ)
    add_executable(fuzz_${target} fuzz_${target}.cpp)
    target_link_libraries(fuzz_${target} PRIVATE retarget_core)
    target_compile_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
    target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
  endif()
endforeach()
