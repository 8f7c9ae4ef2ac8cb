// End-to-end tests of the `retarget` command on the bundled samples: sizes, methods, outputs,
// metadata, every exit status, and interruption.
#include <gtest/gtest.h>
#include <libexif/exif-data.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "cli_runner.hpp"
#include "retarget/exif.hpp"
#include "retarget/io.hpp"
#include "retarget/session.hpp"
#include "support/samples.hpp"
#include "support/temp_dir.hpp"

namespace fs = std::filesystem;
using cli_test::run;

namespace {

const fs::path kSamples = retarget::test::sample_path("");

class CliTest : public ::testing::Test {
 protected:
  fs::path path(const std::string& name) const { return dir_ / name; }
  // Files in the temporary directory (to check that failures leave nothing behind).
  std::vector<std::string> files() const { return dir_.listing(); }
  retarget::test::TempDir dir_{"retarget-cli"};
};

std::string read_file(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

// The sRGB profile embedded in the chelsea_cat.png sample: a real ICC profile that every codec
// (libpng validates iCCP chunks) accepts.
std::vector<std::uint8_t> real_icc() {
  return retarget::load_photo(kSamples / "chelsea_cat.png").icc;
}

// An EXIF block with Make, Model and the given orientation, made with libexif.
std::vector<std::uint8_t> exif_block(const char* make, const char* model) {
  ExifData* ed = exif_data_new();
  exif_data_set_option(ed, EXIF_DATA_OPTION_FOLLOW_SPECIFICATION);
  exif_data_set_data_type(ed, EXIF_DATA_TYPE_COMPRESSED);
  exif_data_set_byte_order(ed, EXIF_BYTE_ORDER_INTEL);
  exif_data_fix(ed);
  auto set_ascii = [&](ExifTag tag, const char* text) {
    ExifEntry* e = exif_entry_new();
    exif_content_add_entry(ed->ifd[EXIF_IFD_0], e);
    exif_entry_initialize(e, tag);
    free(e->data);
    e->components = std::strlen(text) + 1;
    e->size = static_cast<unsigned>(e->components);
    e->data = static_cast<unsigned char*>(malloc(e->size));
    std::memcpy(e->data, text, e->size);
    e->format = EXIF_FORMAT_ASCII;
    exif_entry_unref(e);
  };
  set_ascii(EXIF_TAG_MAKE, make);
  set_ascii(EXIF_TAG_MODEL, model);
  unsigned char* buf = nullptr;
  unsigned int size = 0;
  exif_data_save_data(ed, &buf, &size);
  std::vector<std::uint8_t> out(buf, buf + size);
  free(buf);
  exif_data_unref(ed);
  return out;
}

std::string exif_ascii(const std::vector<std::uint8_t>& exif, ExifTag tag) {
  ExifData* ed = exif_data_new_from_data(exif.data(), static_cast<unsigned>(exif.size()));
  if (!ed) return {};
  std::string value;
  if (ExifEntry* e = exif_content_get_entry(ed->ifd[EXIF_IFD_0], tag)) {
    char buf[256];
    value = exif_entry_get_value(e, buf, sizeof buf);
  }
  exif_data_unref(ed);
  return value;
}

}  // namespace

TEST_F(CliTest, HalvesTheWidthOfTheJpegSample) {
  const auto r = run({(kSamples / "coffee.jpg").string(), "-o", path("out.jpg").string(), "--width", "50%",
                      "--method", "multiop", "-q"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(r.err.empty()) << "--quiet printed: " << r.err;
  const retarget::Photo out = retarget::load_photo(path("out.jpg"));
  EXPECT_EQ(out.pixels.width(), 250);
  EXPECT_EQ(out.pixels.height(), 333);
}

TEST_F(CliTest, EveryMethodHitsTheExactSizeOnBothAxes) {
  for (const char* method : {"scale", "crop", "seam", "multiop"}) {
    const auto out = path(std::string(method) + ".png");
    const auto r = run({(kSamples / "chelsea_cat.png").string(), "-o", out.string(), "--width", "70%",
                        "--height", "180", "--method", method, "-q"});
    ASSERT_EQ(r.exit_code, 0) << method << ": " << r.err;
    const retarget::Photo p = retarget::load_photo(out);
    EXPECT_EQ(p.pixels.width(), 350) << method;
    EXPECT_EQ(p.pixels.height(), 180) << method;
  }
}

TEST_F(CliTest, EnlargesBeyondTwiceInSteps) {
  const auto r = run({(kSamples / "dandelions.jpg").string(), "-o", path("wide.png").string(), "--width",
                      "250%", "--method", "seam", "-q"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const retarget::Photo p = retarget::load_photo(path("wide.png"));
  EXPECT_EQ(p.pixels.width(), 1250);
  EXPECT_EQ(p.pixels.height(), 281);
}

TEST_F(CliTest, WritesPlanReportAndDumps) {
  const auto r = run({(kSamples / "coffee.jpg").string(), "-o", path("out.jpg").string(), "--width", "300",
                      "--plan-out", path("plan.json").string(), "--report", path("report.json").string(),
                      "--dump-dir", path("dump").string(), "-q"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto plan = nlohmann::json::parse(read_file(path("plan.json")));
  EXPECT_EQ(plan["source"]["width"], 500);
  EXPECT_EQ(plan["target"]["width"], 300);
  EXPECT_FALSE(plan["ops"].empty());
  const auto report = nlohmann::json::parse(read_file(path("report.json")));
  EXPECT_EQ(report["output"]["width"], 300);
  EXPECT_EQ(report["method"], "synthesis");  // the default
  EXPECT_EQ(report["synthesis_levels"].size(), 3u);
  ASSERT_TRUE(report["merge_levels"].is_array());  // empty where the whole image was synthesized
  for (const auto& l : report["merge_levels"]) EXPECT_GT(l["sites"].get<int>(), 0);
  EXPECT_GT(report["peak_rss_mib"].get<double>(), 1.0);  // getrusage's peak, in MiB
  std::vector<std::string> stages;
  for (const auto& s : report["stages"]) {
    stages.push_back(s["stage"]);
    EXPECT_GE(s["ms"].get<double>(), 0.0);
  }
  for (const char* s : {"load", "significance", "plan", "replay", "save"})
    EXPECT_NE(std::find(stages.begin(), stages.end(), s), stages.end()) << s;
  // Analysis maps at the photo's size, retargeting maps at the target's.
  for (const char* f :
       {"reliability.png", "tmask_raw.png", "superpixels.png", "tmask.png", "texture_saliency.png",
        "saliency.png", "significance.png", "seams.png", "smoothed.png"})
    EXPECT_EQ(retarget::load_photo(path("dump") / f).pixels.width(), 500) << f;
  for (const char* f : {"multiop.png", "tmask_out.png", "level3.png", "before_merge.png", "result.png"})
    EXPECT_EQ(retarget::load_photo(path("dump") / f).pixels.width(), 300) << f;
  EXPECT_LT(retarget::load_photo(path("dump") / "level1.png").pixels.width(), 300);
}

TEST_F(CliTest, BackendChoiceAndSeed) {
  // A small photo keeps the three syntheses short.
  const std::string small = path("small.png").string();
  ASSERT_EQ(run({(kSamples / "coffee.jpg").string(), "-o", small, "--width", "160", "--height", "107",
                 "--method", "scale", "-q"})
                .exit_code,
            0);
  const bool gpu = run({"--version"}).out.find("CUDA device:") != std::string::npos;
  auto report_of = [&](const std::string& name) { return nlohmann::json::parse(read_file(path(name))); };

  // cpu: the CPU backend, no notice.
  auto r = run({small, "-o", path("cpu.png").string(), "--width", "50%", "--backend", "cpu", "--report",
                path("cpu.json").string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(report_of("cpu.json")["backend"], "cpu");
  EXPECT_EQ(report_of("cpu.json")["seed"], 1);
  EXPECT_EQ(r.err.find("using the CPU"), std::string::npos) << r.err;

  // auto: CUDA where a device is usable, else the CPU with one line that says why.
  r = run({small, "-o", path("auto.png").string(), "--width", "50%", "--backend", "auto", "--report",
           path("auto.json").string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto automatic = report_of("auto.json");
  if (gpu) {
    EXPECT_EQ(automatic["backend"], "cuda");
    EXPECT_FALSE(automatic["backend_device"].get<std::string>().empty());
    EXPECT_EQ(automatic["backend_levels"].size(), automatic["synthesis_levels"].size());
  } else {
    EXPECT_EQ(automatic["backend"], "cpu");
#ifdef RETARGET_HAVE_CUDA
    const auto first = r.err.find("using the CPU");
    EXPECT_NE(first, std::string::npos) << r.err;
    EXPECT_EQ(r.err.find("using the CPU", first + 1), std::string::npos) << "said more than once: " << r.err;
#endif
  }

  // cuda: runs on a GPU; without one a usage error that says why, and no file.
  r = run({small, "-o", path("cuda.png").string(), "--width", "50%", "--backend", "cuda", "-q"});
  if (gpu) {
    EXPECT_EQ(r.exit_code, 0) << r.err;
  } else {
    EXPECT_EQ(r.exit_code, 2) << r.err;
    EXPECT_EQ(cli_test::line_count(r.err), 1) << r.err;
    EXPECT_NE(r.err.find("CUDA"), std::string::npos) << r.err;
    EXPECT_FALSE(std::filesystem::exists(path("cuda.png")));
  }

  // The same seed gives the same bytes; the report records it.
  r = run({small, "-o", path("seed7a.png").string(), "--width", "50%", "--backend", "cpu", "--seed", "7",
           "--report", path("seed7.json").string(), "-q"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = run(
      {small, "-o", path("seed7b.png").string(), "--width", "50%", "--backend", "cpu", "--seed", "7", "-q"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(read_file(path("seed7a.png")), read_file(path("seed7b.png")));
  EXPECT_EQ(report_of("seed7.json")["seed"], 7);
  EXPECT_EQ(run({small, "-o", path("bad.png").string(), "--seed", "0", "-q"}).exit_code, 2);
}

TEST_F(CliTest, IccAndExifSurviveARetarget) {
  retarget::Photo in = retarget::load_photo(kSamples / "coffee.jpg");
  in.icc = real_icc();
  ASSERT_FALSE(in.icc.empty());
  in.exif = exif_block("RetargetTestCam", "Model 7");
  retarget::save_photo(path("tagged.jpg"), in);
  for (const char* ext : {".jpg", ".png", ".tif", ".webp"}) {
    const auto out = path(std::string("out") + ext);
    const auto r =
        run({path("tagged.jpg").string(), "-o", out.string(), "--width", "320", "--method", "multiop", "-q"});
    ASSERT_EQ(r.exit_code, 0) << ext << ": " << r.err;
    const retarget::Photo p = retarget::load_photo(out);
    EXPECT_EQ(p.pixels.width(), 320) << ext;
    EXPECT_EQ(p.icc, in.icc) << ext;
    EXPECT_EQ(exif_ascii(p.exif, EXIF_TAG_MAKE), "RetargetTestCam") << ext;
    EXPECT_EQ(exif_ascii(p.exif, EXIF_TAG_MODEL), "Model 7") << ext;
    EXPECT_EQ(retarget::exif_orientation(p.exif), 1) << ext;
  }
}

TEST_F(CliTest, UsageErrorsExitWith2AndOneLine) {
  const std::string in = (kSamples / "coffee.jpg").string();
  const std::vector<std::vector<std::string>> cases = {
      {in},                                                     // no -o
      {in, "-o", path("a.jpg").string(), "--frobnicate"},       // unknown option
      {in, "-o", path("a.jpg").string(), "--width", "abc"},     // not a size
      {in, "-o", path("a.jpg").string(), "--width", "12.5"},    // fractional pixels
      {in, "-o", path("a.jpg").string(), "--method", "magic"},  // unknown method
      {in, "-o", path("a.bmp").string(), "--width", "50%"},     // unknown output format
      {in, "-o", path("a.jpg").string(), "--jpeg-quality", "0"},
  };
  for (const auto& args : cases) {
    const auto r = run(args);
    EXPECT_EQ(r.exit_code, 2) << args.back() << ": " << r.err;
    EXPECT_EQ(cli_test::line_count(r.err), 1) << r.err;
  }
  EXPECT_TRUE(files().empty());
}

TEST_F(CliTest, RefusesToOverwriteWithoutPermission) {
  const auto out = path("exists.jpg");
  std::ofstream(out) << "keep me";
  auto r = run({(kSamples / "coffee.jpg").string(), "-o", out.string(), "--width", "50%"});
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("--overwrite"), std::string::npos) << r.err;
  EXPECT_EQ(read_file(out), "keep me");
  r = run({(kSamples / "coffee.jpg").string(), "-o", out.string(), "--width", "50%", "--method", "seam",
           "--overwrite", "-q"});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(retarget::load_photo(out).pixels.width(), 250);
}

TEST_F(CliTest, NeverReplacesTheInputUnlessAsked) {
  fs::copy_file(kSamples / "coffee.jpg", path("in.jpg"));
  const std::string before = read_file(path("in.jpg"));
  const auto r = run({path("in.jpg").string(), "-o", path("in.jpg").string(), "--width", "50%"});
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_EQ(read_file(path("in.jpg")), before);
}

TEST_F(CliTest, BadInputExitsWith3AndLeavesNoFile) {
  std::ofstream(path("text.jpg")) << "this is not a photo";
  std::ofstream(path("empty.png"));
  const std::string truncated = read_file(kSamples / "coffee.jpg").substr(0, 5000);
  std::ofstream(path("cut.jpg"), std::ios::binary) << truncated;
  const std::string in = (kSamples / "coffee.jpg").string();
  const std::string out = path("out.jpg").string();
  const std::vector<std::vector<std::string>> cases = {
      {path("missing.jpg").string(), "-o", out, "--width", "50%"},
      {path("text.jpg").string(), "-o", out, "--width", "50%"},
      {path("empty.png").string(), "-o", out, "--width", "50%"},
      {path("cut.jpg").string(), "-o", out, "--width", "50%"},
      {in, "-o", out, "--width", "0"},      // impossible size
      {in, "-o", out, "--width", "5000%"},  // beyond 4x
      {in, "-o", out, "--height", "0%"},
      {in, "-o", out, "--width", "120%", "--method", "crop"},  // crop cannot enlarge
      {in, "-o", out, "--max-megapixels", "0.1"},              // too large for the limit
      {in, "-o", out, "--significance", path("text.jpg").string()},
  };
  for (const auto& args : cases) {
    const auto r = run(args);
    EXPECT_EQ(r.exit_code, 3) << args[0] << " " << args.back() << ": " << r.err;
    EXPECT_EQ(cli_test::line_count(r.err), 1) << r.err;
    EXPECT_FALSE(fs::exists(out)) << args.back();
  }
}

TEST_F(CliTest, UnwritableOutputExitsWith4AndLeavesNothing) {
  const auto r = run({(kSamples / "coffee.jpg").string(), "-o", path("no/such/dir/out.jpg").string(),
                      "--width", "50%", "--method", "seam", "-q"});
  EXPECT_EQ(r.exit_code, 4) << r.err;
  EXPECT_EQ(cli_test::line_count(r.err), 1) << r.err;
  EXPECT_FALSE(fs::exists(path("no")));
}

TEST_F(CliTest, HelpAndVersion) {
  auto r = run({"--version"});
  EXPECT_EQ(r.exit_code, 0);
  r = run({"--help"});
  EXPECT_EQ(r.exit_code, 0);
}

// SIGINT and SIGTERM stop a long job with 130 and 143, writing nothing, also when a library has
// started a thread before main() that leaves the signals unblocked (the preloaded library, as
// OpenBLAS's pthread build does) and when a second signal arrives during the cleanup. Prompt means
// long before the job would have ended: the uninterrupted run is measured first, so a loaded
// machine slows both alike.
TEST_F(CliTest, SignalsStopPromptlyAndWriteNothing) {
  const auto big = path("big.png");
  auto r = run({(kSamples / "dandelions.jpg").string(), "-o", big.string(), "--width", "400%", "--height",
                "400%", "--method", "scale", "-q"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto out = path("out.jpg");
  // A given significance map skips the analysis, so the signal lands in the seam search.
  const retarget::Photo bigp = retarget::load_photo(big);
  retarget::Image flat(bigp.pixels.width(), bigp.pixels.height(), 1, retarget::SampleType::u8);
  std::fill_n(reinterpret_cast<unsigned char*>(flat.data()), flat.size_bytes(), 128);
  retarget::save_png(path("sig.png"), flat);
  const std::vector<std::string> args{big.string(),
                                      "-o",
                                      out.string(),
                                      "--width",
                                      "40%",
                                      "--method",
                                      "seam",
                                      "--significance",
                                      path("sig.png").string(),
                                      "-q"};
  const auto whole = run(args);
  ASSERT_EQ(whole.exit_code, 0) << whole.err;
  fs::remove(out);
  const int at_ms = static_cast<int>(whole.seconds * 1000 / 5);
  const std::string early = std::string("LD_PRELOAD=") + RETARGET_EARLY_THREAD_PRELOAD;
  struct Case {
    const char* name;
    cli_test::RunOptions options;
    int exit_code;
  };
  const std::vector<Case> cases{
      {"SIGINT", {{{SIGINT, at_ms}}, {}}, 130},
      {"SIGTERM", {{{SIGTERM, at_ms}}, {}}, 143},
      {"SIGINT beside an early thread", {{{SIGINT, at_ms}}, {early}}, 130},
      {"SIGTERM beside an early thread", {{{SIGTERM, at_ms}}, {early}}, 143},
      {"two SIGINTs", {{{SIGINT, at_ms}, {SIGINT, at_ms + 20}}, {early}}, 130},
  };
  for (const Case& c : cases) {
    r = run(args, c.options);
    EXPECT_EQ(r.killed_by, 0) << c.name;
    EXPECT_EQ(r.exit_code, c.exit_code) << c.name << ": " << r.err;
    EXPECT_NE(r.err.find("interrupted, nothing written"), std::string::npos) << c.name << ": " << r.err;
    const double remaining = whole.seconds - at_ms / 1000.0;
    EXPECT_LT(r.seconds - at_ms / 1000.0, 0.5 * remaining) << c.name << " did not stop promptly";
    EXPECT_FALSE(fs::exists(out)) << c.name;
    for (const auto& f : files()) EXPECT_TRUE(f == "big.png" || f == "sig.png") << c.name << " left " << f;
  }
}

// Writing past the file-size limit (a shell's `ulimit -f`) is a write failure like a full disk:
// one line, exit 4, no partial or temporary file, and an existing output is left as it was.
TEST_F(CliTest, AFileSizeLimitIsAWriteErrorAndLeavesNothing) {
  const auto out = path("out.png");
  cli_test::RunOptions limited;
  limited.file_size_limit = 64 * 1024;
  const std::vector<std::string> args{(kSamples / "dandelions.jpg").string(),
                                      "-o",
                                      out.string(),
                                      "--width",
                                      "400%",
                                      "--method",
                                      "scale",
                                      "-q"};
  auto r = run(args, limited);
  EXPECT_EQ(r.killed_by, 0) << "killed by signal " << r.killed_by;
  EXPECT_EQ(r.exit_code, 4) << r.err;
  EXPECT_EQ(cli_test::line_count(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("File too large"), std::string::npos) << r.err;
  EXPECT_TRUE(files().empty()) << "left " << files().front();
  // An earlier result survives a failed overwrite.
  { std::ofstream(out) << "earlier"; }
  std::vector<std::string> again = args;
  again.push_back("--overwrite");
  r = run(again, limited);
  EXPECT_EQ(r.exit_code, 4) << r.err;
  EXPECT_EQ(read_file(out), "earlier");
  EXPECT_EQ(files().size(), 1u);
  // The report and the plan are written the same way.
  r = run({(kSamples / "coffee.jpg").string(), "-o", path("small.jpg").string(), "--width", "50%", "--method",
           "seam", "--report", path("report.json").string(), "-q"},
          cli_test::RunOptions{{}, {}, 0});
  EXPECT_EQ(r.exit_code, 4) << r.err;
  EXPECT_EQ(files().size(), 1u) << "left " << files().back();
}

// ---- retarget eval ----------------------------------------------------------------------------

namespace {

// The rows of a CSV file with a header line, as maps from column name to cell (no quoted cells).
std::vector<std::map<std::string, std::string>> read_csv(const fs::path& p) {
  std::ifstream in(p);
  std::string line;
  auto split = [](const std::string& s) {
    std::vector<std::string> cells;
    std::stringstream ss(s);
    std::string cell;
    while (std::getline(ss, cell, ',')) cells.push_back(cell);
    if (!s.empty() && s.back() == ',') cells.emplace_back();
    return cells;
  };
  std::getline(in, line);
  const auto header = split(line);
  std::vector<std::map<std::string, std::string>> rows;
  while (std::getline(in, line)) {
    const auto cells = split(line);
    std::map<std::string, std::string> row;
    for (std::size_t i = 0; i < header.size() && i < cells.size(); ++i) row[header[i]] = cells[i];
    rows.push_back(row);
  }
  return rows;
}

}  // namespace

TEST_F(CliTest, EvalScoresEachMethodAndWritesTablesAndASheet) {
  const auto out = path("eval");
  const auto r = run({"eval", (kSamples / "dandelions.jpg").string(), "--methods", "scale,crop", "--width",
                      "50%", "--max-side", "160", "--out-dir", out.string(), "-q"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(r.err.empty()) << "--quiet printed: " << r.err;
  const auto rows = read_csv(out / "results.csv");
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[0].at("method"), "scale");
  EXPECT_EQ(rows[1].at("method"), "crop");
  std::map<std::string, std::map<std::string, double>> v;
  for (const auto& row : rows) {
    EXPECT_EQ(row.at("photo"), "dandelions.jpg");
    EXPECT_EQ(row.at("width"), "80");  // 500x281 downscaled to 160x90, then halved
    EXPECT_EQ(row.at("height"), "90");
    for (const char* k : {"coherence", "completeness", "bds", "seconds"})
      v[row.at("method")][k] = std::stod(row.at(k));
  }
  for (const auto& [method, s] : v) {
    EXPECT_GE(s.at("coherence"), 0.0) << method;
    EXPECT_LT(s.at("coherence"), 1.0) << method;
    EXPECT_GT(s.at("completeness"), 0.0) << method;  // half the photo is gone either way
    EXPECT_LT(s.at("completeness"), 1.0) << method;
    EXPECT_NEAR(s.at("bds"), s.at("coherence") + s.at("completeness"), 1e-6) << method;
    EXPECT_GE(s.at("seconds"), 0.0) << method;
  }
  // A crop copies source pixels (nothing new: coherent) but drops half of them (incomplete); a
  // scaling distorts every patch, so its output is less coherent than the crop's.
  EXPECT_LT(v["crop"]["coherence"], v["crop"]["completeness"]);
  EXPECT_LT(v["crop"]["coherence"], v["scale"]["coherence"]);

  const std::string md = read_file(out / "results.md");
  EXPECT_NE(md.find("| dandelions.jpg | - | scale |"), std::string::npos) << md;
  EXPECT_NE(md.find("| dandelions.jpg | - | crop |"), std::string::npos) << md;
  EXPECT_NE(md.find("lower is better"), std::string::npos);
  EXPECT_NE(md.find("## Mean per category"), std::string::npos);
  // Source, scale and crop side by side at the source's height.
  const retarget::Photo sheet = retarget::load_photo(out / "dandelions_sheet.png");
  EXPECT_EQ(sheet.pixels.width(), 160 + 80 + 80 + 2 * 8);
  EXPECT_GT(sheet.pixels.height(), 90);  // the labels are below the pictures
  EXPECT_EQ(retarget::load_photo(out / "dandelions_crop.png").pixels.width(), 80);
  EXPECT_EQ(retarget::load_photo(out / "dandelions_scale.png").pixels.width(), 80);
}

TEST_F(CliTest, EvalReadsCategoriesAndSkipsUnreadablePhotos) {
  const auto photos = path("photos");
  fs::create_directories(photos);
  fs::copy_file(kSamples / "grass.png", photos / "grass.png");
  std::ofstream(photos / "broken.jpg") << "not a photo";
  std::ofstream(photos / "MANIFEST.tsv") << "file\tcategory\tnotes\ngrass.png\tpure_texture\tx\n";
  const auto out = path("eval");
  const auto r = run({"eval", photos.string(), "--methods", "crop", "--width", "60%", "--max-side", "96",
                      "--out-dir", out.string(), "-q"});
  EXPECT_EQ(r.exit_code, 3) << r.err;
  EXPECT_NE(r.err.find("broken.jpg"), std::string::npos) << r.err;
  const auto rows = read_csv(out / "results.csv");
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_EQ(rows[0].at("photo"), "grass.png");
  EXPECT_EQ(rows[0].at("category"), "pure_texture");
  EXPECT_NE(read_file(out / "results.md").find("| pure_texture | 1 | crop |"), std::string::npos);
  EXPECT_FALSE(fs::exists(out / "broken_crop.png"));
}

TEST_F(CliTest, EvalRefusesBadRequestsWithOneLineAndNoFiles) {
  const std::string in = (kSamples / "dandelions.jpg").string();
  const std::string out = path("eval").string();
  const std::vector<std::vector<std::string>> cases = {
      {"eval", path("missing.jpg").string(), "--width", "50%", "--out-dir", out},    // missing photo
      {"eval", in, "--methods", "scale,magic", "--width", "50%", "--out-dir", out},  // unknown method
      {"eval", in, "--methods", "scale,", "--width", "50%", "--out-dir", out},
      {"eval", in, "--width", "abc", "--out-dir", out},
      {"eval", in, "--width", "50%"},  // no --out-dir
      {"eval", in, "--out-dir", out},  // no size
      {"eval", in, "--width", "150%", "--methods", "crop", "--max-side", "64", "--out-dir", out},
  };
  for (const auto& args : cases) {
    const auto r = run(args);
    EXPECT_TRUE(r.exit_code == 2 || r.exit_code == 3) << args[1] << " " << args[3] << ": " << r.err;
    EXPECT_EQ(cli_test::line_count(r.err), 1) << r.err;
    EXPECT_FALSE(fs::exists(out)) << args[3];
  }
}

// An editor session's strokes apply to a headless run: an eraser stroke takes its disc out of
// the T-mask, a brush stroke puts its disc in; a malformed session is one line and exit 3.
TEST_F(CliTest, AppliesTheStrokesOfAnEditorSession) {
  const fs::path photo = kSamples / "grass.png";
  retarget::Session session;
  session.photo = photo;
  retarget::Stroke erase{
      retarget::StrokeTool::tmask_remove, 40.0f, 1.0f, {{150.0f, 150.0f}, {200.0f, 150.0f}}};
  session.strokes.push_back(erase);
  retarget::save_session(path("grass.png.retarget.json"), session);
  const auto r = run({"analyze", photo.string(), "--strokes", path("grass.png.retarget.json").string(),
                      "--dump-dir", path("dump").string(), "-q"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const retarget::Image tmask = retarget::load_photo(path("dump") / "tmask.png").pixels;
  const auto at = [&](int x, int y) { return tmask.row<std::uint8_t>(y)[x * tmask.channels()]; };
  EXPECT_EQ(at(175, 150), 0) << "the erased disc is still texture";
  EXPECT_EQ(at(150, 120), 0);
  EXPECT_EQ(at(400, 400), 255) << "grass away from the stroke is texture";

  std::ofstream(path("bad.retarget.json")) << "{\"version\": 1, \"strokes\": [{\"tool\": \"nope\"}]}";
  const auto bad = run({"analyze", photo.string(), "--strokes", path("bad.retarget.json").string(),
                        "--dump-dir", path("dump2").string(), "-q"});
  EXPECT_EQ(bad.exit_code, 3);
  EXPECT_EQ(std::count(bad.err.begin(), bad.err.end(), '\n'), 1) << bad.err;
}

// 16-bit PNG and TIFF photos keep their 16 bits through the synthesis to the saved result: the
// finest steps of a 16-bit gradient survive (an 8-bit path would leave only multiples of 257).
TEST_F(CliTest, SixteenBitPhotosKeepSixteenBits) {
  const retarget::Photo sample = retarget::load_photo(kSamples / "coffee.jpg");
  retarget::Photo deep;
  deep.pixels = retarget::Image(sample.pixels.width(), sample.pixels.height(), 3, retarget::SampleType::u16);
  for (int y = 0; y < deep.pixels.height(); ++y)
    for (int x = 0; x < 3 * deep.pixels.width(); ++x)
      deep.pixels.row<std::uint16_t>(y)[x] =
          static_cast<std::uint16_t>(257 * sample.pixels.row<std::uint8_t>(y)[x] + (x * 7 + y * 13) % 251);
  for (const char* name : {"deep.png", "deep.tif"}) {
    SCOPED_TRACE(name);
    retarget::save_photo(path(name), deep);
    const fs::path out = path(std::string("out_") + name);
    const auto r = run({path(name).string(), "-o", out.string(), "--width", "50%", "-q"});
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const retarget::Photo result = retarget::load_photo(out);
    ASSERT_EQ(result.pixels.type(), retarget::SampleType::u16);
    EXPECT_EQ(result.pixels.width(), 250);
    std::size_t fine = 0, total = 0;
    for (int y = 0; y < result.pixels.height(); ++y)
      for (int x = 0; x < 3 * result.pixels.width(); ++x, ++total)
        fine += result.pixels.row<std::uint16_t>(y)[x] % 257 != 0;
    EXPECT_GT(fine, total / 2) << "the result lost its low bits";
  }
}
