// The one error type of the engine: a kind a program can branch on and a message a person can read.
#pragma once

#include <stdexcept>
#include <string>

namespace retarget {

enum class ErrorKind {
  usage,      // the caller asked for something impossible (size out of range, bad option value)
  bad_input,  // an input file or buffer is missing, unreadable, corrupt, unsupported or too large
  io,         // the output could not be written (permissions, disk full, refused overwrite)
  cancelled,  // the job's stop_token was triggered
  internal,   // a bug or an unexpected library failure
};

// Thrown by every engine entry point. `what()` is one line, without a trailing newline, that names
// the offending value and the accepted range or format, e.g.
// "target width 0 is out of range 1..4000 (4x the source width)".
class Error : public std::runtime_error {
 public:
  Error(ErrorKind kind, const std::string& message) : std::runtime_error(message), kind_(kind) {}
  ErrorKind kind() const noexcept { return kind_; }

 private:
  ErrorKind kind_;
};

}  // namespace retarget
