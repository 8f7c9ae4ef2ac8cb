// TIFF I/O: layouts our writer never produces (strips, tiles, planes, big-endian, palettes, low
// bit depths, premultiplied alpha, CMYK), written byte by byte.
#include <gtest/gtest.h>

#include "io_fixtures.hpp"

namespace {

// A classic, uncompressed TIFF written byte by byte, so the reader meets strips and tiles,
// separate planes, big-endian samples, palettes and the rest without going through libtiff.
struct TiffSpec {
  int width = 0, height = 0, spp = 1, bps = 8, photometric = 1;
  bool separate = false;
  int tile = 0;  // tile side (a multiple of 16); 0 for strips
  int rows_per_strip = 4;
  bool big_endian = false;
  std::vector<std::uint16_t> colormap;  // 3 * 2^bps entries (R..., G..., B...)
  std::vector<std::uint16_t> extra;     // ExtraSamples values
  Bytes icc;
};

Bytes make_tiff(const TiffSpec& t, const std::function<unsigned(int x, int y, int s)>& value) {
  const bool be = t.big_endian;
  Bytes f = be ? Bytes{'M', 'M', 0, 42, 0, 0, 0, 0} : Bytes{'I', 'I', 42, 0, 0, 0, 0, 0};
  const auto put = [&](Bytes& b, std::uint64_t v, int n) {
    for (int i = 0; i < n; ++i) b.push_back(static_cast<std::uint8_t>(v >> (8 * (be ? n - 1 - i : i))));
  };
  const auto set = [&](std::size_t at, std::uint64_t v, int n) {
    for (int i = 0; i < n; ++i) f[at + i] = static_cast<std::uint8_t>(v >> (8 * (be ? n - 1 - i : i)));
  };
  // Pixel blocks: each row of a block packs its samples MSB first and ends on a byte boundary.
  const int bw = t.tile ? t.tile : t.width, bh = t.tile ? t.tile : t.rows_per_strip;
  const int planes = t.separate ? t.spp : 1, per_block = t.separate ? 1 : t.spp;
  std::vector<std::uint32_t> offsets, counts;
  for (int p = 0; p < planes; ++p)
    for (int by = 0; by < t.height; by += bh)
      for (int bx = 0; bx < t.width; bx += bw) {
        offsets.push_back(static_cast<std::uint32_t>(f.size()));
        const int rows = t.tile ? bh : std::min(bh, t.height - by);
        for (int r = 0; r < rows; ++r) {
          unsigned acc = 0, bits = 0;
          for (int x = bx; x < bx + bw; ++x)
            for (int k = 0; k < per_block; ++k) {
              const int s = t.separate ? p : k;
              const bool inside = x < t.width && by + r < t.height;
              const unsigned v = inside ? value(x, by + r, s) : 0;
              if (t.bps == 16) {
                put(f, v, 2);
              } else if (t.bps == 8) {
                f.push_back(static_cast<std::uint8_t>(v));
              } else {
                acc = (acc << t.bps) | v, bits += static_cast<unsigned>(t.bps);
                if (bits == 8) f.push_back(static_cast<std::uint8_t>(acc)), acc = bits = 0;
              }
            }
          if (bits) f.push_back(static_cast<std::uint8_t>(acc << (8 - bits)));
        }
        counts.push_back(static_cast<std::uint32_t>(f.size() - offsets.back()));
      }
  if (f.size() % 2) f.push_back(0);
  // The directory, entries sorted by tag; values over 4 bytes go after it.
  struct Entry {
    std::uint16_t tag, type;
    std::vector<std::uint32_t> values;
    Bytes raw;  // for UNDEFINED
  };
  const std::uint16_t SHORT = 3, LONG = 4, UNDEF = 7;
  std::vector<Entry> e = {
      {256, LONG, {static_cast<std::uint32_t>(t.width)}, {}},
      {257, LONG, {static_cast<std::uint32_t>(t.height)}, {}},
      {258, SHORT, std::vector<std::uint32_t>(static_cast<std::size_t>(t.spp), t.bps), {}},
      {259, SHORT, {1}, {}},
      {262, SHORT, {static_cast<std::uint32_t>(t.photometric)}, {}},
      {277, SHORT, {static_cast<std::uint32_t>(t.spp)}, {}},
      {284, SHORT, {t.separate ? 2u : 1u}, {}}};
  if (t.tile) {
    e.push_back({322, LONG, {static_cast<std::uint32_t>(t.tile)}, {}});
    e.push_back({323, LONG, {static_cast<std::uint32_t>(t.tile)}, {}});
    e.push_back({324, LONG, offsets, {}});
    e.push_back({325, LONG, counts, {}});
  } else {
    e.push_back({273, LONG, offsets, {}});
    e.push_back({278, LONG, {static_cast<std::uint32_t>(t.rows_per_strip)}, {}});
    e.push_back({279, LONG, counts, {}});
  }
  if (!t.colormap.empty()) e.push_back({320, SHORT, {t.colormap.begin(), t.colormap.end()}, {}});
  if (!t.extra.empty()) e.push_back({338, SHORT, {t.extra.begin(), t.extra.end()}, {}});
  if (!t.icc.empty()) e.push_back({34675, UNDEF, {}, t.icc});
  std::sort(e.begin(), e.end(), [](const Entry& a, const Entry& b) { return a.tag < b.tag; });
  const std::size_t ifd = f.size();
  set(4, ifd, 4);
  put(f, e.size(), 2);
  std::vector<std::pair<std::size_t, const Entry*>> later;
  for (const Entry& en : e) {
    put(f, en.tag, 2), put(f, en.type, 2);
    const std::size_t n = en.type == UNDEF ? en.raw.size() : en.values.size();
    put(f, n, 4);
    const std::size_t bytes = n * (en.type == SHORT ? 2 : en.type == LONG ? 4 : 1);
    if (bytes <= 4) {
      std::size_t used = 0;
      for (std::uint32_t v : en.values) put(f, v, en.type == SHORT ? 2 : 4), used += en.type == SHORT ? 2 : 4;
      for (std::uint8_t b : en.raw) f.push_back(b), ++used;
      for (; used < 4; ++used) f.push_back(0);
    } else {
      later.push_back({f.size(), &en});
      put(f, 0, 4);
    }
  }
  put(f, 0, 4);  // no next directory
  for (const auto& [slot, en] : later) {
    set(slot, f.size(), 4);
    for (std::uint32_t v : en->values) put(f, v, en->type == SHORT ? 2 : 4);
    f.insert(f.end(), en->raw.begin(), en->raw.end());
    if (f.size() % 2) f.push_back(0);
  }
  return f;
}

unsigned chart(int x, int y, int s) {
  return static_cast<unsigned>((x * 7 + y * 13 + s * 61) % 256);
}

}  // namespace

