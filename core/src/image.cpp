// Image construction and sample-type conversion.
#include "retarget/image.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <string>

#include "retarget/error.hpp"

#ifdef __linux__
#include <sys/mman.h>
#endif

#if defined(__SANITIZE_THREAD__)
#include <opencv2/core/utility.hpp>

namespace {
// ThreadSanitizer cannot see the synchronization inside OpenCV's uninstrumented thread pool and
// reports every cv::parallel_for_ body. Under it OpenCV's loops run serially, and TSan checks the
// project's own threads. (Here because every program that uses core links this file.)
const bool opencv_loops_serial = (cv::setNumThreads(0), true);
}  // namespace
#endif

namespace retarget {

namespace {
constexpr std::size_t kMappedBytes = std::size_t{4} << 20;  // from here on buffers are mapped
}  // namespace

template <class T>
T* PixelAllocator<T>::allocate(std::size_t n) {
  const std::size_t bytes = n * sizeof(T);
#ifdef __linux__
  if (bytes >= kMappedBytes) {
    void* p = mmap(nullptr, bytes, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
    if (p == MAP_FAILED) throw std::bad_alloc();
    madvise(p, bytes, MADV_HUGEPAGE);  // advice only: without it the buffer works the same
    return static_cast<T*>(p);
  }
#endif
  void* p = std::calloc(n, sizeof(T));
  if (!p) throw std::bad_alloc();
  return static_cast<T*>(p);
}

template <class T>
void PixelAllocator<T>::deallocate(T* p, std::size_t n) {
#ifdef __linux__
  if (n * sizeof(T) >= kMappedBytes) {
    munmap(p, n * sizeof(T));
    return;
  }
#endif
  std::free(p);
}

template struct PixelAllocator<std::byte>;

Image::Image(int width, int height, int channels, SampleType type)
    : width_(width), height_(height), channels_(channels), type_(type) {
  if (width <= 0 || height <= 0)
    throw Error(ErrorKind::usage,
                "image size " + std::to_string(width) + "x" + std::to_string(height) + " must be positive");
  if (channels < 1 || channels > 4)
    throw Error(ErrorKind::usage,
                "image channel count " + std::to_string(channels) + " is out of range 1..4");
  data_.resize(stride() * static_cast<std::size_t>(height));
}

namespace {

float to_unit(const Image& img, std::size_t i) {
  switch (img.type()) {
    case SampleType::u8: return reinterpret_cast<const std::uint8_t*>(img.data())[i] / 255.0f;
    case SampleType::u16: return reinterpret_cast<const std::uint16_t*>(img.data())[i] / 65535.0f;
    case SampleType::f32: return reinterpret_cast<const float*>(img.data())[i];
  }
  return 0.0f;
}

}  // namespace

Image convert(const Image& src, SampleType to) {
  if (src.empty() || src.type() == to) return src;
  Image dst(src.width(), src.height(), src.channels(), to);
  const std::size_t n = static_cast<std::size_t>(src.width()) * src.height() * src.channels();
  // Integer <-> integer conversions are exact multiples of 257, so do them without floats.
  if (src.type() == SampleType::u8 && to == SampleType::u16) {
    auto* s = reinterpret_cast<const std::uint8_t*>(src.data());
    auto* d = reinterpret_cast<std::uint16_t*>(dst.data());
    for (std::size_t i = 0; i < n; ++i) d[i] = static_cast<std::uint16_t>(s[i] * 257);
    return dst;
  }
  if (src.type() == SampleType::u16 && to == SampleType::u8) {
    auto* s = reinterpret_cast<const std::uint16_t*>(src.data());
    auto* d = reinterpret_cast<std::uint8_t*>(dst.data());
    for (std::size_t i = 0; i < n; ++i) d[i] = static_cast<std::uint8_t>((s[i] + 128) / 257);
    return dst;
  }
  for (std::size_t i = 0; i < n; ++i) {
    const float v = to_unit(src, i);
    const float c = std::clamp(v, 0.0f, 1.0f);
    switch (to) {
      case SampleType::u8:
        reinterpret_cast<std::uint8_t*>(dst.data())[i] = static_cast<std::uint8_t>(std::lround(c * 255.0f));
        break;
      case SampleType::u16:
        reinterpret_cast<std::uint16_t*>(dst.data())[i] =
            static_cast<std::uint16_t>(std::lround(c * 65535.0f));
        break;
      case SampleType::f32: reinterpret_cast<float*>(dst.data())[i] = v; break;
    }
  }
  return dst;
}

}  // namespace retarget
