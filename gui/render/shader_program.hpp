// A linked GLSL program built from the sources embedded at build time (gui/embed_shaders.cmake
// turns shaders/*.glsl into a generated header). GL thread only.
#pragma once

#include <epoxy/gl.h>

#include <initializer_list>
#include <string>

namespace studio {

class ShaderProgram {
 public:
  ShaderProgram() = default;
  ~ShaderProgram();
  ShaderProgram(const ShaderProgram&) = delete;
  ShaderProgram& operator=(const ShaderProgram&) = delete;

  // Compiles each stage from the concatenation of its source pieces (the first one holds the
  // #version line) and links them. Returns an error message (compiler log), empty on success.
  std::string build(std::initializer_list<const char*> vertex, std::initializer_list<const char*> fragment);
  GLuint id() const { return program_; }
  GLint uniform(const char* name) const { return glGetUniformLocation(program_, name); }

 private:
  GLuint program_ = 0;
};

}  // namespace studio
