// SLIC super-pixels (Achanta et al., TPAMI 2012). Ours, because OpenCV's SLIC is in opencv_contrib.
// Only the colour conversion uses OpenCV; the clustering is plain arrays and loops so that it can
// move to the GPU unchanged (one thread per pixel for assignment, a reduction for the update).
#include "retarget/slic.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

#include "cv_bridge.hpp"
#include "lab_conversion.hpp"
#include "retarget/error.hpp"

namespace retarget {

namespace {

// Labels are u16 and connectivity enforcement keeps segments of at least a quarter of the expected
// size, so at most about 4M labels survive; this bound keeps them below 65536.
constexpr int kMaxSuperpixels = 16383;

struct Center {
  float l, a, b, x, y;
};

// CIELAB (L in 0..100, a/b about -128..127, OpenCV's float convention) as three planar arrays.
struct LabPlanes {
  int width = 0, height = 0;
  std::vector<float> l, a, b;
};

// Reads pixel x of row `row` as RGB in [0,1] (grey is replicated, alpha ignored).
template <class T>
void read_rgb(const T* row, int x, int channels, float scale, float* rgb) {
  const T* px = row + static_cast<std::size_t>(x) * channels;
  if (channels < 3) {
    rgb[0] = rgb[1] = rgb[2] = px[0] * scale;
  } else {
    rgb[0] = px[0] * scale;
    rgb[1] = px[1] * scale;
    rgb[2] = px[2] * scale;
  }
}

// Converts row by row through small buffers: whole-image temporaries cost more in page faults
// than the conversion itself on a 1 MP image.
LabPlanes to_lab(const Image& image) {
  LabPlanes p;
  p.width = image.width();
  p.height = image.height();
  const std::size_t n = static_cast<std::size_t>(p.width) * p.height;
  p.l.resize(n);
  p.a.resize(n);
  p.b.resize(n);
  const int c = image.channels();
  // Bands of rows: one cvtColor call per band keeps its per-call overhead negligible.
  const int band = 32;
  cv::parallel_for_(cv::Range(0, (p.height + band - 1) / band), [&](const cv::Range& r) {
    for (int b = r.start; b < r.end; ++b) {
      const int y0 = b * band, y1 = std::min(p.height, y0 + band);
      cv::Mat rgb(y1 - y0, p.width, CV_32FC3), lab;
      for (int y = y0; y < y1; ++y) {
        float* out = rgb.ptr<float>(y - y0);
        for (int x = 0; x < p.width; ++x) {
          switch (image.type()) {
            case SampleType::u8:
              read_rgb(image.row<std::uint8_t>(y), x, c, 1.0f / 255.0f, out + 3 * x);
              break;
            case SampleType::u16:
              read_rgb(image.row<std::uint16_t>(y), x, c, 1.0f / 65535.0f, out + 3 * x);
              break;
            case SampleType::f32: read_rgb(image.row<float>(y), x, c, 1.0f, out + 3 * x); break;
          }
          // OpenCV's float Lab conversion expects [0,1]; written so that NaN becomes 0.
          for (int k = 0; k < 3; ++k) {
            const float v = out[3 * x + k];
            out[3 * x + k] = v > 0.0f ? (v < 1.0f ? v : 1.0f) : 0.0f;
          }
        }
      }
      detail::rgb_to_lab(rgb, lab);
      for (int y = y0; y < y1; ++y) {
        const float* in = lab.ptr<float>(y - y0);
        const std::size_t base = static_cast<std::size_t>(y) * p.width;
        for (int x = 0; x < p.width; ++x) {
          p.l[base + x] = in[3 * x];
          p.a[base + x] = in[3 * x + 1];
          p.b[base + x] = in[3 * x + 2];
        }
      }
    }
  });
  return p;
}

// Squared CIELAB gradient magnitude with central differences (clamped at the border): the seed
// perturbation of the paper moves each seed off edges and noisy pixels.
float gradient(const LabPlanes& p, int x, int y) {
  const int xl = std::max(x - 1, 0), xr = std::min(x + 1, p.width - 1);
  const int yu = std::max(y - 1, 0), yd = std::min(y + 1, p.height - 1);
  auto d2 = [&](int x0, int y0, int x1, int y1) {
    const std::size_t i = static_cast<std::size_t>(y0) * p.width + x0;
    const std::size_t j = static_cast<std::size_t>(y1) * p.width + x1;
    const float dl = p.l[i] - p.l[j], da = p.a[i] - p.a[j], db = p.b[i] - p.b[j];
    return dl * dl + da * da + db * db;
  };
  return d2(xr, y, xl, y) + d2(x, yd, x, yu);
}

// One seed per cell of an nx x ny grid (cells of W/nx by H/ny, so the grid fills the image).
std::vector<Center> seed_centers(const LabPlanes& p, int nx, int ny) {
  const float sx = static_cast<float>(p.width) / nx, sy = static_cast<float>(p.height) / ny;
  std::vector<Center> centers;
  centers.reserve(static_cast<std::size_t>(nx) * ny);
  for (int j = 0; j < ny; ++j) {
    for (int i = 0; i < nx; ++i) {
      int cx = std::min(static_cast<int>((i + 0.5f) * sx), p.width - 1);
      int cy = std::min(static_cast<int>((j + 0.5f) * sy), p.height - 1);
      // Lowest gradient in the 3x3 neighbourhood; ties keep the first in scan order.
      float best = std::numeric_limits<float>::max();
      int bx = cx, by = cy;
      for (int dy = -1; dy <= 1; ++dy) {
        for (int dx = -1; dx <= 1; ++dx) {
          const int x = cx + dx, y = cy + dy;
          if (x < 0 || y < 0 || x >= p.width || y >= p.height) continue;
          const float g = gradient(p, x, y);
          if (g < best) {
            best = g;
            bx = x;
            by = y;
          }
        }
      }
      const std::size_t k = static_cast<std::size_t>(by) * p.width + bx;
      centers.push_back({p.l[k], p.a[k], p.b[k], static_cast<float>(bx), static_cast<float>(by)});
    }
  }
  return centers;
}

// Assignment step for the rows [y0, y1): every centre scans its 2S x 2S window clipped to these
// rows. Each pixel's choice depends only on the centres (ties keep the lower centre index), so
// splitting by rows gives the same labels whatever the number of threads.
void assign_rows(const LabPlanes& p, const std::vector<Center>& centers, float step, float spatial_w, int y0,
                 int y1, std::vector<int>& labels, std::vector<float>& dist) {
  for (int y = y0; y < y1; ++y) {
    float* d = dist.data() + static_cast<std::size_t>(y) * p.width;
    std::fill(d, d + p.width, std::numeric_limits<float>::max());
  }
  for (std::size_t k = 0; k < centers.size(); ++k) {
    const Center& c = centers[k];
    const int ya = std::max(y0, static_cast<int>(std::floor(c.y - step)));
    const int yb = std::min(y1, static_cast<int>(std::ceil(c.y + step)) + 1);
    if (ya >= yb) continue;
    const int xa = std::max(0, static_cast<int>(std::floor(c.x - step)));
    const int xb = std::min(p.width, static_cast<int>(std::ceil(c.x + step)) + 1);
    for (int y = ya; y < yb; ++y) {
      const std::size_t row = static_cast<std::size_t>(y) * p.width;
      const float* L = p.l.data() + row;
      const float* A = p.a.data() + row;
      const float* B = p.b.data() + row;
      float* d = dist.data() + row;
      int* lab = labels.data() + row;
      const float dy = y - c.y;
      const float wdy2 = spatial_w * dy * dy;
      const int kk = static_cast<int>(k);
      // Branch-free (min and a bit mask) so that the compiler vectorizes the row.
      for (int x = xa; x < xb; ++x) {
        const float dl = L[x] - c.l, da = A[x] - c.a, db = B[x] - c.b;
        const float dx = static_cast<float>(x) - c.x;
        const float D = dl * dl + da * da + db * db + spatial_w * dx * dx + wdy2;
        const float old_d = d[x];
        const int better = -static_cast<int>(D < old_d);  // all ones when the centre is closer
        d[x] = std::min(D, old_d);
        lab[x] = (kk & better) | (lab[x] & ~better);
      }
    }
  }
}

// Connectivity enforcement. K-means labels can be split into several pieces; every 4-connected
// piece becomes its own segment, and pieces smaller than `min_size` are merged, smallest first,
// into the neighbouring segment whose mean colour is closest. (Achanta's reference code merges a
// piece into whichever segment precedes it in scan order, which on a strong edge often means the
// one across the edge.) A union of adjacent connected sets is connected, so every output label is
// one component. Labels are numbered by their first pixel in scan order. Returns the count.
int enforce_connectivity(const LabPlanes& lab, const std::vector<int>& in, int min_size, Image& out) {
  const int w = lab.width, h = lab.height;
  const std::size_t n = static_cast<std::size_t>(w) * h;

  // 1. Pieces: flood fill in scan order.
  std::vector<int> piece(n, -1);
  std::vector<int> size;
  std::vector<double> sum;  // per piece: L, a, b sums
  std::vector<int> stack;
  for (std::size_t start = 0; start < n; ++start) {
    if (piece[start] >= 0) continue;
    const int id = static_cast<int>(size.size());
    const int old = in[start];
    int count = 0;
    double sl = 0, sa = 0, sb = 0;
    stack.assign(1, static_cast<int>(start));
    piece[start] = id;
    while (!stack.empty()) {
      const int i = stack.back();
      stack.pop_back();
      ++count;
      sl += lab.l[i];
      sa += lab.a[i];
      sb += lab.b[i];
      const int px = i % w, py = i / w;
      auto visit = [&](int j) {
        if (piece[j] < 0 && in[j] == old) {
          piece[j] = id;
          stack.push_back(j);
        }
      };
      if (px > 0) visit(i - 1);
      if (px + 1 < w) visit(i + 1);
      if (py > 0) visit(i - w);
      if (py + 1 < h) visit(i + w);
    }
    size.push_back(count);
    sum.insert(sum.end(), {sl, sa, sb});
  }
  const int pieces = static_cast<int>(size.size());

  // 2. Pixels of each piece (counting sort), to find a small piece's neighbours.
  std::vector<int> first(pieces + 1, 0);
  for (std::size_t i = 0; i < n; ++i) ++first[piece[i] + 1];
  for (int k = 0; k < pieces; ++k) first[k + 1] += first[k];
  std::vector<int> pixels(n);
  {
    std::vector<int> fill(first.begin(), first.end() - 1);
    for (std::size_t i = 0; i < n; ++i) pixels[fill[piece[i]]++] = static_cast<int>(i);
  }

  // 3. Merge small pieces, smallest first (ties by id), with a union-find over pieces.
  std::vector<int> parent(pieces);
  for (int k = 0; k < pieces; ++k) parent[k] = k;
  auto find = [&](int k) {
    while (parent[k] != k) k = parent[k] = parent[parent[k]];
    return k;
  };
  std::vector<int> order;
  for (int k = 0; k < pieces; ++k)
    if (size[k] < min_size) order.push_back(k);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return size[a] < size[b]; });
  std::vector<int> group_size = size;
  for (int k : order) {
    const int root = find(k);
    if (group_size[root] >= min_size) continue;
    const double* g = &sum[3 * static_cast<std::size_t>(root)];
    const double gl = g[0] / group_size[root], ga = g[1] / group_size[root], gb = g[2] / group_size[root];
    int best = -1;
    double best_d = 0;
    for (int t = first[k]; t < first[k + 1]; ++t) {
      const int i = pixels[t];
      const int px = i % w, py = i / w;
      const int nb[4] = {px > 0 ? i - 1 : -1, px + 1 < w ? i + 1 : -1, py > 0 ? i - w : -1,
                         py + 1 < h ? i + w : -1};
      for (int j : nb) {
        if (j < 0) continue;
        const int r = find(piece[j]);
        if (r == root || r == best) continue;
        const double* q = &sum[3 * static_cast<std::size_t>(r)];
        const double dl = q[0] / group_size[r] - gl, da = q[1] / group_size[r] - ga,
                     db = q[2] / group_size[r] - gb;
        const double d = dl * dl + da * da + db * db;
        if (best < 0 || d < best_d || (d == best_d && r < best)) {
          best = r;
          best_d = d;
        }
      }
    }
    if (best < 0) continue;  // the whole image is this one piece
    parent[root] = best;
    group_size[best] += group_size[root];
    for (int c = 0; c < 3; ++c) sum[3 * static_cast<std::size_t>(best) + c] += g[c];
  }

