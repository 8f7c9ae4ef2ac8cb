// Fuzz target: the editor's session sidecar. A malformed file must end in retarget::Error; one
// that parses must write back to JSON that parses to the same session.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <string_view>

#include "retarget/error.hpp"
#include "retarget/session.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  retarget::Session session;
  try {
    session = retarget::session_from_json(std::string_view(reinterpret_cast<const char*>(data), size));
  } catch (const retarget::Error&) {
    return 0;
  }
  const std::string written = retarget::session_to_json(session);
  if (retarget::session_to_json(retarget::session_from_json(written)) != written) std::abort();
  return 0;
}
