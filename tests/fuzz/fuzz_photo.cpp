// Fuzz target: photo decoding (JPEG, PNG, TIFF, WebP with their ICC and EXIF paths, the EXIF
// orientation) and the metadata a result carries out. A bad file must end in retarget::Error.
#include <cstddef>
#include <cstdint>
#include <vector>

#include "retarget/error.hpp"
#include "retarget/exif.hpp"
#include "retarget/io.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  retarget::LoadOptions options;
  options.max_pixels = 1 << 22;  // a declared size above this is refused before allocating
  try {
    const retarget::Photo photo =
        retarget::decode_photo(std::vector<std::uint8_t>(data, data + size), "fuzz", options);
    if (!photo.exif.empty()) {
      (void)retarget::exif_orientation(photo.exif);
      (void)retarget::exif_for_output(photo.exif, photo.pixels.width(), photo.pixels.height());
    }
  } catch (const retarget::Error&) {
  }
  return 0;
}
