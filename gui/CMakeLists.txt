# retarget-studio, the editor (GLFW + Dear ImGui + OpenGL 3.3 through libepoxy). The editor itself
# arrives with issue 6; this file already decides whether its libraries are present so that the
# RETARGET_WITH_GUI switch behaves the same from the first commit on.
set(RETARGET_GUI_ENABLED OFF PARENT_SCOPE)
if(RETARGET_WITH_GUI STREQUAL "OFF")
  return()
endif()
find_package(glfw3 3.3 QUIET)
pkg_check_modules(EPOXY QUIET IMPORTED_TARGET epoxy)
find_path(IMGUI_INCLUDE_DIR imgui.h PATH_SUFFIXES imgui)
set(IMGUI_BACKENDS_DIR /usr/share/doc/libimgui-dev/examples/backends)
if(NOT glfw3_FOUND OR NOT EPOXY_FOUND OR NOT IMGUI_INCLUDE_DIR OR NOT EXISTS ${IMGUI_BACKENDS_DIR}/imgui_impl_glfw.cpp)
  if(RETARGET_WITH_GUI STREQUAL "ON")
    message(FATAL_ERROR "RETARGET_WITH_GUI=ON but GLFW 3.3, libepoxy or libimgui-dev is missing")
  endif()
  message(STATUS "GUI libraries not found: the editor is not built")
  return()
endif()
# The editor's sources land here with issue 6.
