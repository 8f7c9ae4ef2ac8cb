// Photo input/output: JPEG, PNG, TIFF and WebP through their reference libraries, keeping the ICC
// profile and the EXIF block so that an exported photo looks and reads like the one that came in.
//
//   retarget::Photo p = retarget::load_photo("in.jpg");
//   retarget::save_photo("out.jpg", p);   // ICC + EXIF carried, orientation reset to 1
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "retarget/image.hpp"

namespace retarget {

enum class FileFormat { jpeg, png, tiff, webp };

struct Photo {
  Image pixels;                         // u8 or u16; 1 (grey), 2 (grey+alpha), 3 (RGB) or 4 (RGBA) channels
  std::vector<std::uint8_t> icc;        // embedded ICC profile, empty when none (then sRGB is assumed)
  std::vector<std::uint8_t> exif;       // raw EXIF block ("Exif\0\0" + TIFF header...), empty when none
  FileFormat format = FileFormat::png;  // the format it was read from
};

struct LoadOptions {
  std::uint64_t max_pixels = 200'000'000;  // declared width*height above this is refused before allocating
  bool apply_orientation = true;           // rotate/flip by the EXIF orientation tag, then record it as 1
};

struct SaveOptions {
  int jpeg_quality = 95;   // 1..100; also used for lossy WebP (100 = lossless WebP)
  bool overwrite = false;  // replace an existing file at the destination
};

// Sniffs the format from the file's first bytes (not its name). Throws Error(bad_input) when the
// file is missing, empty or none of the four formats.
FileFormat detect_format(const std::filesystem::path& path);

// Picks the output format from the extension (.jpg/.jpeg, .png, .tif/.tiff, .webp, any case).
// Throws Error(usage) for any other extension.
FileFormat format_from_extension(const std::filesystem::path& path);

// Reads a photo. Throws Error(bad_input) for missing, truncated, corrupt or unsupported files and
// for declared sizes above options.max_pixels (checked before any pixel buffer is allocated).
Photo load_photo(const std::filesystem::path& path, const LoadOptions& options = {});

// The same for a file already in memory (its bytes are released before the orientation is
// applied); `name` stands for the file in error messages.
Photo decode_photo(std::vector<std::uint8_t> file, const std::string& name, const LoadOptions& options = {});

// Writes a photo in the format of the path's extension, carrying photo.icc and photo.exif over
// (EXIF orientation set to 1 and pixel dimensions updated to the image's). Converts what the
// format cannot hold: 16-bit to 8-bit for JPEG and WebP, alpha dropped for JPEG. The file is written
// to a temporary sibling and renamed into place, so a failed save never leaves a partial file.
// Throws Error(io) if the destination exists and !options.overwrite, or if writing fails;
// Error(usage) for an unknown extension or a quality outside 1..100.
void save_photo(const std::filesystem::path& path, const Photo& photo, const SaveOptions& options = {});

// The photo of a result computed from `source` (the CLI's output, the editor's export): `pixels`
// with the source's ICC profile, EXIF block and format. The EXIF block is carried as loaded (its
// orientation already applied and recorded as 1); save_photo sets its pixel dimensions to the
// result's.
Photo result_photo(const Photo& source, Image pixels);

// Writes a plain 8- or 16-bit PNG with no metadata (masks, maps, dumps), atomically, replacing
// any existing file. Float images are clamped to [0,1] and stored as 8-bit.
void save_png(const std::filesystem::path& path, const Image& image);

// Reads a PNG/JPEG/TIFF/WebP as a single-channel 8-bit map (colour is averaged, alpha ignored):
// significance maps and user masks. Orientation is not applied (maps are in pixel coordinates).
Image load_map(const std::filesystem::path& path, const LoadOptions& options = {});
// The same for a file already in memory.
Image decode_map(std::vector<std::uint8_t> file, const std::string& name, const LoadOptions& options = {});

std::string to_string(FileFormat format);

}  // namespace retarget