TEST(IoTiffLayouts, StripsTilesAndPlanesGiveTheSamePixels) {
  TempDir dir;
  Image expected(37, 21, 3, SampleType::u8);
  for (int y = 0; y < 21; ++y)
    for (int x = 0; x < 37; ++x)
      for (int c = 0; c < 3; ++c)
        expected.row<std::uint8_t>(y)[x * 3 + c] = static_cast<std::uint8_t>(chart(x, y, c));
  for (bool separate : {false, true})
    for (int tile : {0, 16})
      for (bool be : {false, true}) {
        SCOPED_TRACE(std::string(separate ? "separate" : "contiguous") + (tile ? " tiles" : " strips") +
                     (be ? " big-endian" : " little-endian"));
        TiffSpec t;
        t.width = 37, t.height = 21, t.spp = 3, t.photometric = 2, t.separate = separate, t.tile = tile;
        t.big_endian = be;
        write_bytes(dir / "l.tif", make_tiff(t, chart));
        EXPECT_TRUE(identical(retarget::load_photo(dir / "l.tif").pixels, expected));
      }
}

TEST(IoTiffLayouts, SixteenBitBigEndianAndSeparateAlpha) {
  TempDir dir;
  TiffSpec t;
  t.width = 19, t.height = 9, t.spp = 4, t.bps = 16, t.photometric = 2, t.separate = true,
  t.big_endian = true;
  t.extra = {2};  // unassociated alpha
  const auto v = [](int x, int y, int s) {
    return static_cast<unsigned>(x * 3001 + y * 517 + s * 9999) % 65536;
  };
  write_bytes(dir / "w.tif", make_tiff(t, v));
  const Photo p = retarget::load_photo(dir / "w.tif");
  ASSERT_EQ(p.pixels.channels(), 4);
  ASSERT_EQ(p.pixels.type(), SampleType::u16);
  for (int y = 0; y < 9; ++y)
    for (int x = 0; x < 19; ++x)
      for (int c = 0; c < 4; ++c)
        ASSERT_EQ(sample(p.pixels, x, y, c), v(x, y, c)) << x << "," << y << "," << c;
}

