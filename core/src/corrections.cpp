// User corrections (T add/remove, protect, discard) applied to the T-mask and the significance map.
#include "retarget/corrections.hpp"

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "retarget/error.hpp"

namespace retarget {

namespace {

// Reads a correction mask at a target size: answers "does the brush cover target pixel (x, y)?",
// sampling the mask pixel under the target pixel's centre when the sizes differ (the identity when
// they agree). Row and column indices are computed once per mask.
class MaskSampler {
 public:
  MaskSampler(const Image& mask, int width, int height, const char* name) : mask_(mask) {
    if (mask.empty()) return;
    if (mask.channels() != 1 || mask.type() != SampleType::u8)
      throw Error(ErrorKind::usage, std::string(name) + " mask must be 1-channel u8");
    xs_.resize(static_cast<std::size_t>(width));
    ys_.resize(static_cast<std::size_t>(height));
    for (int x = 0; x < width; ++x) xs_[static_cast<std::size_t>(x)] = source_index(x, width, mask.width());
    for (int y = 0; y < height; ++y)
      ys_[static_cast<std::size_t>(y)] = source_index(y, height, mask.height());
  }
  bool empty() const { return mask_.empty(); }
  // Row accessor: a pointer to the mask row under target row y, and the column map.
  const std::uint8_t* row(int y) const { return mask_.row<std::uint8_t>(ys_[static_cast<std::size_t>(y)]); }
  bool at(const std::uint8_t* row, int x) const { return row[xs_[static_cast<std::size_t>(x)]] != 0; }

 private:
  // floor((i + 0.5) * src / dst) in integers, clamped: the source pixel under the centre of i.
  static int source_index(int i, int dst, int src) {
    const long long s = ((2LL * i + 1) * src) / (2LL * dst);
    return static_cast<int>(s < src ? s : src - 1);
  }
  const Image& mask_;
  std::vector<int> xs_, ys_;
};

}  // namespace

Image apply_tmask_corrections(const Image& tmask, const Corrections& c) {
  if (tmask.empty() || tmask.channels() != 1 || tmask.type() != SampleType::u8)
    throw Error(ErrorKind::usage, "T-mask must be a non-empty 1-channel u8 image");
  const int w = tmask.width(), h = tmask.height();
  const MaskSampler add(c.tmask_add, w, h, "T-add"), remove(c.tmask_remove, w, h, "T-remove");
  Image out = tmask;
  for (int y = 0; y < h; ++y) {
    std::uint8_t* o = out.row<std::uint8_t>(y);
    if (!add.empty()) {
      const std::uint8_t* a = add.row(y);
      for (int x = 0; x < w; ++x)
        if (add.at(a, x)) o[x] = 255;
    }
    // Applied second, so remove wins where both cover a pixel.
    if (!remove.empty()) {
      const std::uint8_t* r = remove.row(y);
      for (int x = 0; x < w; ++x)
        if (remove.at(r, x)) o[x] = 0;
    }
  }
  return out;
}

void apply_significance_corrections(Image& significance, const Corrections& c) {
  if (significance.empty() || significance.channels() != 1 || significance.type() != SampleType::f32)
    throw Error(ErrorKind::usage, "significance must be a non-empty 1-channel f32 image");
  const int w = significance.width(), h = significance.height();
  const MaskSampler protect(c.protect, w, h, "protect"), discard(c.discard, w, h, "discard");
  for (int y = 0; y < h; ++y) {
    float* s = significance.row<float>(y);
    if (!discard.empty()) {
      const std::uint8_t* d = discard.row(y);
      for (int x = 0; x < w; ++x)
        if (discard.at(d, x)) s[x] = 0.0f;
    }
    // Applied second, so protect wins where both cover a pixel.
    if (!protect.empty()) {
      const std::uint8_t* p = protect.row(y);
      for (int x = 0; x < w; ++x)
        if (protect.at(p, x)) s[x] = 1.0f;
    }
  }
}

}  // namespace retarget
