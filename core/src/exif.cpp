// EXIF edits through libexif: reading the orientation, preparing a block for output, and the
// format-neutral tag list that io_tiff.cpp uses to carry EXIF through TIFF tags.
//
// Blocks are parsed with libexif's "fix to the specification" and "ignore unknown tags" options
// off and "don't change maker note" on: we want the block we write to be the one that came in,
// with only the tags we mean to change changed. (libexif still re-serializes the block, so maker
// notes whose internal offsets are relative to the start of the TIFF header may not survive a
// re-save intact; that is a limit of every EXIF rewriter that is not maker-note aware.)
#include "retarget/exif.hpp"

#include <libexif/exif-data.h>
#include <libexif/exif-utils.h>

#include <algorithm>
#include <climits>
#include <cmath>
#include <cstring>
#include <memory>

#include "io_codecs.hpp"

namespace retarget {
namespace {

// One ExifMem per parsed block, so that we may (re)allocate entry data with the allocator that
// libexif will later free it with.
struct ExifBlock {
  ExifMem* mem = nullptr;
  ExifData* data = nullptr;

  ExifBlock() : mem(exif_mem_new_default()) {
    if (mem) data = exif_data_new_mem(mem);
    if (data) {
      exif_data_unset_option(data, EXIF_DATA_OPTION_IGNORE_UNKNOWN_TAGS);
      exif_data_unset_option(data, EXIF_DATA_OPTION_FOLLOW_SPECIFICATION);
      exif_data_set_option(data, EXIF_DATA_OPTION_DONT_CHANGE_MAKER_NOTE);
    }
  }
  ExifBlock(const ExifBlock&) = delete;
  ExifBlock& operator=(const ExifBlock&) = delete;
  ~ExifBlock() {
    if (data) exif_data_unref(data);
    if (mem) exif_mem_unref(mem);
  }
  explicit operator bool() const { return data != nullptr; }
  ExifByteOrder order() const { return exif_data_get_byte_order(data); }

