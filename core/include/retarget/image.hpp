// Plain image buffers shared by every stage, the CLI and (later) the GUI, without exposing OpenCV.
#pragma once

#include <cstddef>
#include <cstdint>
#include <new>
#include <vector>

namespace retarget {

enum class SampleType : std::uint8_t { u8, u16, f32 };

// Bytes per sample of a SampleType.
constexpr std::size_t sample_size(SampleType t) {
  return t == SampleType::u8 ? 1 : t == SampleType::u16 ? 2 : 4;
}

// A non-owning view of interleaved pixels: what cuda/ and file codecs exchange.
struct ImageView {
  void* data = nullptr;
  int width = 0;
  int height = 0;
  int channels = 0;
  SampleType type = SampleType::u8;
  std::size_t stride = 0;  // bytes from one row to the next
};

// The allocator of image buffers: zeroed memory without a second zeroing pass, and buffers of a
// few MiB and more mapped directly with transparent huge pages asked for. A 24 MP photo's stages
// allocate and free gigabytes; in 4 KiB pages the first touch of each page (a fault, slow in
// virtual machines) cost more CPU time than the plan's search.
template <class T>
struct PixelAllocator {
  using value_type = T;
  PixelAllocator() = default;
  template <class U>
  PixelAllocator(const PixelAllocator<U>&) {}
  T* allocate(std::size_t n);
  void deallocate(T* p, std::size_t n);
  // Value-initialization (vector::resize) leaves the already zeroed memory alone.
  template <class U>
  void construct(U*) {}
  template <class U, class... A>
  void construct(U* p, A&&... args) {
    ::new (static_cast<void*>(p)) U(static_cast<A&&>(args)...);
  }
  template <class U>
  bool operator==(const PixelAllocator<U>&) const {
    return true;
  }
};
extern template struct PixelAllocator<std::byte>;

// An owning, tightly packed, interleaved image (rows of width*channels samples, no padding).
// Channel order is grey, grey+alpha, RGB or RGBA. Float images hold values in [0,1] by convention.
class Image {
 public:
  Image() = default;
  // Zero-filled image. Throws Error(usage) for a non-positive size or channels outside 1..4.
  Image(int width, int height, int channels, SampleType type);

  int width() const { return width_; }
  int height() const { return height_; }
  int channels() const { return channels_; }
  SampleType type() const { return type_; }
  bool empty() const { return data_.empty(); }
  std::size_t stride() const { return static_cast<std::size_t>(width_) * channels_ * sample_size(type_); }
  std::size_t size_bytes() const { return data_.size(); }
  bool has_alpha() const { return channels_ == 2 || channels_ == 4; }

  std::byte* data() { return data_.data(); }
  const std::byte* data() const { return data_.data(); }
  template <class T>
  T* row(int y) {
    return reinterpret_cast<T*>(data_.data() + y * stride());
  }
  template <class T>
  const T* row(int y) const {
    return reinterpret_cast<const T*>(data_.data() + y * stride());
  }

  ImageView view() { return {data_.data(), width_, height_, channels_, type_, stride()}; }
  ImageView view() const {
    return {const_cast<std::byte*>(data_.data()), width_, height_, channels_, type_, stride()};
  }

 private:
  int width_ = 0;
  int height_ = 0;
  int channels_ = 0;
  SampleType type_ = SampleType::u8;
  std::vector<std::byte, PixelAllocator<std::byte>> data_;
};

// Converts between sample types: u8 <-> u16 scale by 257, integer -> f32 maps to [0,1],
// f32 -> integer clamps to [0,1] and rounds.
Image convert(const Image& src, SampleType to);

}  // namespace retarget
