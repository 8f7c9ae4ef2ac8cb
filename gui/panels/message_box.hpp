// Modal messages: errors to acknowledge ("the session is malformed: ...") and yes/no questions
// ("replace the existing file?") whose "yes" queues a prepared Command. Holds only the texts and
// that Command (UI state); one question at a time, errors queue up.
#pragma once

#include <deque>
#include <optional>
#include <string>

#include "commands.hpp"

namespace studio {

class MessageBox {
 public:
  void error(std::string title, std::string text);
  void ask(std::string question, Command on_yes, std::string yes_label = "Replace");
  bool open() const { return !errors_.empty() || question_.has_value(); }
  void draw(CommandQueue& out);

 private:
  struct Message {
    std::string title, text;
  };
  struct Question {
    std::string text, yes;
    Command on_yes;
  };
  std::deque<Message> errors_;
  std::optional<Question> question_;
};

}  // namespace studio
