// Display conversions for dumps (percentile normalization, resizing, super-pixel outlines) and the
// evaluation's contact sheets.
#include "retarget/visualize.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

#include "cv_bridge.hpp"
#include "retarget/error.hpp"

namespace retarget {

Image normalized_for_display(const Image& map, bool log_scale) {
  if (map.empty() || map.channels() != 1)
    throw Error(ErrorKind::usage, "normalized_for_display needs a 1-channel map");
  Image f = convert(map, SampleType::f32);
  const std::size_t n = static_cast<std::size_t>(f.width()) * f.height();
  float* v = reinterpret_cast<float*>(f.data());
  for (std::size_t i = 0; i < n; ++i) {
    if (!std::isfinite(v[i])) v[i] = 0.0f;
    if (log_scale) v[i] = std::log1p(std::max(v[i], 0.0f));
  }
  std::vector<float> sorted(v, v + n);
  const std::size_t lo_i = n / 100, hi_i = n - 1 - n / 100;
  std::nth_element(sorted.begin(), sorted.begin() + lo_i, sorted.end());
  const float lo = sorted[lo_i];
  std::nth_element(sorted.begin(), sorted.begin() + hi_i, sorted.end());
  const float hi = sorted[hi_i];
  const float scale = hi > lo ? 1.0f / (hi - lo) : 0.0f;
  for (std::size_t i = 0; i < n; ++i) v[i] = std::clamp((v[i] - lo) * scale, 0.0f, 1.0f);
  return f;
}

Image resize_image(const Image& image, int width, int height, Resample mode) {
  if (image.width() == width && image.height() == height) return image;
  const bool shrinking = width <= image.width() && height <= image.height();
  const int interpolation = mode == Resample::nearest ? cv::INTER_NEAREST
                            : shrinking               ? cv::INTER_AREA
                                                      : cv::INTER_LINEAR;
  cv::Mat out;
  cv::resize(detail::as_mat(image), out, cv::Size(width, height), 0, 0, interpolation);
  return detail::to_image(out);
}

Image draw_superpixel_boundaries(const Image& photo, const Image& labels) {
  if (labels.channels() != 1 || labels.type() != SampleType::u16)
    throw Error(ErrorKind::usage, "draw_superpixel_boundaries needs 1-channel u16 labels");
  const int w = labels.width(), h = labels.height();
  const Image small = convert(resize_image(photo, w, h, Resample::linear), SampleType::u8);
  Image rgb(w, h, 3, SampleType::u8);
  const int c = small.channels();
  for (int y = 0; y < h; ++y) {
    const std::uint16_t* l = labels.row<std::uint16_t>(y);
    const std::uint16_t* below = labels.row<std::uint16_t>(std::min(y + 1, h - 1));
    const std::uint8_t* s = small.row<std::uint8_t>(y);
    std::uint8_t* d = rgb.row<std::uint8_t>(y);
    for (int x = 0; x < w; ++x) {
      const bool edge = (x + 1 < w && l[x + 1] != l[x]) || below[x] != l[x];
      for (int k = 0; k < 3; ++k) d[3 * x + k] = s[c * x + (c >= 3 ? k : 0)];
      if (edge) {
        d[3 * x] = 255;
        d[3 * x + 1] = 230;
        d[3 * x + 2] = 0;
      }
    }
  }
  return rgb;
}

namespace {

// Any layout as 8-bit RGB (grey replicated, alpha dropped).
cv::Mat as_rgb8(const Image& image) {
  const Image u8 = convert(image, SampleType::u8);
  const cv::Mat m = detail::as_mat(u8);
  cv::Mat rgb;
  switch (m.channels()) {
    case 1: cv::cvtColor(m, rgb, cv::COLOR_GRAY2RGB); break;
    case 2: {
      std::vector<cv::Mat> ch;
      cv::split(m, ch);
      cv::cvtColor(ch[0], rgb, cv::COLOR_GRAY2RGB);
      break;
    }
    case 4: cv::cvtColor(m, rgb, cv::COLOR_RGBA2RGB); break;
    default: rgb = m.clone();
  }
  return rgb;
}

}  // namespace

Image draw_contact_sheet(const std::vector<SheetTile>& tiles, int height) {
  if (tiles.empty()) throw Error(ErrorKind::usage, "a contact sheet needs at least one tile");
  if (height < 1)
    throw Error(ErrorKind::usage, "contact sheet height " + std::to_string(height) + " is below 1");
  std::vector<int> widths;
  int total = 0;
  std::size_t lines = 0;
  for (const SheetTile& t : tiles) {
    if (t.image.empty()) throw Error(ErrorKind::usage, "a contact sheet tile is empty");
    const int w = std::max(
        1, static_cast<int>(std::lround(static_cast<double>(t.image.width()) * height / t.image.height())));
    widths.push_back(w);
    total += w;
    lines = std::max(lines, t.label.size());
  }
  total += kContactSheetGap * static_cast<int>(tiles.size() - 1);

  // Text about 1/28 of the height (legible at 250-500 px), never so small that it cannot be read.
  constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;
  const double base_scale = std::clamp(height / 560.0, 0.3, 0.8);
  int baseline = 0;
  const int text_h = cv::getTextSize("Ag", kFont, base_scale, 1, &baseline).height;
  const int line_h = text_h + baseline + 4;
  const int band = lines > 0 ? static_cast<int>(lines) * line_h + 6 : 0;

  cv::Mat sheet(height + band, total, CV_8UC3, cv::Scalar(255, 255, 255));
  int x = 0;
  for (std::size_t i = 0; i < tiles.size(); ++i) {
    const int w = widths[i];
    cv::Mat tile;
    cv::resize(as_rgb8(tiles[i].image), tile, cv::Size(w, height), 0, 0,
               w <= tiles[i].image.width() ? cv::INTER_AREA : cv::INTER_LINEAR);
    tile.copyTo(sheet(cv::Rect(x, 0, w, height)));
    int y = height + 4;
    for (const std::string& line : tiles[i].label) {
      // Shrink a line that would overflow its tile rather than let it run into the next one.
      double scale = base_scale;
      const int line_w = cv::getTextSize(line, kFont, scale, 1, &baseline).width;
      if (line_w > w - 4) scale *= std::max(0.1, static_cast<double>(w - 4) / line_w);
      y += line_h;
      cv::putText(sheet, line, cv::Point(x + 2, y - baseline - 2), kFont, scale, cv::Scalar(20, 20, 20), 1,
                  cv::LINE_AA);
    }
    x += w + kContactSheetGap;
  }
  return detail::to_image(sheet);
}

}  // namespace retarget
