// Fuzz target: mask and significance-map loading (any format, colour averaged, no orientation).
// A bad file must end in retarget::Error.
#include <cstddef>
#include <cstdint>
#include <vector>

#include "retarget/error.hpp"
#include "retarget/io.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  retarget::LoadOptions options;
  options.max_pixels = 1 << 22;
  try {
    (void)retarget::decode_map(std::vector<std::uint8_t>(data, data + size), "fuzz", options);
  } catch (const retarget::Error&) {
  }
  return 0;
}
