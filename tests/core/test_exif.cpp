// EXIF edits on raw blocks: reading the orientation and preparing a block for output
// (orientation 1, pixel dimensions updated, everything else kept). Blocks are built and read back
// with libexif directly, as an oracle independent of the engine's code.
#include <gtest/gtest.h>
#include <libexif/exif-data.h>
#include <libexif/exif-utils.h>

#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "io_fixtures.hpp"
#include "retarget/exif.hpp"

using Bytes = std::vector<std::uint8_t>;

namespace {

// Builds a block entry by entry; `order` lets tests cover both byte orders.
class BlockBuilder {
 public:
  explicit BlockBuilder(ExifByteOrder order = EXIF_BYTE_ORDER_INTEL) : d_(exif_data_new()) {
    exif_data_set_byte_order(d_, order);
  }
  ~BlockBuilder() { exif_data_unref(d_); }
  BlockBuilder(const BlockBuilder&) = delete;
  BlockBuilder& operator=(const BlockBuilder&) = delete;

  BlockBuilder& entry(ExifIfd ifd, ExifTag tag, ExifFormat format, unsigned long n,
                      const std::function<void(unsigned char*, ExifByteOrder)>& fill) {
    put(d_, ifd, tag, format, n, fill);
    return *this;
  }
  BlockBuilder& ascii(ExifIfd ifd, ExifTag tag, const std::string& s) {
    return entry(ifd, tag, EXIF_FORMAT_ASCII, s.size() + 1,
                 [&](unsigned char* p, ExifByteOrder) { std::memcpy(p, s.c_str(), s.size() + 1); });
  }
  BlockBuilder& shrt(ExifIfd ifd, ExifTag tag, unsigned v) {
    return entry(ifd, tag, EXIF_FORMAT_SHORT, 1,
                 [&](unsigned char* p, ExifByteOrder o) { exif_set_short(p, o, static_cast<ExifShort>(v)); });
  }
  BlockBuilder& lng(ExifIfd ifd, ExifTag tag, std::uint32_t v) {
    return entry(ifd, tag, EXIF_FORMAT_LONG, 1,
                 [&](unsigned char* p, ExifByteOrder o) { exif_set_long(p, o, v); });
  }
  BlockBuilder& thumbnail(const Bytes& jpeg) {
    d_->data = static_cast<unsigned char*>(std::malloc(jpeg.size()));
    std::memcpy(d_->data, jpeg.data(), jpeg.size());
    d_->size = static_cast<unsigned>(jpeg.size());
    return *this;
  }
  Bytes save() const {
    unsigned char* buf = nullptr;
    unsigned int size = 0;
    exif_data_save_data(d_, &buf, &size);
    Bytes out(buf, buf + size);
    std::free(buf);
    return out;
  }

 private:
  ExifData* d_;
};

class Reader {
 public:
  explicit Reader(const Bytes& blob) : d_(exif_data_new()) {
    exif_data_unset_option(d_, EXIF_DATA_OPTION_FOLLOW_SPECIFICATION);
    exif_data_unset_option(d_, EXIF_DATA_OPTION_IGNORE_UNKNOWN_TAGS);
    if (!blob.empty()) exif_data_load_data(d_, blob.data(), static_cast<unsigned>(blob.size()));
  }
  ~Reader() { exif_data_unref(d_); }
  Reader(const Reader&) = delete;
  Reader& operator=(const Reader&) = delete;

  const ExifEntry* get(ExifIfd ifd, ExifTag tag) const { return exif_content_get_entry(d_->ifd[ifd], tag); }
  std::string text(ExifIfd ifd, ExifTag tag) const {
    const ExifEntry* e = get(ifd, tag);
    return e && e->data ? std::string(reinterpret_cast<const char*>(e->data)) : "<missing>";
  }
  std::optional<std::uint32_t> integer(ExifIfd ifd, ExifTag tag) const {
    const ExifEntry* e = get(ifd, tag);
    if (!e || !e->data) return std::nullopt;
    if (e->format == EXIF_FORMAT_SHORT) return exif_get_short(e->data, order());
    if (e->format == EXIF_FORMAT_LONG) return exif_get_long(e->data, order());
    return std::nullopt;
  }
  ExifByteOrder order() const { return exif_data_get_byte_order(d_); }
  unsigned thumbnail_size() const { return d_->size; }