  std::vector<std::uint8_t> save() const {
    unsigned char* buf = nullptr;
    unsigned int size = 0;
    exif_data_save_data(data, &buf, &size);
    std::vector<std::uint8_t> out;
    if (buf && size > 0) out.assign(buf, buf + size);
    if (buf) exif_mem_free(mem, buf);
    return out;
  }
};

// Parses a block (prefixed, or bare TIFF bytes for robustness). Returns false when libexif
// found no entry at all, which is what an unparsable block looks like through its API.
bool parse(ExifBlock& block, const std::vector<std::uint8_t>& exif) {
  if (!block || exif.size() < 14 || exif.size() > UINT_MAX) return false;
  const std::vector<std::uint8_t> prefixed = detail::exif_with_prefix(exif);
  exif_data_load_data(block.data, prefixed.data(), static_cast<unsigned int>(prefixed.size()));
  for (int i = 0; i < EXIF_IFD_COUNT; ++i)
    if (block.data->ifd[i] && block.data->ifd[i]->count > 0) return true;
  return false;
}

// Sets an unsigned integer tag where present, widening SHORT to LONG when the value needs it.
void update_integer(ExifBlock& block, ExifIfd ifd, ExifTag tag, std::uint32_t value) {
  ExifEntry* e = exif_content_get_entry(block.data->ifd[ifd], tag);
  if (!e || !e->data) return;
  if (e->format == EXIF_FORMAT_SHORT && value <= 0xffff && e->size >= 2) {
    exif_set_short(e->data, block.order(), static_cast<ExifShort>(value));
    e->components = 1;
    return;
  }
  if (e->format != EXIF_FORMAT_LONG || e->size < 4) {
    auto* p = static_cast<unsigned char*>(exif_mem_realloc(block.mem, e->data, 4));
    if (!p) return;
    e->data = p;
    e->size = 4;
    e->format = EXIF_FORMAT_LONG;
  }
  e->components = 1;
  exif_set_long(e->data, block.order(), value);
}

// The closest fraction to v with 32-bit terms (continued fractions), so that values that went
// through libtiff's float/double rationals come back as 1/125 rather than 8000000/1000000000.
ExifRational to_rational(double v) {
  if (!(v > 0) || !std::isfinite(v)) return {0, 1};
  if (v >= 4294967295.0) return {4294967295u, 1};
  std::uint64_t h0 = 0, h1 = 1, k0 = 1, k1 = 0;
  double x = v;
  for (int i = 0; i < 40; ++i) {
    const double a = std::floor(x);
    const auto ai = static_cast<std::uint64_t>(a);
    const std::uint64_t h2 = ai * h1 + h0, k2 = ai * k1 + k0;
    if (h2 > 0xffffffffu || k2 > 0xffffffffu) break;
    h0 = h1, h1 = h2, k0 = k1, k1 = k2;
    if (std::fabs(v - static_cast<double>(h1) / static_cast<double>(k1)) <= v * 1e-7) break;
    const double frac = x - a;
    if (frac < 1e-12) break;
    x = 1.0 / frac;
  }
  if (k1 == 0) return {static_cast<ExifLong>(h1), 1};
  return {static_cast<ExifLong>(h1), static_cast<ExifLong>(k1)};
}

ExifSRational to_srational(double v) {
  if (!std::isfinite(v)) return {0, 1};
  const double m = std::min(std::fabs(v), 2147483647.0);
  ExifRational r = to_rational(m);
  while (r.numerator > 0x7fffffffu || r.denominator > 0x7fffffffu) {
    r.numerator /= 2;
    r.denominator = std::max<ExifLong>(1, r.denominator / 2);
  }
  const auto num = static_cast<ExifSLong>(r.numerator);
  return {v < 0 ? -num : num, static_cast<ExifSLong>(r.denominator)};
}

}  // namespace

int exif_orientation(const std::vector<std::uint8_t>& exif) {
  ExifBlock block;
  if (!parse(block, exif)) return 1;
  ExifEntry* e = exif_content_get_entry(block.data->ifd[EXIF_IFD_0], EXIF_TAG_ORIENTATION);
  if (!e || !e->data || e->format != EXIF_FORMAT_SHORT || e->size < 2) return 1;
  const int v = exif_get_short(e->data, block.order());
  return v >= 1 && v <= 8 ? v : 1;
}

std::vector<std::uint8_t> exif_for_output(const std::vector<std::uint8_t>& exif, int width, int height) {
  ExifBlock block;
  if (!parse(block, exif)) return {};
  update_integer(block, EXIF_IFD_0, EXIF_TAG_ORIENTATION, 1);
  if (width > 0 && height > 0) {
    update_integer(block, EXIF_IFD_EXIF, EXIF_TAG_PIXEL_X_DIMENSION, static_cast<std::uint32_t>(width));
    update_integer(block, EXIF_IFD_EXIF, EXIF_TAG_PIXEL_Y_DIMENSION, static_cast<std::uint32_t>(height));
  }
  return block.save();
}

namespace detail {

Bytes exif_without_thumbnail(const Bytes& exif) {
  ExifBlock block;
  if (!parse(block, exif)) return {};
  if (block.data->data) {
    exif_mem_free(block.mem, block.data->data);
    block.data->data = nullptr;
    block.data->size = 0;
  }
  ExifContent* ifd1 = block.data->ifd[EXIF_IFD_1];
  while (ifd1->count > 0) {
    const unsigned int before = ifd1->count;
    exif_content_remove_entry(ifd1, ifd1->entries[ifd1->count - 1]);
    if (ifd1->count == before) break;  // never spin on a library that refused
  }
  return block.save();
}

std::vector<ExifValue> exif_read_tags(const Bytes& exif) {
  std::vector<ExifValue> tags;
  ExifBlock block;
  if (!parse(block, exif)) return tags;
  const ExifByteOrder order = block.order();
  const std::pair<ExifIfd, ExifDir> dirs[] = {{EXIF_IFD_0, ExifDir::ifd0}, {EXIF_IFD_EXIF, ExifDir::exif}};
  for (const auto& [ifd, dir] : dirs) {
    ExifContent* c = block.data->ifd[ifd];
    for (unsigned int i = 0; i < c->count; ++i) {
      const ExifEntry* e = c->entries[i];
      if (!e || !e->data) continue;
      ExifValue t;
      t.dir = dir;
      t.tag = static_cast<std::uint16_t>(e->tag);
      const std::size_t n = e->components;
      const auto need = [&](std::size_t each) { return n > 0 && e->size >= n * each; };
      switch (e->format) {
        case EXIF_FORMAT_ASCII:
          t.kind = ExifKind::ascii;
          t.text.assign(reinterpret_cast<const char*>(e->data),
                        strnlen(reinterpret_cast<const char*>(e->data), e->size));
          break;
        case EXIF_FORMAT_UNDEFINED:
          t.kind = ExifKind::undefined;
          t.text.assign(reinterpret_cast<const char*>(e->data), std::min<std::size_t>(e->size, n));
          break;
        case EXIF_FORMAT_SHORT:
          if (!need(2)) continue;
          t.kind = ExifKind::short_;
          for (std::size_t k = 0; k < n; ++k) t.numbers.push_back(exif_get_short(e->data + 2 * k, order));
          break;
        case EXIF_FORMAT_LONG:
          if (!need(4)) continue;
          t.kind = ExifKind::long_;
          for (std::size_t k = 0; k < n; ++k) t.numbers.push_back(exif_get_long(e->data + 4 * k, order));
          break;
        case EXIF_FORMAT_RATIONAL:
          if (!need(8)) continue;
          t.kind = ExifKind::rational;
          for (std::size_t k = 0; k < n; ++k) {
            const ExifRational r = exif_get_rational(e->data + 8 * k, order);
            t.numbers.push_back(r.denominator ? static_cast<double>(r.numerator) / r.denominator : 0.0);
          }
          break;
        case EXIF_FORMAT_SRATIONAL:
          if (!need(8)) continue;
          t.kind = ExifKind::srational;
          for (std::size_t k = 0; k < n; ++k) {
            const ExifSRational r = exif_get_srational(e->data + 8 * k, order);
            t.numbers.push_back(r.denominator ? static_cast<double>(r.numerator) / r.denominator : 0.0);
          }
          break;
        default: continue;  // BYTE, signed integers, floats: not carried by this list
      }
      tags.push_back(std::move(t));
    }
  }
  return tags;
}

Bytes exif_build(const std::vector<ExifValue>& tags) {
  if (tags.empty()) return {};
  ExifBlock block;
  if (!block) return {};
  exif_data_set_byte_order(block.data, EXIF_BYTE_ORDER_INTEL);
  const ExifByteOrder order = EXIF_BYTE_ORDER_INTEL;
  for (const ExifValue& t : tags) {
    ExifFormat format = EXIF_FORMAT_ASCII;
    std::size_t each = 1, count = 0;
    switch (t.kind) {
      case ExifKind::ascii: format = EXIF_FORMAT_ASCII, each = 1, count = t.text.size() + 1; break;
      case ExifKind::undefined: format = EXIF_FORMAT_UNDEFINED, each = 1, count = t.text.size(); break;
      case ExifKind::short_: format = EXIF_FORMAT_SHORT, each = 2, count = t.numbers.size(); break;
      case ExifKind::long_: format = EXIF_FORMAT_LONG, each = 4, count = t.numbers.size(); break;
      case ExifKind::rational: format = EXIF_FORMAT_RATIONAL, each = 8, count = t.numbers.size(); break;
      case ExifKind::srational: format = EXIF_FORMAT_SRATIONAL, each = 8, count = t.numbers.size(); break;
    }
    if (count == 0 || count > 65535) continue;
    ExifEntry* e = exif_entry_new_mem(block.mem);
    if (!e) continue;
    e->data = static_cast<unsigned char*>(exif_mem_alloc(block.mem, static_cast<ExifLong>(count * each)));
    if (!e->data) {
      exif_entry_unref(e);
      continue;
    }
    e->tag = static_cast<::ExifTag>(t.tag);
    e->format = format;
    e->components = count;
    e->size = static_cast<unsigned int>(count * each);
    if (t.kind == ExifKind::ascii || t.kind == ExifKind::undefined) {
      std::memcpy(e->data, t.text.c_str(), count);  // ascii: with its terminating NUL
    } else {
      for (std::size_t k = 0; k < count; ++k) {
        const double v = t.numbers[k];
        unsigned char* p = e->data + k * each;
        switch (t.kind) {
          case ExifKind::short_:
            exif_set_short(p, order, static_cast<ExifShort>(std::clamp(v, 0.0, 65535.0)));
            break;
          case ExifKind::long_:
            exif_set_long(p, order, static_cast<ExifLong>(std::clamp(v, 0.0, 4294967295.0)));
            break;
          case ExifKind::rational: exif_set_rational(p, order, to_rational(v)); break;
          case ExifKind::srational: exif_set_srational(p, order, to_srational(v)); break;
          case ExifKind::ascii:
          case ExifKind::undefined: break;
        }
      }
    }
    exif_content_add_entry(block.data->ifd[t.dir == ExifDir::ifd0 ? EXIF_IFD_0 : EXIF_IFD_EXIF], e);
    exif_entry_unref(e);
  }
  return block.save();
}

}  // namespace detail
}  // namespace retarget
