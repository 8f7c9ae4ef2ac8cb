# retarget-studio, the editor (GLFW + Dear ImGui + OpenGL 3.3 through libepoxy).
#
# Targets:
#   retarget_gui_model  display-free library (history, target size, sessions, engine link, ...):
#                       what tests/gui unit-tests, with no window and no GL
#   retarget_imgui_backends  Debian's libimgui-dev GLFW/OpenGL3 backends, compiled from the
#                       shipped sources, unmodified and without our warning flags
#   retarget-studio     the editor: panels, GL canvas, the App
set(RETARGET_GUI_ENABLED OFF PARENT_SCOPE)
if(RETARGET_WITH_GUI STREQUAL "OFF")
  return()
endif()
find_package(glfw3 3.3 QUIET)
pkg_check_modules(EPOXY QUIET IMPORTED_TARGET epoxy)
# Debian's imgui.pc brings libstb along (its ImGui is built against the system stb).
pkg_check_modules(IMGUI QUIET IMPORTED_TARGET imgui)
find_path(IMGUI_INCLUDE_DIR imgui.h PATH_SUFFIXES imgui)
set(IMGUI_BACKENDS_DIR /usr/share/doc/libimgui-dev/examples/backends)
if(NOT glfw3_FOUND OR NOT EPOXY_FOUND OR NOT IMGUI_FOUND OR NOT IMGUI_INCLUDE_DIR
   OR NOT EXISTS ${IMGUI_BACKENDS_DIR}/imgui_impl_glfw.cpp)
  if(RETARGET_WITH_GUI STREQUAL "ON")
    message(FATAL_ERROR "RETARGET_WITH_GUI=ON but GLFW 3.3, libepoxy or libimgui-dev is missing")
  endif()
  message(STATUS "GUI libraries not found: the editor is not built")
  return()
endif()
set(RETARGET_GUI_ENABLED ON PARENT_SCOPE)

# --- Display-free model ---------------------------------------------------------------------
file(GLOB RETARGET_GUI_MODEL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/model/*.cpp)
add_library(retarget_gui_model STATIC ${RETARGET_GUI_MODEL_SOURCES})
target_include_directories(retarget_gui_model PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/model)
# shortcuts.cpp takes GLFW's key constants from its header only: no GLFW library, no display.
# (Imported targets are local to this folder, so hand the path on as a plain value.)
get_target_property(GLFW_INCLUDE_DIRS glfw INTERFACE_INCLUDE_DIRECTORIES)
if(GLFW_INCLUDE_DIRS)
  target_include_directories(retarget_gui_model SYSTEM PUBLIC ${GLFW_INCLUDE_DIRS})
endif()
target_link_libraries(retarget_gui_model PUBLIC retarget_core PRIVATE nlohmann_json::nlohmann_json)
target_compile_options(retarget_gui_model PRIVATE ${RETARGET_WARNINGS})

# --- Dear ImGui backends (Debian ships them as sources) -------------------------------------
# The OpenGL3 backend uses its own embedded loader unless told otherwise; we give it libepoxy's
# declarations instead (force-included), so the process has exactly one GL loader.
add_library(retarget_imgui_backends STATIC ${IMGUI_BACKENDS_DIR}/imgui_impl_glfw.cpp
                                           ${IMGUI_BACKENDS_DIR}/imgui_impl_opengl3.cpp)
target_include_directories(retarget_imgui_backends SYSTEM PUBLIC ${IMGUI_INCLUDE_DIR} ${IMGUI_INCLUDE_DIR}/backends)
target_compile_definitions(retarget_imgui_backends PRIVATE IMGUI_IMPL_OPENGL_LOADER_CUSTOM)
target_compile_options(retarget_imgui_backends PRIVATE -include epoxy/gl.h -w)
# Our backends come first on the link line, so libimgui.a's own prebuilt copies are never pulled.
target_link_libraries(retarget_imgui_backends PUBLIC PkgConfig::IMGUI glfw PkgConfig::EPOXY ${CMAKE_DL_LIBS})

# --- Shaders, embedded at build time --------------------------------------------------------
file(GLOB RETARGET_SHADERS CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/shaders/*.glsl)
set(RETARGET_SHADER_HEADER ${CMAKE_CURRENT_BINARY_DIR}/generated/retarget_shaders.hpp)
add_custom_command(
  OUTPUT ${RETARGET_SHADER_HEADER}
  COMMAND ${CMAKE_COMMAND} -DOUTPUT=${RETARGET_SHADER_HEADER} "-DINPUTS=${RETARGET_SHADERS}"
          -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_shaders.cmake
  DEPENDS ${RETARGET_SHADERS} ${CMAKE_CURRENT_SOURCE_DIR}/embed_shaders.cmake
  COMMENT "Embedding shaders/*.glsl"
  VERBATIM)

# --- The editor -----------------------------------------------------------------------------
file(GLOB RETARGET_STUDIO_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/panels/*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/render/*.cpp)
add_executable(retarget-studio ${RETARGET_STUDIO_SOURCES} ${RETARGET_SHADER_HEADER})
target_include_directories(retarget-studio PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/render
                                                   ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(retarget-studio PRIVATE retarget_gui_model retarget_imgui_backends retarget_core
                                              nlohmann_json::nlohmann_json Threads::Threads)
target_compile_options(retarget-studio PRIVATE ${RETARGET_WARNINGS})
if(RETARGET_CUDA_ENABLED)
  target_link_libraries(retarget-studio PRIVATE retarget_cuda)
  target_compile_definitions(retarget-studio PRIVATE RETARGET_HAVE_CUDA=1)
endif()
# For finding the bundled samples when run from the build tree (installed: share/retarget-studio).
target_compile_definitions(retarget-studio PRIVATE RETARGET_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

install(TARGETS retarget-studio RUNTIME DESTINATION bin)
install(FILES ${PROJECT_SOURCE_DIR}/resources/retarget-studio.desktop DESTINATION share/applications)
install(FILES ${PROJECT_SOURCE_DIR}/resources/icon/retarget-studio.svg
        DESTINATION share/icons/hicolor/scalable/apps)
