// Seam carving to 50% width (find_seams + remove_seams, the significance map excluded) on a
// 500x333 photo and a 2048-px one, the figures to hold against liblqr
// (`convert in.png -liquid-rescale 50%x100% out.png`, whose time also includes PNG decoding and
// encoding). Also times a whole F-MultiOp plan of the small photo.
//
// Photos: the bundled chelsea_cat.png; for 2048 px an original from RETARGET_PHOTOS or
// ~/.cache/retarget-photos (extract them with ../shared/data/get-originals.sh), else a 500-px
// photo from the shared data upscaled, else synthetic noise with structure. The label of each
// benchmark says which image and size it used.
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <random>
#include <string>

#include "retarget/io.hpp"
#include "retarget/multiop.hpp"
#include "retarget/op_plan.hpp"
#include "retarget/seam_carving.hpp"
#include "retarget/significance.hpp"

namespace {

namespace fs = std::filesystem;

struct Input {
  retarget::Image image, significance;
  std::string label;
};

// Noise on a few smooth shapes, so seams have both flat and busy regions to choose from.
retarget::Image synthetic(int w, int h) {
  retarget::Image img(w, h, 3, retarget::SampleType::u8);
  std::mt19937 rng(1);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const double u = static_cast<double>(x) / w, v = static_cast<double>(y) / h;
      const bool disc = (u - 0.6) * (u - 0.6) + (v - 0.5) * (v - 0.5) < 0.04;
      const int base = disc ? 200 : static_cast<int>(80 + 60 * std::sin(6.0 * u) * std::cos(4.0 * v));
      const int amp = u < 0.3 ? 4 : 60;  // a quiet band on the left
      for (int c = 0; c < 3; ++c)
        img.row<std::uint8_t>(y)[3 * x + c] = static_cast<std::uint8_t>(
            std::clamp(base + c * 15 + static_cast<int>(rng() % (amp + 1)) - amp / 2, 0, 255));
    }
  return img;
}

// The photo scaled (area or bilinear) to the given width, keeping its aspect ratio.
retarget::Image scaled_to_width(const retarget::Image& img, int width) {
  retarget::OpPlan plan;
  plan.source_width = img.width();
  plan.source_height = img.height();
  plan.target_width = width;
  plan.target_height = static_cast<int>(std::lround(static_cast<double>(img.height()) * width / img.width()));
  plan.ops.push_back(retarget::ScaleOp{plan.target_width, plan.target_height});
  return retarget::apply_plan(plan, img);
}

Input make_input(const retarget::Image& img, const std::string& what) {
  Input in{img, retarget::gradient_significance(img), {}};
  in.label = what + " " + std::to_string(img.width()) + "x" + std::to_string(img.height());
  return in;
}

const Input& small_photo() {
  static const Input in = [] {
    try {
      return make_input(retarget::load_photo(fs::path(RETARGET_SAMPLES_DIR) / "chelsea_cat.png").pixels,
                        "chelsea_cat.png");
    } catch (const std::exception&) {
      return make_input(synthetic(500, 333), "synthetic");
    }
  }();
  return in;
}

const Input& large_photo() {
  static const Input in = [] {
    std::vector<fs::path> originals;
    if (const char* env = std::getenv("RETARGET_PHOTOS")) originals.emplace_back(env);
    if (const char* home = std::getenv("HOME"))
      originals.push_back(fs::path(home) / ".cache/retarget-photos");
    for (const fs::path& dir : originals)
      for (const char* name : {"autumn_valley_lomiri.jpg", "meadow_mountains_lomiri.jpg"}) {
        try {
          const retarget::Image img = retarget::load_photo(dir / name).pixels;
          return make_input(scaled_to_width(img, 2048), std::string(name) + " (original, downscaled)");
        } catch (const std::exception&) {
        }
      }
    try {
      const fs::path small = fs::path(RETARGET_SHARED_DATA_DIR) / "photos/small/autumn_valley_lomiri.png";
      return make_input(scaled_to_width(retarget::load_photo(small).pixels, 2048),
                        "autumn_valley_lomiri.png (500 px, upscaled)");
    } catch (const std::exception&) {
      return make_input(synthetic(2048, 1365), "synthetic");
    }
  }();
  return in;
}

void carve_half(benchmark::State& state, const Input& in) {
  const int count = in.image.width() / 2;
  for (auto _ : state) {
    const auto seams = retarget::find_seams(in.image, in.significance, count);
    retarget::Image out = retarget::remove_seams(in.image, seams);
    benchmark::DoNotOptimize(out.data());
  }
  state.SetLabel(in.label + " -> " + std::to_string(in.image.width() - count) + "x" +
                 std::to_string(in.image.height()));
  state.counters["seams"] = count;
}

void BM_SeamsHalfWidth_Small(benchmark::State& state) {
  carve_half(state, small_photo());
}
void BM_SeamsHalfWidth_2048(benchmark::State& state) {
  carve_half(state, large_photo());
}

void BM_MultiOpPlan_Small(benchmark::State& state) {
  const Input& in = small_photo();
  const int tw = in.image.width() * 6 / 10, th = in.image.height() * 9 / 10;
  for (auto _ : state) {
    retarget::OpPlan plan =
        retarget::plan_retarget(in.image, in.significance, tw, th, retarget::Method::multiop);
    benchmark::DoNotOptimize(plan.cost);
  }
  state.SetLabel(in.label + " -> " + std::to_string(tw) + "x" + std::to_string(th));
}

}  // namespace

BENCHMARK(BM_SeamsHalfWidth_Small)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_SeamsHalfWidth_2048)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_MultiOpPlan_Small)->Unit(benchmark::kMillisecond);

BENCHMARK_MAIN();
