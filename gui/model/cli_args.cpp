// Hand-written argument parser (see cli_args.hpp): a dozen options do not need a library, and the
// error text can say exactly which value is wrong.
#include "cli_args.hpp"

#include <charconv>
#include <cstdio>

namespace studio {
namespace {

bool parse_int(const std::string& s, int& out) {
  auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), out);
  return ec == std::errc() && p == s.data() + s.size();
}

}  // namespace

std::string cli_usage() {
  return "usage: retarget-studio [PHOTO] [options]\n"
         "  PHOTO                 JPEG, PNG, TIFF or WebP to open (default: the bundled sample)\n"
         "  --session FILE        resume a saved session (photo, strokes, parameters)\n"
         "  --width W, --height H target size in pixels (1200) or percent (80%)\n"
         "  --method M            synthesis (default), multiop, seam, scale or crop\n"
         "  --backend B           auto (default), cpu or cuda\n"
         "  --export FILE         export the result to FILE once it is ready (format by extension)\n"
         "  --quality Q           JPEG/WebP quality for --export, 1..100 (default 95)\n"
         "  --overwrite           let --export replace an existing file\n"
         "  --quit-after-export   exit once --export has written its file\n"
         "  --run                 start the full run at once\n"
         "  --view NAME           original, tmask, saliency, initial, live, result or split\n"
         "  --screenshot FILE     save the window as PNG once the view is ready, then exit\n"
         "  --zoom Z              initial zoom (1 = 100%) instead of fit-to-window\n"
         "  --window WxH          window size (default 1400x900)\n"
         "  --stats               print frame times to stdout\n"
         "  --help, --version\n";
}

CliResult parse_cli(const std::vector<std::string>& argv) {
  CliResult r;
  CliArgs& a = r.args;
  auto fail = [&](std::string msg) {
    r.error = std::move(msg);
    return r;
  };
  for (std::size_t i = 0; i < argv.size(); ++i) {
    const std::string& arg = argv[i];
    auto value = [&](std::string& out) {
      if (i + 1 >= argv.size()) return false;
      out = argv[++i];
      return true;
    };
    std::string v;
    if (arg == "--help" || arg == "-h") {
      a.help = true;
    } else if (arg == "--version") {
      a.version = true;
    } else if (arg == "--run") {
      a.run = true;
    } else if (arg == "--quit-after-export") {
      a.quit_after_export = true;
    } else if (arg == "--overwrite") {
      a.overwrite = true;
    } else if (arg == "--stats") {
      a.stats = true;
    } else if (arg == "--session" || arg == "--export" || arg == "--screenshot" || arg == "--width" ||
               arg == "--height" || arg == "--method" || arg == "--backend" || arg == "--view" ||
               arg == "--window" || arg == "--quality" || arg == "--zoom") {
      if (!value(v)) return fail(arg + " needs a value");
      if (arg == "--session") {
        a.session = v;
      } else if (arg == "--export") {
        a.export_path = v;
      } else if (arg == "--screenshot") {
        a.screenshot = v;
      } else if (arg == "--width" || arg == "--height") {
        const auto spec = parse_size_spec(v);
        if (!spec) return fail(arg + " \"" + v + "\" is not a size in pixels (1200) or percent (80%)");
        (arg == "--width" ? a.width : a.height) = spec;
      } else if (arg == "--method") {
        a.method = v;
      } else if (arg == "--backend") {
        a.backend = v;
      } else if (arg == "--view") {
        a.view = parse_view(v);
        if (!a.view)
          return fail("--view \"" + v +
                      "\" is not one of original, tmask, saliency, initial, live, result, split");
      } else if (arg == "--window") {
        const auto x = v.find('x');
        int w = 0, h = 0;
        if (x == std::string::npos || !parse_int(v.substr(0, x), w) || !parse_int(v.substr(x + 1), h) ||
            w < 320 || h < 240 || w > 16384 || h > 16384)
          return fail("--window \"" + v + "\" is not WIDTHxHEIGHT (320x240 .. 16384x16384)");
        a.window_width = w;
        a.window_height = h;
      } else if (arg == "--quality") {
        if (!parse_int(v, a.jpeg_quality) || a.jpeg_quality < 1 || a.jpeg_quality > 100)
          return fail("--quality \"" + v + "\" is out of range 1..100");
      } else if (arg == "--zoom") {
        auto [p, ec] = std::from_chars(v.data(), v.data() + v.size(), a.zoom);
        if (ec != std::errc() || p != v.data() + v.size() || !(a.zoom > 0 && a.zoom <= 64))
          return fail("--zoom \"" + v + "\" is out of range (0, 64]");
      }
    } else if (!arg.empty() && arg[0] == '-') {
      return fail("unknown option " + arg + " (see --help)");
    } else if (!a.photo) {
      a.photo = arg;
    } else {
      return fail("more than one photo given (\"" + a.photo->string() + "\" and \"" + arg + "\")");
    }
  }
  if (a.quit_after_export && !a.export_path) return fail("--quit-after-export needs --export FILE");
  if (a.export_path) a.run = true;
  return r;
}

}  // namespace studio