 private:
  ExifData* d_;
};

Bytes camera_block(int orientation, ExifByteOrder order = EXIF_BYTE_ORDER_INTEL) {
  BlockBuilder b(order);
  b.ascii(EXIF_IFD_0, EXIF_TAG_MAKE, "RetargetCam")
      .shrt(EXIF_IFD_0, EXIF_TAG_ORIENTATION, static_cast<unsigned>(orientation))
      .ascii(EXIF_IFD_EXIF, EXIF_TAG_DATE_TIME_ORIGINAL, "2024:05:06 07:08:09");
  return b.save();
}

}  // namespace

TEST(Exif, OrientationReadsEveryValueInBothByteOrders) {
  for (ExifByteOrder order : {EXIF_BYTE_ORDER_INTEL, EXIF_BYTE_ORDER_MOTOROLA})
    for (int o = 1; o <= 8; ++o) EXPECT_EQ(retarget::exif_orientation(camera_block(o, order)), o) << o;
}

TEST(Exif, OrientationIsOneWhenAbsentInvalidOrUnreadable) {
  EXPECT_EQ(retarget::exif_orientation({}), 1);
  EXPECT_EQ(retarget::exif_orientation(Bytes(100, 0xAB)), 1);
  const Bytes prefix_only = {'E', 'x', 'i', 'f', 0, 0, 'I', 'I', 42, 0};
  EXPECT_EQ(retarget::exif_orientation(prefix_only), 1);
  EXPECT_EQ(retarget::exif_orientation(camera_block(0)), 1);
  EXPECT_EQ(retarget::exif_orientation(camera_block(9)), 1);
  BlockBuilder no_tag;
  no_tag.ascii(EXIF_IFD_0, EXIF_TAG_MAKE, "X");
  EXPECT_EQ(retarget::exif_orientation(no_tag.save()), 1);
  BlockBuilder wrong_type;  // a LONG orientation is not what the standard says; do not guess
  wrong_type.lng(EXIF_IFD_0, EXIF_TAG_ORIENTATION, 6);
  EXPECT_EQ(retarget::exif_orientation(wrong_type.save()), 1);
}

TEST(Exif, OrientationAlsoReadsABareTiffBlock) {
  const Bytes block = camera_block(8);
  const Bytes bare(block.begin() + 6, block.end());  // what PNG's eXIf chunk holds
  EXPECT_EQ(retarget::exif_orientation(bare), 8);
}

TEST(Exif, ForOutputResetsOrientationUpdatesDimensionsAndKeepsTheRest) {
  const Bytes thumb = {0xFF, 0xD8, 0xFF, 0xDB, 1, 2, 3, 4, 5, 0xFF, 0xD9};
  BlockBuilder b(EXIF_BYTE_ORDER_MOTOROLA);
  b.ascii(EXIF_IFD_0, EXIF_TAG_MAKE, "RetargetCam")
      .ascii(EXIF_IFD_0, EXIF_TAG_MODEL, "RS-1")
      .shrt(EXIF_IFD_0, EXIF_TAG_ORIENTATION, 6)
      .ascii(EXIF_IFD_EXIF, EXIF_TAG_DATE_TIME_ORIGINAL, "2024:05:06 07:08:09")
      .lng(EXIF_IFD_EXIF, EXIF_TAG_PIXEL_X_DIMENSION, 6000)
      .lng(EXIF_IFD_EXIF, EXIF_TAG_PIXEL_Y_DIMENSION, 4000)
      .ascii(EXIF_IFD_GPS, static_cast<ExifTag>(EXIF_TAG_GPS_LATITUDE_REF), "N")
      .entry(EXIF_IFD_0, static_cast<ExifTag>(0xC0DE), EXIF_FORMAT_BYTE, 3,
             [](unsigned char* p, ExifByteOrder) { p[0] = 7, p[1] = 8, p[2] = 9; })
      .thumbnail(thumb);
  const Bytes in = b.save();
  const Bytes out = retarget::exif_for_output(in, 640, 480);
  ASSERT_GE(out.size(), 6u);
  EXPECT_EQ(0, std::memcmp(out.data(), "Exif\0\0", 6));
  const Reader r(out);
  EXPECT_EQ(r.order(), EXIF_BYTE_ORDER_MOTOROLA);
  EXPECT_EQ(r.integer(EXIF_IFD_0, EXIF_TAG_ORIENTATION), 1u);
  EXPECT_EQ(r.integer(EXIF_IFD_EXIF, EXIF_TAG_PIXEL_X_DIMENSION), 640u);
  EXPECT_EQ(r.integer(EXIF_IFD_EXIF, EXIF_TAG_PIXEL_Y_DIMENSION), 480u);
  EXPECT_EQ(r.text(EXIF_IFD_0, EXIF_TAG_MAKE), "RetargetCam");
  EXPECT_EQ(r.text(EXIF_IFD_0, EXIF_TAG_MODEL), "RS-1");
  EXPECT_EQ(r.text(EXIF_IFD_EXIF, EXIF_TAG_DATE_TIME_ORIGINAL), "2024:05:06 07:08:09");
  EXPECT_EQ(r.text(EXIF_IFD_GPS, static_cast<ExifTag>(EXIF_TAG_GPS_LATITUDE_REF)), "N");
  const ExifEntry* unknown = r.get(EXIF_IFD_0, static_cast<ExifTag>(0xC0DE));
  ASSERT_NE(unknown, nullptr) << "tags libexif does not know are kept";
  EXPECT_EQ(unknown->data[2], 9);
  EXPECT_EQ(r.thumbnail_size(), thumb.size());
  EXPECT_EQ(retarget::exif_orientation(out), 1);
}

