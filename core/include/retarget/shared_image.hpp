// A read-only image owned or shared with whoever made it: the inputs of the synthesis and the
// merge, so that the pipeline hands its results over without copying them (at 24 MP the photo in
// f32, the masks and the BackwardMap come to 700 MB). Made from an Image (moved in, or copied) or
// from a shared pointer; reads like a const Image.
#pragma once

#include <cstddef>
#include <memory>
#include <utility>

#include "retarget/image.hpp"

namespace retarget {

class SharedImage {
 public:
  SharedImage() = default;
  SharedImage(Image image) : image_(std::make_shared<const Image>(std::move(image))) {}  // NOLINT
  SharedImage(std::shared_ptr<const Image> image) : image_(std::move(image)) {}          // NOLINT

  const Image& get() const { return image_ ? *image_ : none(); }
  operator const Image&() const { return get(); }  // NOLINT: stands where an Image stood
  const Image* operator->() const { return &get(); }
  const Image& operator*() const { return get(); }

  int width() const { return get().width(); }
  int height() const { return get().height(); }
  int channels() const { return get().channels(); }
  SampleType type() const { return get().type(); }
  bool empty() const { return get().empty(); }
  template <class T>
  const T* row(int y) const {
    return get().row<T>(y);
  }

 private:
  static const Image& none() {
    static const Image empty;
    return empty;
  }
  std::shared_ptr<const Image> image_;
};

}  // namespace retarget
