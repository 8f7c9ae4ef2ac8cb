// ShaderProgram: compile and link with readable errors (see shader_program.hpp).
#include "shader_program.hpp"

#include <vector>

namespace studio {
namespace {

std::string compile(GLenum stage, std::initializer_list<const char*> pieces, GLuint& out) {
  std::vector<const char*> src(pieces);
  out = glCreateShader(stage);
  glShaderSource(out, static_cast<GLsizei>(src.size()), src.data(), nullptr);
  glCompileShader(out);
  GLint ok = 0;
  glGetShaderiv(out, GL_COMPILE_STATUS, &ok);
  if (ok) return {};
  GLint len = 0;
  glGetShaderiv(out, GL_INFO_LOG_LENGTH, &len);
  std::string log(static_cast<std::size_t>(std::max(len, 1)), '\0');
  glGetShaderInfoLog(out, len, nullptr, log.data());
  return std::string(stage == GL_VERTEX_SHADER ? "vertex" : "fragment") + " shader: " + log;
}

}  // namespace

ShaderProgram::~ShaderProgram() {
  if (program_) glDeleteProgram(program_);
}

std::string ShaderProgram::build(std::initializer_list<const char*> vertex,
                                 std::initializer_list<const char*> fragment) {
  GLuint vs = 0, fs = 0;
  std::string err = compile(GL_VERTEX_SHADER, vertex, vs);
  if (err.empty()) err = compile(GL_FRAGMENT_SHADER, fragment, fs);
  if (err.empty()) {
    program_ = glCreateProgram();
    glAttachShader(program_, vs);
    glAttachShader(program_, fs);
    glLinkProgram(program_);
    GLint ok = 0;
    glGetProgramiv(program_, GL_LINK_STATUS, &ok);
    if (!ok) {
      GLint len = 0;
      glGetProgramiv(program_, GL_INFO_LOG_LENGTH, &len);
      std::string log(static_cast<std::size_t>(std::max(len, 1)), '\0');
      glGetProgramInfoLog(program_, len, nullptr, log.data());
      err = "link: " + log;
      glDeleteProgram(program_);
      program_ = 0;
    }
  }
  if (vs) glDeleteShader(vs);
  if (fs) glDeleteShader(fs);
  return err;
}

}  // namespace studio