TEST(Exif, ForOutputWidensShortDimensionsThatNoLongerFit) {
  BlockBuilder b;
  b.shrt(EXIF_IFD_EXIF, EXIF_TAG_PIXEL_X_DIMENSION, 100).shrt(EXIF_IFD_EXIF, EXIF_TAG_PIXEL_Y_DIMENSION, 50);
  const Reader r(retarget::exif_for_output(b.save(), 70000, 300));
  ASSERT_NE(r.get(EXIF_IFD_EXIF, EXIF_TAG_PIXEL_X_DIMENSION), nullptr);
  EXPECT_EQ(r.get(EXIF_IFD_EXIF, EXIF_TAG_PIXEL_X_DIMENSION)->format, EXIF_FORMAT_LONG);
  EXPECT_EQ(r.integer(EXIF_IFD_EXIF, EXIF_TAG_PIXEL_X_DIMENSION), 70000u);
  EXPECT_EQ(r.get(EXIF_IFD_EXIF, EXIF_TAG_PIXEL_Y_DIMENSION)->format, EXIF_FORMAT_SHORT);
  EXPECT_EQ(r.integer(EXIF_IFD_EXIF, EXIF_TAG_PIXEL_Y_DIMENSION), 300u);
}

TEST(Exif, ForOutputUpdatesOnlyTagsThatArePresent) {
  const Reader r(retarget::exif_for_output(camera_block(3), 640, 480));
  EXPECT_EQ(r.integer(EXIF_IFD_0, EXIF_TAG_ORIENTATION), 1u);
  EXPECT_EQ(r.get(EXIF_IFD_EXIF, EXIF_TAG_PIXEL_X_DIMENSION), nullptr);
  EXPECT_EQ(r.get(EXIF_IFD_EXIF, EXIF_TAG_PIXEL_Y_DIMENSION), nullptr);
  BlockBuilder no_orientation;
  no_orientation.ascii(EXIF_IFD_0, EXIF_TAG_MAKE, "X");
  const Reader r2(retarget::exif_for_output(no_orientation.save(), 10, 10));
  EXPECT_EQ(r2.get(EXIF_IFD_0, EXIF_TAG_ORIENTATION), nullptr);
  EXPECT_EQ(r2.text(EXIF_IFD_0, EXIF_TAG_MAKE), "X");
}

TEST(Exif, ForOutputReturnsEmptyForEmptyOrUnparsableBlocks) {
  EXPECT_TRUE(retarget::exif_for_output({}, 10, 10).empty());
  EXPECT_TRUE(retarget::exif_for_output(Bytes(64, 0x42), 10, 10).empty());
  Bytes bogus = camera_block(1);
  bogus[6] = 'X';  // neither "II" nor "MM": no byte order, nothing can be read
  EXPECT_TRUE(retarget::exif_for_output(bogus, 10, 10).empty());
}
