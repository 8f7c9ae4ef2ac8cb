// retarget-studio: the desktop editor of Retarget Studio. Parses the command line, checks the
// engine's parameter names early (a typo fails before a window opens) and runs the App.
#include <cstdio>
#include <string>
#include <vector>

#include "app.hpp"
#include "cli_args.hpp"
#include "resources.hpp"
#include "retarget/pipeline.hpp"

int main(int argc, char** argv) {
  const std::vector<std::string> args(argv + 1, argv + argc);
  studio::CliResult cli = studio::parse_cli(args);
  if (!cli.error.empty()) {
    std::fprintf(stderr, "retarget-studio: %s\n", cli.error.c_str());
    return 2;
  }
  if (cli.args.help) {
    std::fputs(studio::cli_usage().c_str(), stdout);
    return 0;
  }
  if (cli.args.version) {
    std::printf("retarget-studio %s\n", RETARGET_VERSION);
    return 0;
  }
  studio::BackendOffer backends;
  try {
    if (cli.args.method) retarget::parse_resize_method(*cli.args.method);
    const bool wants_cuda =
        cli.args.backend && retarget::parse_backend(*cli.args.backend) == retarget::BackendChoice::cuda;
    backends = studio::installed_backends();
    if (wants_cuda && !backends.cuda_available) throw std::runtime_error(backends.cuda_note);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "retarget-studio: %s\n", e.what());
    return 2;
  }
  studio::App app(std::move(cli.args), studio::executable_path(argv[0]), std::move(backends));
  return app.run();
}
