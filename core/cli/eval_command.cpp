// `retarget eval PHOTOS... --out-dir DIR`: runs several methods over photos through the same
// Pipeline as `retarget IN -o OUT --method M`, scores each result by its bidirectional similarity
// to the source, and writes the results, one contact sheet per photo and a table (results.md,
// results.csv) with a per-category summary. Every file is written atomically, and a failed or
// interrupted run removes what it wrote, so it never leaves a half-done evaluation behind.
#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "commands.hpp"
#include "progress_bar.hpp"
#include "retarget/atomic_file.hpp"
#include "retarget/error.hpp"
#include "retarget/io.hpp"
#include "retarget/similarity.hpp"
#include "retarget/visualize.hpp"

namespace retarget::cli {
namespace {

namespace fs = std::filesystem;

struct EvalPhoto {
  fs::path path;
  std::string category;  // from a MANIFEST.tsv, empty when none names it
};

struct Row {
  std::string photo, category;
  ResizeMethod method = ResizeMethod::scale;
  int width = 0, height = 0;
  Similarity score;
  double seconds = 0.0;
};

std::vector<ResizeMethod> parse_methods(const std::string& list) {
  std::vector<ResizeMethod> methods;
  std::stringstream ss(list);
  std::string name;
  while (std::getline(ss, name, ',')) {
    name.erase(0, name.find_first_not_of(' '));
    name.erase(name.find_last_not_of(' ') + 1);
    const ResizeMethod m = parse_resize_method(name);
    if (std::find(methods.begin(), methods.end(), m) != methods.end())
      throw Error(ErrorKind::usage, "method \"" + name + "\" is listed twice in --methods");
    methods.push_back(m);
  }
  if (methods.empty() || list.back() == ',')
    throw Error(ErrorKind::usage, "--methods \"" + list + "\" is not a comma-separated list of methods");
  return methods;
}

bool has_photo_extension(const fs::path& p) {
  std::string ext = p.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  return ext == ".jpg" || ext == ".jpeg" || ext == ".png" || ext == ".tif" || ext == ".tiff" ||
         ext == ".webp";
}

struct Manifest {
  std::map<std::string, std::string> category;  // per file name
  std::vector<std::string> order;               // categories in the order the manifest lists them
};

// Category per file name from a MANIFEST.tsv with `file` (or first) and `category` columns, in the
// photos' folder or the one above it (the shared data keeps one manifest for small/ and full/).
Manifest read_manifest(const fs::path& dir) {
  Manifest manifest;
  for (const fs::path& candidate : {dir / "MANIFEST.tsv", dir.parent_path() / "MANIFEST.tsv"}) {
    std::ifstream in(candidate);
    if (!in) continue;
    auto split = [](const std::string& line) {
      std::vector<std::string> cells;
      std::stringstream ss(line);
      std::string cell;
      while (std::getline(ss, cell, '\t')) cells.push_back(cell);
      return cells;
    };
    std::string line;
    if (!std::getline(in, line)) continue;
    const std::vector<std::string> header = split(line);
    const auto cat = std::find(header.begin(), header.end(), "category");
    if (cat == header.end()) continue;
    const auto file = std::find(header.begin(), header.end(), "file");
    const std::size_t ci = cat - header.begin(), fi = file == header.end() ? 0 : file - header.begin();
    while (std::getline(in, line)) {
      const std::vector<std::string> cells = split(line);
      if (cells.size() <= std::max(ci, fi)) continue;
      manifest.category[cells[fi]] = cells[ci];
      if (std::find(manifest.order.begin(), manifest.order.end(), cells[ci]) == manifest.order.end())
        manifest.order.push_back(cells[ci]);
    }
    return manifest;
  }
  return manifest;
}

// Files are taken as given (the loader sniffs their format); a directory contributes its photos by
// extension, sorted by name, not recursively. Anything else fails before any work is done.
// `categories` receives the photos' categories in their manifests' order.
std::vector<EvalPhoto> collect_photos(const std::vector<fs::path>& args,
                                      std::vector<std::string>& categories) {
  std::vector<EvalPhoto> photos;
  std::map<fs::path, Manifest> manifests;
  auto add = [&](const fs::path& p) {
    const fs::path dir = p.parent_path().empty() ? fs::path(".") : p.parent_path();
    if (!manifests.count(dir)) {
      manifests[dir] = read_manifest(dir);
      for (const std::string& c : manifests[dir].order)
        if (std::find(categories.begin(), categories.end(), c) == categories.end()) categories.push_back(c);
    }
    const auto& m = manifests[dir].category;
    const auto it = m.find(p.filename().string());
    photos.push_back({p, it == m.end() ? std::string() : it->second});
  };
  for (const fs::path& arg : args) {
    std::error_code ec;
    if (fs::is_directory(arg, ec)) {
      std::vector<fs::path> found;
      for (const auto& e : fs::directory_iterator(arg, ec))
        if (e.is_regular_file(ec) && has_photo_extension(e.path())) found.push_back(e.path());
      if (ec)
        throw Error(ErrorKind::bad_input,
                    arg.string() + ": cannot list the directory (" + ec.message() + ")");
      if (found.empty()) throw Error(ErrorKind::bad_input, arg.string() + ": no photos in this directory");
      std::sort(found.begin(), found.end());
      for (const fs::path& p : found) add(p);
    } else if (fs::exists(arg, ec)) {
      add(arg);
    } else {
      throw Error(ErrorKind::bad_input, arg.string() + ": no such file or directory");
    }
  }
  // Outputs are named after the photo, so two photos with one name would overwrite each other.
  std::set<std::string> stems;
  for (const EvalPhoto& p : photos)
    if (!stems.insert(p.path.stem().string()).second)
      throw Error(ErrorKind::usage, "two photos are named \"" + p.path.stem().string() +
                                        "\" (the outputs are named after the photo): evaluate them apart");
  return photos;
}

fs::path result_path(const fs::path& dir, const EvalPhoto& p, ResizeMethod m) {
  return dir / (p.path.stem().string() + "_" + to_string(m) + ".png");
}
fs::path sheet_path(const fs::path& dir, const EvalPhoto& p) {
  return dir / (p.path.stem().string() + "_sheet.png");
}

std::string fmt(const char* format, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, format, v);
  return buf;
}

std::string md_cell(const std::string& s) {
  if (s.empty()) return "-";
  std::string out;
  for (char c : s) out += c == '|' ? std::string("\\|") : std::string(1, c);
  return out;
}

std::string csv_cell(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

std::string cpu_model() {
  std::ifstream in("/proc/cpuinfo");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("model name", 0) == 0) {
      const auto colon = line.find(':');
      if (colon != std::string::npos) return line.substr(line.find_first_not_of(" \t", colon + 1));
    }
  return "unknown CPU";
}

std::string size_text(const std::optional<SizeArg>& a) {
  if (!a) return "unchanged";
  return a->percent ? fmt("%g%%", a->value) : fmt("%g px", a->value);
}

std::string results_csv(const std::vector<Row>& rows) {
  std::string out = "photo,category,method,width,height,coherence,completeness,bds,seconds\n";
  for (const Row& r : rows)
    out += csv_cell(r.photo) + "," + csv_cell(r.category) + "," + to_string(r.method) + "," +
           std::to_string(r.width) + "," + std::to_string(r.height) + "," + fmt("%.8g", r.score.coherence) +
           "," + fmt("%.8g", r.score.completeness) + "," + fmt("%.8g", r.score.bds()) + "," +
           fmt("%.3f", r.seconds) + "\n";
  return out;
}

std::string results_md(const std::vector<Row>& rows, const std::vector<ResizeMethod>& methods,
                       const std::vector<std::string>& manifest_order, int photos, const std::string& setup) {
  const SimilarityOptions so;
  std::string out = "# Retargeting evaluation\n\n";
  out += "`retarget eval` " RETARGET_VERSION ": " + std::to_string(photos) +
         (photos == 1 ? " photo, " : " photos, ") + setup + ".\n";
  out += "Machine: " + std::to_string(std::max(1u, std::thread::hardware_concurrency())) + " cores, " +
         cpu_model() + ".\n\n";
  out +=
      "Scores are the bidirectional similarity of each result against its source (Simakov et al. 2008, "
      "`core/include/retarget/similarity.hpp`): the mean over patches of the mean squared difference per "
      "sample between a " +
      std::to_string(so.patch_size) + "x" + std::to_string(so.patch_size) +
      " RGB patch (values in [0,1]) and its nearest patch in the other image (PatchMatch), both images "
      "scaled so that the source's long side is " +
      std::to_string(so.max_side) +
      " px. **coherence** (output to source: no new artefacts) and **completeness** (source to output: "
      "nothing lost) are distances, so **lower is better** (0 = perfect); BDS = coherence + completeness, "
      "lower is better. time s = wall time of the method's pipeline alone (analysis included; loading, "
      "saving and scoring excluded).\n\n";
  out +=
      "| photo | category | method | size | coherence (lower is better) | completeness (lower is better) "
      "| BDS (lower is better) | time s |\n|---|---|---|---|---:|---:|---:|---:|\n";
  for (const Row& r : rows)
    out += "| " + md_cell(r.photo) + " | " + md_cell(r.category) + " | " + to_string(r.method) + " | " +
           std::to_string(r.width) + "x" + std::to_string(r.height) + " | " + fmt("%.5f", r.score.coherence) +
           " | " + fmt("%.5f", r.score.completeness) + " | " + fmt("%.5f", r.score.bds()) + " | " +
           fmt("%.2f", r.seconds) + " |\n";

  // Categories in the manifests' order, then any others as they come, then every photo together.
  std::vector<std::string> categories;
  for (const std::string& c : manifest_order)
    if (std::any_of(rows.begin(), rows.end(), [&](const Row& r) { return r.category == c; }))
      categories.push_back(c);
  for (const Row& r : rows)
    if (std::find(categories.begin(), categories.end(), r.category) == categories.end())
      categories.push_back(r.category);
  if (categories.size() > 1 || !categories.front().empty()) categories.push_back("\x01all");
  out +=
      "\n## Mean per category\n\nMeans over the photos of each category (all distances: lower is better).\n\n"
      "| category | photos | method | coherence (lower is better) | completeness (lower is better) | "
      "BDS (lower is better) | time s |\n|---|---:|---|---:|---:|---:|---:|\n";
  for (const std::string& c : categories) {
    for (ResizeMethod m : methods) {
      double coh = 0, com = 0, sec = 0;
      int n = 0;
      for (const Row& r : rows)
        if (r.method == m && (c == "\x01all" || r.category == c)) {
          coh += r.score.coherence;
          com += r.score.completeness;
          sec += r.seconds;
          ++n;
        }
      if (n == 0) continue;
      const std::string name = c == "\x01all" ? "**all**" : c.empty() ? "(none)" : md_cell(c);
      out += "| " + name + " | " + std::to_string(n) + " | " + to_string(m) + " | " + fmt("%.5f", coh / n) +
             " | " + fmt("%.5f", com / n) + " | " + fmt("%.5f", (coh + com) / n) + " | " +
             fmt("%.2f", sec / n) + " |\n";
    }
  }
  return out;
}

}  // namespace

