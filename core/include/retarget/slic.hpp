// SLIC super-pixels (Achanta et al., TPAMI 2012). Written here because OpenCV's SLIC lives in
// opencv_contrib, whose Debian package pulls in Qt and Tesseract.
#pragma once

#include "retarget/image.hpp"
#include "retarget/progress.hpp"

namespace retarget {

struct SlicOptions {
  int superpixels = 500;      // M, the wanted number of super-pixels (about M are returned)
  float compactness = 10.0f;  // m: weight of spatial against CIELAB colour distance
  int iterations = 10;        // k-means iterations
};

struct Superpixels {
  Image labels;  // 1-channel u16 of the image's size; labels are 0..count-1, each one connected
  int count = 0;
};

// Deterministic SLIC on a photo (grey or colour, any sample type). Throws Error(usage) for an empty
// image or M < 1, Error(cancelled) when job.stop is triggered (checked every iteration).
Superpixels slic(const Image& image, const SlicOptions& options = {}, const JobControl& job = {});

}  // namespace retarget
