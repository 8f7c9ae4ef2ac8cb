// The editor's command line:
//   retarget-studio [PHOTO] [--session FILE] [--export FILE] [--width W] [--height H] ...
// W and H are pixels ("1200") or percent ("80%"). The test hooks (--screenshot, --view,
// --quit-after-export, --stats, --window) let the end-to-end test and the README screenshots drive
// the real program. Parsing is pure and unit-tested; errors are one line for a person.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "editor_state.hpp"
#include "target_size.hpp"

namespace studio {

struct CliArgs {
  std::optional<std::filesystem::path> photo;
  std::optional<std::filesystem::path> session;
  std::optional<std::filesystem::path> export_path;  // export once the result is ready
  std::optional<SizeSpec> width, height;
  std::optional<std::string> method;  // validated by the engine's parse_resize_method
  std::optional<std::string> backend;
  std::optional<View> view;  // the view to start in
  std::optional<std::filesystem::path>
      screenshot;  // save the window as PNG when the view is ready, then exit
  int jpeg_quality = 95;
  bool run = false;  // start the full run at once (implied by --export and result screenshots)
  bool quit_after_export = false;
  bool overwrite = false;  // --export may replace an existing file
  bool stats = false;      // print frame times (stdout)
  int window_width = 1400, window_height = 900;
  float zoom = 0;  // 0 = fit; else the zoom of the first frame (screenshots)
  bool help = false, version = false;
};

struct CliResult {
  CliArgs args;
  std::string error;  // empty when parsing succeeded
};

CliResult parse_cli(const std::vector<std::string>& argv);  // argv without the program name
std::string cli_usage();

}  // namespace studio
