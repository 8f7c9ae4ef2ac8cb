// Objects of a later detector join the earlier ones: apart where they are apart, as part of an
// earlier object where they lie largely on it.
#include <gtest/gtest.h>

#include <cstdint>
#include <vector>

#include "object_labels.hpp"
#include "retarget/error.hpp"

using retarget::Image;
using retarget::SampleType;

namespace {

void fill_box(Image& labels, int x0, int y0, int x1, int y1, std::uint16_t label) {
  for (int y = y0; y < y1; ++y)
    for (int x = x0; x < x1; ++x) labels.row<std::uint16_t>(y)[x] = label;
}

int count_label(const Image& labels, std::uint16_t label) {
  int n = 0;
  for (int y = 0; y < labels.height(); ++y)
    for (int x = 0; x < labels.width(); ++x) n += labels.row<std::uint16_t>(y)[x] == label;
  return n;
}

}  // namespace

TEST(ObjectLabels, LaterObjectsJoinApartOrAsPartsOfEarlierOnes) {
  Image labels(100, 60, 1, SampleType::u16);
  std::vector<float> strength{0.9f, 0.8f};
  fill_box(labels, 10, 10, 40, 40, 1);  // a subject
  fill_box(labels, 60, 10, 70, 20, 2);  // a small object
  Image found(100, 60, 1, SampleType::u16);
  fill_box(found, 30, 20, 50, 30, 1);  // half on the subject: part of it
  fill_box(found, 80, 40, 90, 55, 2);  // on nothing: a new object
  fill_box(found, 62, 12, 68, 18, 3);  // wholly inside the small object: nothing new
  fill_box(found, 68, 10, 78, 20, 4);  // a fifth of it on the small object: still its own
  retarget::detail::join_objects(found, {0.5f, 0.4f, 0.3f, 0.2f}, labels, strength);
  EXPECT_EQ(count_label(labels, 1), 30 * 30 + 10 * 10) << "the subject grows by the part off it";
  EXPECT_EQ(count_label(labels, 2), 10 * 10);
  ASSERT_EQ(strength.size(), 4u);
  EXPECT_FLOAT_EQ(strength[2], 0.4f);
  EXPECT_EQ(count_label(labels, 3), 10 * 15);
  EXPECT_FLOAT_EQ(strength[3], 0.2f);
  EXPECT_EQ(count_label(labels, 4), 8 * 10) << "its pixels off the small object";
  EXPECT_EQ(labels.row<std::uint16_t>(25)[45], 1);

  Image wrong(10, 10, 1, SampleType::u8);
  EXPECT_THROW(retarget::detail::join_objects(wrong, {}, labels, strength), retarget::Error);
}

// With parts asked for, what joined an earlier object is also kept as a part of it, with its own
// pixels (also those it shares with the object) and strength; what stands apart is no part.
TEST(ObjectLabels, WhatJoinsAnObjectIsKeptAsAPartOfIt) {
  Image labels(100, 60, 1, SampleType::u16);
  std::vector<float> strength{0.9f};
  fill_box(labels, 10, 10, 60, 50, 1);  // a subject
  Image found(100, 60, 1, SampleType::u16);
  fill_box(found, 20, 20, 30, 30, 1);  // wholly on the subject
  fill_box(found, 55, 20, 65, 30, 2);  // half on it
  fill_box(found, 80, 20, 90, 30, 3);  // apart
  retarget::detail::ObjectParts parts;
  retarget::detail::join_objects(found, {0.5f, 0.4f, 0.3f}, labels, strength, &parts);
  ASSERT_EQ(parts.object, (std::vector<int>{1, 1}));
  EXPECT_EQ(parts.strength, (std::vector<float>{0.5f, 0.4f}));
  EXPECT_EQ(count_label(parts.labels, 1), 100);
  EXPECT_EQ(count_label(parts.labels, 2), 100) << "its pixels on the subject count too";
  EXPECT_EQ(count_label(parts.labels, 3), 0);
  EXPECT_EQ(strength.size(), 2u) << "the one apart is an object of its own";
  EXPECT_EQ(count_label(labels, 1), 50 * 40 + 5 * 10);
}

TEST(ObjectLabels, PartsInsideObjectsTakeTheirPixelsFromEarlierParts) {
  Image labels(100, 60, 1, SampleType::u16);
  fill_box(labels, 10, 10, 50, 50, 1);
  fill_box(labels, 60, 10, 90, 40, 2);
  retarget::detail::ObjectParts parts;
  parts.labels = Image(100, 60, 1, SampleType::u16);
  fill_box(parts.labels, 10, 10, 40, 40, 1);  // an earlier part of object 1
  parts.object = {1};
  parts.strength = {0.5f};
  Image found(100, 60, 1, SampleType::u16);
  fill_box(found, 20, 20, 30, 30, 1);  // inside that part: takes its pixels
  fill_box(found, 45, 20, 70, 30, 2);  // on both objects, more on object 2
  fill_box(found, 0, 55, 10, 60, 3);   // on no object: no part
  retarget::detail::add_parts(found, {0.4f, 0.3f, 0.2f}, labels, parts);
  ASSERT_EQ(parts.object, (std::vector<int>{1, 1, 2}));
  EXPECT_EQ(parts.strength, (std::vector<float>{0.5f, 0.4f, 0.3f}));
  EXPECT_EQ(count_label(parts.labels, 1), 30 * 30 - 10 * 10);
  EXPECT_EQ(count_label(parts.labels, 2), 10 * 10);
  EXPECT_EQ(count_label(parts.labels, 3), 25 * 10);
  EXPECT_EQ(count_label(parts.labels, 4), 0);
  EXPECT_THROW(retarget::detail::add_parts(Image(8, 8, 1, SampleType::u16), {0.1f}, labels, parts),
               retarget::Error);
}
