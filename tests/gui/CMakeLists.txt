# retarget-studio tests.
#   retarget_gui_tests: GoogleTest over the display-free model library (no window, no GL).
#   gui_e2e_studio:     starts the real editor under xvfb-run and drives it with xdotool
#                       (skipped, exit 77, when xvfb-run, xdotool or ImageMagick is missing).
#   gui_e2e_recovery:   paints, kills the editor with SIGKILL, restarts it and restores the stroke.
#   gui_e2e_write_failures: exports and a session save that cannot be written.
#   gui_e2e_proxy:      a 24 MP photo edited on its proxy and exported at full resolution.
file(GLOB RETARGET_GUI_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
add_executable(retarget_gui_tests ${RETARGET_GUI_TEST_SOURCES})
target_link_libraries(retarget_gui_tests PRIVATE retarget_gui_model retarget_core GTest::gtest_main)
# GLFW key constants for the shortcut tests come from the model's (header-only) GLFW include path.
target_compile_definitions(retarget_gui_tests PRIVATE ${RETARGET_TEST_DEFINITIONS})
target_compile_options(retarget_gui_tests PRIVATE ${RETARGET_WARNINGS})
target_include_directories(retarget_gui_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests)  # support/
gtest_discover_tests(retarget_gui_tests DISCOVERY_MODE PRE_TEST DISCOVERY_TIMEOUT 60)

# One at a time: two `xvfb-run -a` starting together can pick the same display number, and the
# loser's editor finds no display.
add_test(NAME gui_e2e_studio
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/e2e_studio.sh $<TARGET_FILE:retarget-studio>
                 ${PROJECT_SOURCE_DIR}/resources/samples/dandelions.jpg)
set_tests_properties(gui_e2e_studio PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300 LABELS "gui;e2e" RESOURCE_LOCK xvfb)

add_test(NAME gui_e2e_recovery
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/e2e_recovery.sh $<TARGET_FILE:retarget-studio>
                 ${PROJECT_SOURCE_DIR}/resources/samples/dandelions.jpg)
set_tests_properties(gui_e2e_recovery PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300 LABELS "gui;e2e" RESOURCE_LOCK xvfb)

add_test(NAME gui_e2e_write_failures
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/e2e_write_failures.sh $<TARGET_FILE:retarget-studio>
                 ${PROJECT_SOURCE_DIR}/resources/samples/dandelions.jpg)
set_tests_properties(gui_e2e_write_failures PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300 LABELS "gui;e2e" RESOURCE_LOCK xvfb)

add_test(NAME gui_e2e_proxy
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/e2e_proxy.sh $<TARGET_FILE:retarget-studio>
                 ${PROJECT_SOURCE_DIR}/resources/samples/dandelions.jpg)
set_tests_properties(gui_e2e_proxy PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 900 LABELS "gui;e2e" RESOURCE_LOCK xvfb)
