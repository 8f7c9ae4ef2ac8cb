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
  // Enter answers yes where `enter_is_yes` (only where yes loses nothing).
  void ask(std::string question, Command on_yes, std::string yes_label = "Replace",
           bool enter_is_yes = false);
  bool open() const { return !errors_.empty() || question_.has_value(); }
  void draw(CommandQueue& out);

 private:
  struct Message {
    std::string title, text;
  };
  struct Question {
    std::string text, yes;
    Command on_yes;
    bool enter_is_yes = false;
  };
  std::deque<Message> errors_;
  std::optional<Question> question_;
};

}  // namespace studio
