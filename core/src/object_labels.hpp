// Private to core: how the objects of one detector join those of the detectors before it.
#pragma once

#include <vector>

#include "retarget/image.hpp"

namespace retarget::detail {

// The objects of a further detector (`found`: u16 labels 1..n, `found_strength` their n
// strengths) join those found so far (`labels`, u16 of the same size, and `strength`), with labels
// after theirs, where they are not one already. One that lies largely (more than a fifth of its
// pixels) on an earlier object is the same thing seen again (the stripes of a rider's suit, the
// spokes of a wheel, the rest of a half-found disc): it grows the earlier object it shares most
// pixels with instead. Kept apart, it would be moved rigidly while the rest of its object is
// squeezed, and the object would come out broken.
// With `parts`, such an object is also kept as a part of the object it joined, so that the plan
// can still keep it when that object is too large to keep.
struct ObjectParts {
  Image labels;                 // u16 of the labels' size: 0 = none, k = the k-th part; empty: none
  std::vector<int> object;      // per part: the label of the object it lies on
  std::vector<float> strength;  // per part: its strength as its detector gave it
};

void join_objects(const Image& found, const std::vector<float>& found_strength, Image& labels,
                  std::vector<float>& strength, ObjectParts* parts = nullptr);

// Parts found inside the objects (`found`: u16 labels 1..n with their n strengths, such as the
// cores of distinct objects) become parts of the object (`labels`) they share most pixels with.
// Where they overlap an earlier part they take its pixels; give them a higher strength than that
// part so that the plan places them first: the smaller part inside is kept when it fits, and the
// rest of the earlier part beside it when that fits too.
void add_parts(const Image& found, const std::vector<float>& found_strength, const Image& labels,
               ObjectParts& parts);

}  // namespace retarget::detail