TEST(IoTiffLayouts, GreyPaletteAndLowBitDepths) {
  TempDir dir;
  // Min-is-white: 0 is white.
  TiffSpec w;
  w.width = 10, w.height = 5, w.photometric = 0;
  write_bytes(dir / "w.tif", make_tiff(w, chart));
  const Photo white = retarget::load_photo(dir / "w.tif");
  ASSERT_EQ(white.pixels.channels(), 1);
  EXPECT_EQ(sample(white.pixels, 3, 2, 0), 255 - chart(3, 2, 0));
  // 1-bit min-is-black: 0 and 255.
  TiffSpec bilevel;
  bilevel.width = 21, bilevel.height = 3, bilevel.bps = 1;
  const auto checker = [](int x, int y, int) { return static_cast<unsigned>((x + y) % 2); };
  write_bytes(dir / "b.tif", make_tiff(bilevel, checker));
  const Photo b = retarget::load_photo(dir / "b.tif");
  for (int x = 0; x < 21; ++x) EXPECT_EQ(sample(b.pixels, x, 1, 0), (x + 1) % 2 ? 255 : 0) << x;
  // 8-bit palette with a 16-bit colour map, and 4-bit with an 8-bit-style map.
  for (int bps : {8, 4}) {
    TiffSpec pal;
    pal.width = 12, pal.height = 4, pal.bps = bps, pal.photometric = 3;
    const unsigned n = 1u << bps;
    pal.colormap.resize(3 * n);
    const auto colour = [&](unsigned i, int c) {
      return static_cast<unsigned>((i * 37 + static_cast<unsigned>(c) * 90) % 256);
    };
    for (unsigned i = 0; i < n; ++i)
      for (int c = 0; c < 3; ++c)
        pal.colormap[c * n + i] = static_cast<std::uint16_t>(colour(i, c) * (bps == 8 ? 257 : 1));
    const auto index = [&](int x, int y, int) { return static_cast<unsigned>(x * 5 + y) % n; };
    write_bytes(dir / "p.tif", make_tiff(pal, index));
    const Photo p = retarget::load_photo(dir / "p.tif");
    ASSERT_EQ(p.pixels.channels(), 3) << bps;
    for (int c = 0; c < 3; ++c) EXPECT_EQ(sample(p.pixels, 7, 3, c), colour(index(7, 3, 0), c)) << bps;
  }
}

TEST(IoTiffLayouts, PremultipliedAlphaAndCmykViaTheRgbaReader) {
  TempDir dir;
  TiffSpec assoc;
  assoc.width = 4, assoc.height = 1, assoc.spp = 4, assoc.photometric = 2, assoc.extra = {1};
  const unsigned alpha[4] = {255, 128, 64, 0};
  write_bytes(dir / "a.tif", make_tiff(assoc, [&](int x, int, int s) {
                return s == 3 ? alpha[x] : 200 * alpha[x] / 255;  // colour 200, premultiplied
              }));
  const Photo a = retarget::load_photo(dir / "a.tif");
  ASSERT_EQ(a.pixels.channels(), 4);
  for (int x = 0; x < 3; ++x) EXPECT_NEAR(sample(a.pixels, x, 0, 0), 200, 4) << x;
  EXPECT_EQ(sample(a.pixels, 2, 0, 3), 64);

  TiffSpec cmyk;
  cmyk.width = 3, cmyk.height = 2, cmyk.spp = 4, cmyk.photometric = 5;
  cmyk.icc = Bytes(132, 0);
  std::memcpy(cmyk.icc.data() + 16, "CMYK", 4);
  const unsigned ink[3][4] = {{255, 0, 0, 0}, {0, 0, 0, 255}, {0, 128, 0, 0}};
  write_bytes(dir / "c.tif", make_tiff(cmyk, [&](int x, int, int s) { return ink[x][s]; }));
  const Photo c = retarget::load_photo(dir / "c.tif");
  ASSERT_EQ(c.pixels.channels(), 3);
  EXPECT_NEAR(sample(c.pixels, 0, 1, 0), 0, 1);  // cyan
  EXPECT_NEAR(sample(c.pixels, 0, 1, 1), 255, 1);
  EXPECT_NEAR(sample(c.pixels, 1, 1, 1), 0, 1);    // black
  EXPECT_NEAR(sample(c.pixels, 2, 1, 1), 127, 1);  // half magenta
  EXPECT_TRUE(c.icc.empty()) << "a CMYK profile does not describe the RGB pixels";
}
