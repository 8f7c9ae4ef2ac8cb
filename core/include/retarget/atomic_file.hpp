// Atomic file replacement: the bytes go to a temporary sibling, are flushed to disk and renamed
// over the destination, so a reader sees the old file or the new one, never half of either.
//
//   retarget::write_file_atomically("plan.json", json_text, /*overwrite=*/true);
#pragma once

#include <filesystem>
#include <string_view>

namespace retarget {

// Writes `bytes` to `path` atomically: a uniquely named temporary file in the same directory is
// written, fsync'ed and renamed into place (the directory is fsync'ed too). On any failure the
// temporary is removed and nothing is left at `path` that was not there before. When `overwrite`
// is false an existing destination is refused, also if it appears while we write (the final
// rename will not replace it). A replaced file keeps its permission bits.
// Throws Error(io) with a one-line message naming the path, e.g.
// "out.jpg exists (use --overwrite to replace it)" or "out/x.png: cannot write (No space left on device)".
void write_file_atomically(const std::filesystem::path& path, std::string_view bytes, bool overwrite);

}  // namespace retarget