int run_eval(const EvalOptions& opt, const BackendFactory& backends, const JobControl& outer) {
  ProgressBar bar(opt.quiet);
  JobControl job = outer;
  job.on_progress = [&bar](const Progress& p) { bar.update(p); };

  // Everything that can be wrong with the request fails here, before any work.
  const std::vector<ResizeMethod> methods = parse_methods(opt.methods);
  std::optional<SizeArg> width, height;
  if (!opt.width.empty()) width = parse_size(opt.width, "width");
  if (!opt.height.empty()) height = parse_size(opt.height, "height");
  if (!width && !height) throw Error(ErrorKind::usage, "eval needs --width or --height");
  if (opt.max_side < 0)
    throw Error(ErrorKind::usage,
                "--max-side " + std::to_string(opt.max_side) + " must be 0 (off) or positive");
  if (!(opt.max_megapixels > 0)) throw Error(ErrorKind::usage, "--max-megapixels must be positive");
  if (opt.out_dir.empty()) throw Error(ErrorKind::usage, "eval needs --out-dir");
  std::vector<std::string> category_order;
  const std::vector<EvalPhoto> photos = collect_photos(opt.photos, category_order);
  const fs::path& dir = opt.out_dir;
  std::vector<fs::path> outputs = {dir / "results.md", dir / "results.csv"};
  for (const EvalPhoto& p : photos) {
    for (ResizeMethod m : methods) outputs.push_back(result_path(dir, p, m));
    outputs.push_back(sheet_path(dir, p));
  }
  std::error_code ec;
  if (!opt.overwrite)
    for (const fs::path& p : outputs)
      if (fs::exists(p, ec))
        throw Error(ErrorKind::usage, p.string() + " exists (use --overwrite to replace it)");
  LoadOptions lo;
  lo.max_pixels = static_cast<std::uint64_t>(opt.max_megapixels * 1e6);

  // From here on, whatever this run creates is removed again if it fails or is interrupted.
  std::vector<fs::path> created;
  fs::path made_dir;
  auto track = [&](const fs::path& p) {
    if (!fs::exists(p, ec)) created.push_back(p);
  };
  std::vector<Row> rows;
  int skipped = 0, index = 0;
  try {
    if (!fs::exists(dir, ec)) {
      fs::create_directories(dir, ec);
      if (ec) throw Error(ErrorKind::io, dir.string() + ": cannot create directory (" + ec.message() + ")");
      made_dir = dir;
    }
    for (const EvalPhoto& ep : photos) {
      ++index;
      const std::string name = ep.path.filename().string();
      Photo photo;
      try {
        job.report({"load", 0, 0, 0.0, 0.0});
        photo = load_photo(ep.path, lo);
      } catch (const Error& e) {
        // A single photo has nothing to skip to: its error is the run's one line.
        if (e.kind() != ErrorKind::bad_input || photos.size() == 1) throw;
        bar.finish();
        std::fprintf(stderr, "retarget: skipping %s\n", e.what());
        ++skipped;
        continue;
      }
      const int long_side = std::max(photo.pixels.width(), photo.pixels.height());
      if (opt.max_side > 0 && long_side > opt.max_side) {
        const double f = static_cast<double>(opt.max_side) / long_side;
        photo.pixels = resize_image(
            photo.pixels, std::max(1, static_cast<int>(std::lround(photo.pixels.width() * f))),
            std::max(1, static_cast<int>(std::lround(photo.pixels.height() * f))), Resample::linear);
      }
      const int src_w = photo.pixels.width(), src_h = photo.pixels.height();
      const int dst_w = resolve_size(width, src_w), dst_h = resolve_size(height, src_h);

      std::vector<SheetTile> tiles;
      tiles.push_back({photo.pixels, {"source", std::to_string(src_w) + "x" + std::to_string(src_h)}});
      for (ResizeMethod m : methods) {
        try {
          check_target_size(m, src_w, src_h, dst_w, dst_h);
        } catch (const Error& e) {
          throw Error(e.kind(), name + ": " + e.what());
        }
        // A fresh pipeline per method, so each time covers the whole command's work.
        const auto t0 = std::chrono::steady_clock::now();
        Pipeline pipeline(photo, backends);
        pipeline.set_method(m);
        pipeline.set_target(dst_w, dst_h);
        pipeline.run(job, {});
        const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        const Image& result = *pipeline.results().result;
        Row row{name, ep.category, m, result.width(), result.height(), {}, seconds};
        job.report({"score", 0, 0, 0.0, 0.0});
        row.score = bidirectional_similarity(photo.pixels, result);
        job.check_cancel();
        const fs::path out = result_path(dir, ep, m);
        track(out);
        save_png(out, result);
        tiles.push_back({result,
                         {to_string(m), fmt("coherence %.4f", row.score.coherence),
                          fmt("completeness %.4f", row.score.completeness)}});
        if (!opt.quiet) {
          bar.finish();
          std::fprintf(stderr, "retarget: [%d/%zu] %s %s %dx%d: coherence %.5f, completeness %.5f (%.2f s)\n",
                       index, photos.size(), name.c_str(), to_string(m), row.width, row.height,
                       row.score.coherence, row.score.completeness, seconds);
        }
        rows.push_back(std::move(row));
      }
      const fs::path sheet = sheet_path(dir, ep);
      track(sheet);
      save_png(sheet, draw_contact_sheet(tiles, src_h));
    }
    if (rows.empty()) throw Error(ErrorKind::bad_input, "none of the photos could be read");

    std::string setup = "width " + size_text(width) + ", height " + size_text(height);
    if (opt.max_side > 0)
      setup += ", photos first downscaled to a long side of at most " + std::to_string(opt.max_side) + " px";
    for (const auto& [file, text] :
         {std::pair{dir / "results.csv", results_csv(rows)},
          std::pair{dir / "results.md", results_md(rows, methods, category_order, index - skipped, setup)}}) {
      track(file);
      write_file_atomically(file, text, true);
    }
  } catch (...) {
    for (const fs::path& p : created) fs::remove(p, ec);
    if (!made_dir.empty()) fs::remove(made_dir, ec);  // only removes it when it is empty
    throw;
  }
  bar.finish();
  if (!opt.quiet)
    std::fprintf(stderr, "retarget: %d photo(s) x %zu method(s) evaluated, table in %s\n", index - skipped,
                 methods.size(), (dir / "results.md").string().c_str());
  if (skipped > 0)
    std::fprintf(stderr, "retarget: %d of %zu photos could not be read and were skipped\n", skipped,
                 photos.size());
  return skipped > 0 ? 3 : 0;
}

}  // namespace retarget::cli