  // 4. Contiguous labels in scan order of each segment's first pixel.
  std::vector<int> label_of(pieces, -1);
  int next = 0;
  for (int y = 0; y < h; ++y) {
    std::uint16_t* row = out.row<std::uint16_t>(y);
    for (int x = 0; x < w; ++x) {
      const int r = find(piece[static_cast<std::size_t>(y) * w + x]);
      if (label_of[r] < 0) label_of[r] = next++;
      row[x] = static_cast<std::uint16_t>(label_of[r]);
    }
  }
  return next;
}

}  // namespace

Superpixels slic(const Image& image, const SlicOptions& options, const JobControl& job) {
  if (image.empty()) throw Error(ErrorKind::usage, "slic: the image is empty");
  if (options.superpixels < 1 || options.superpixels > kMaxSuperpixels)
    throw Error(ErrorKind::usage, "slic: super-pixel count " + std::to_string(options.superpixels) +
                                      " is out of range 1.." + std::to_string(kMaxSuperpixels));
  if (!(options.compactness >= 0.0f) || !std::isfinite(options.compactness))
    throw Error(ErrorKind::usage,
                "slic: compactness " + std::to_string(options.compactness) + " must be >= 0");
  if (options.iterations < 1 || options.iterations > 1000)
    throw Error(ErrorKind::usage,
                "slic: iteration count " + std::to_string(options.iterations) + " is out of range 1..1000");

  const LabPlanes lab = to_lab(image);
  const int w = lab.width, h = lab.height;
  const std::size_t n = static_cast<std::size_t>(w) * h;
  const int m = static_cast<int>(std::min<std::size_t>(options.superpixels, n));
  const float step = std::max(1.0f, std::sqrt(static_cast<float>(n) / m));
  // D^2 = d_lab^2 + (d_xy / S)^2 m^2 (Achanta eq. 3 squared; the root is monotone, so skip it).
  const float spatial_w = options.compactness * options.compactness / (step * step);

  // A regular grid of about M cells.
  const int nx = std::clamp(static_cast<int>(std::lround(w / step)), 1, w);
  const int ny = std::clamp(static_cast<int>(std::lround(h / step)), 1, h);
  std::vector<Center> centers = seed_centers(lab, nx, ny);
  // Start from the grid cells, so that a pixel no window reaches (rare, after centres drift)
  // still has a sensible label; assignment keeps the previous label for such pixels.
  std::vector<int> labels(n);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      labels[static_cast<std::size_t>(y) * w + x] =
          std::min(y * ny / h, ny - 1) * nx + std::min(x * nx / w, nx - 1);
  std::vector<float> dist(n);
  const std::size_t k_count = centers.size();
  std::vector<double> sum(k_count * 5);
  std::vector<int> count(k_count);

  // Row bands for the assignment; the result does not depend on how many there are.
  const int bands = std::clamp(h / 32, 1, 16);
  for (int it = 0; it < options.iterations; ++it) {
    job.check_cancel();
    cv::parallel_for_(cv::Range(0, bands), [&](const cv::Range& r) {
      for (int b = r.start; b < r.end; ++b)
        assign_rows(lab, centers, step, spatial_w, b * h / bands, (b + 1) * h / bands, labels, dist);
    });
    // Update: each centre moves to the mean colour and position of its pixels (sums in double and
    // in scan order, so the result is exact and repeatable). Empty clusters keep their place.
    std::fill(sum.begin(), sum.end(), 0.0);
    std::fill(count.begin(), count.end(), 0);
    for (int y = 0; y < h; ++y) {
      for (int x = 0; x < w; ++x) {
        const std::size_t i = static_cast<std::size_t>(y) * w + x;
        const std::size_t k = static_cast<std::size_t>(labels[i]);
        double* s = &sum[k * 5];
        s[0] += lab.l[i];
        s[1] += lab.a[i];
        s[2] += lab.b[i];
        s[3] += x;
        s[4] += y;
        ++count[k];
      }
    }
    for (std::size_t k = 0; k < k_count; ++k) {
      if (count[k] == 0) continue;
      const double inv = 1.0 / count[k];
      const double* s = &sum[k * 5];
      centers[k] = {static_cast<float>(s[0] * inv), static_cast<float>(s[1] * inv),
                    static_cast<float>(s[2] * inv), static_cast<float>(s[3] * inv),
                    static_cast<float>(s[4] * inv)};
    }
  }

  Superpixels out;
  out.labels = Image(w, h, 1, SampleType::u16);
  // Rounded up: then at most 4M segments survive, which keeps labels within u16.
  const int min_size =
      static_cast<int>((n + 4 * static_cast<std::size_t>(m) - 1) / (4 * static_cast<std::size_t>(m)));
  out.count = enforce_connectivity(lab, labels, min_size, out.labels);
  return out;
}

}  // namespace retarget
