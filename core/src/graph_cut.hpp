// Private to core: binary labelling of a 4-connected pixel grid by s-t minimum cut
// (Boykov-Kolmogorov max-flow from Boost.Graph). Only this header's callers see no Boost types.
#pragma once

#include <cstdint>
#include <vector>

namespace retarget::detail {

// Energy  E(l) = sum_p cost[l_p](p) + sum_{p~q} w_pq [l_p != l_q]  over a width x height grid.
// Arrays are row-major with width*height entries. `right[p]` weights the edge p -- p+1 (unused in
// the last column), `down[p]` the edge p -- p+width (unused in the last row); when given,
// `down_right[p]` and `down_left[p]` weight the diagonals p -- p+width+1 and p -- p+width-1
// (8-neighbourhood; leave both empty for the 4-neighbourhood). Pixels whose
// `free_mask` entry is 0 keep the label given in `labels` and act as boundary conditions for their
// free neighbours; an empty free_mask means every pixel is free. Costs and weights must be >= 0.
struct GridCut {
  int width = 0;
  int height = 0;
  std::vector<float> cost0;  // cost of label 0 (non-texture)
  std::vector<float> cost1;  // cost of label 1 (texture)
  std::vector<float> right;
  std::vector<float> down;
  std::vector<float> down_right;
  std::vector<float> down_left;
  std::vector<std::uint8_t> free_mask;
};

// Solves the cut. `labels` (width*height, values 0/1) holds the fixed pixels' labels on entry and
// the optimal labelling on return. Returns the number of free pixels (graph nodes).
int solve_grid_cut(const GridCut& problem, std::vector<std::uint8_t>& labels);

}  // namespace retarget::detail
