// Runs the real `retarget` binary as a child process and captures its exit status and stderr.
#pragma once

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

extern char** environ;

namespace cli_test {

struct RunResult {
  int exit_code = -1;  // -1 when killed by a signal
  int killed_by = 0;   // the signal that killed it, 0 if it exited
  std::string err;     // everything written to stderr
  std::string out;     // everything written to stdout
  double seconds = 0;
};

// What the child gets besides its arguments.
struct RunOptions {
  struct Signal {
    int number = SIGINT;
    int after_ms = 0;  // from the start
  };
  std::vector<Signal> signals;     // sent in order, each at its time
  std::vector<std::string> env;    // NAME=VALUE entries added to the environment
  long long file_size_limit = -1;  // RLIMIT_FSIZE of the child in bytes (a shell's `ulimit -f`), -1: none
};

// Starts the CLI with `args` and waits for it.
inline RunResult run(const std::vector<std::string>& args, const RunOptions& options) {
  const std::filesystem::path err_path =
      std::filesystem::temp_directory_path() / ("retarget_cli_err_" + std::to_string(getpid()) + ".txt");
  std::vector<std::string> full{RETARGET_CLI_PATH};
  full.insert(full.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& a : full) argv.push_back(a.data());
  argv.push_back(nullptr);
  std::vector<std::string> env_strings = options.env;
  std::vector<char*> envp;
  for (auto& e : env_strings) envp.push_back(e.data());
  for (char** e = environ; *e; ++e) envp.push_back(*e);
  envp.push_back(nullptr);

  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDERR_FILENO, err_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC,
                                   0644);
  const std::filesystem::path out_path =
      std::filesystem::temp_directory_path() / ("retarget_cli_out_" + std::to_string(getpid()) + ".txt");
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, out_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC,
                                   0644);
  // The child inherits the limit: lower it around the spawn only (ctest runs each test in its own
  // process, and this one writes nothing meanwhile).
  rlimit saved{};
  getrlimit(RLIMIT_FSIZE, &saved);
  if (options.file_size_limit >= 0) {
    rlimit lowered = saved;
    lowered.rlim_cur = static_cast<rlim_t>(options.file_size_limit);
    setrlimit(RLIMIT_FSIZE, &lowered);
  }
  const auto start = std::chrono::steady_clock::now();
  pid_t pid = 0;
  RunResult result;
  const int spawned = posix_spawn(&pid, argv[0], &actions, nullptr, argv.data(), envp.data());
  if (options.file_size_limit >= 0) setrlimit(RLIMIT_FSIZE, &saved);
  posix_spawn_file_actions_destroy(&actions);
  if (spawned != 0) return result;
  for (const RunOptions::Signal& sig : options.signals) {
    std::this_thread::sleep_until(start + std::chrono::milliseconds(sig.after_ms));
    kill(pid, sig.number);
  }
  int status = 0;
  waitpid(pid, &status, 0);
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (WIFEXITED(status)) result.exit_code = WEXITSTATUS(status);
  if (WIFSIGNALED(status)) result.killed_by = WTERMSIG(status);
  auto slurp = [](const std::filesystem::path& p) {
    std::ifstream in(p);
    std::stringstream ss;
    ss << in.rdbuf();
    std::filesystem::remove(p);
    return ss.str();
  };
  result.err = slurp(err_path);
  result.out = slurp(out_path);
  return result;
}

// Starts the CLI with `args`; if interrupt_after_ms >= 0, sends SIGINT after that many ms.
inline RunResult run(const std::vector<std::string>& args, int interrupt_after_ms = -1) {
  RunOptions options;
  if (interrupt_after_ms >= 0) options.signals.push_back({SIGINT, interrupt_after_ms});
  return run(args, options);
}

// Number of lines in a string (a trailing newline does not start a new line).
inline int line_count(const std::string& s) {
  int n = 0;
  for (std::size_t i = 0; i < s.size(); ++i)
    if (s[i] == '\n' || i + 1 == s.size()) ++n;
  return n;
}

}  // namespace cli_test
